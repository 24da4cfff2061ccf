//! chassis: the pins balance the implement per sample (docs/model.md §19) and each
//! carry window carries the true total weight, on an in-memory multi-cycle log made
//! from a truth richer than the estimator (link and cylinder masses, payload CoG
//! away from P, pressure noise); the command on the demo's loading-cycle log.

use loadercal::analysis::chassis::{self as ch, LoadState};
use loadercal::analysis::payload::{Defaults, Samples};
use loadercal::machine::Machine;
use loadercal::model::{ModelKind, Options, kinematics, statics};
use loadercal::synth::Noise;
use loadercal::synth::campaign::split;

use crate::util::{root, run_expect, tempdir};

const MINOR: Options = Options { minor_masses: true };
/// Pressure noise of the synthetic log (Pa, standard deviation, each channel).
const NOISE_PA: f64 = 0.5e5;

/// The machine with `kg` of payload at P + (dx, 0) (bucket frame): a heavier bucket
/// with its CoG moved, which is what a point load fixed in the bucket is.
fn with_payload(m: &Machine, kg: f64, dx: f64) -> Machine {
    let mut raw = m.raw.clone();
    let b = &mut raw.bucket;
    let total = b.mass + kg;
    b.cog = [
        (b.mass * b.cog[0] + kg * (b.cog[0] + dx)) / total,
        (b.mass * b.cog[1] + kg * b.cog[1]) / total,
    ];
    b.mass = total;
    Machine::from_raw(raw, "test truth").unwrap()
}

/// One segment of the log: hold or ramp to (l1ex, l2ex) over `secs` with `kg` in the
/// bucket at dx from P.
struct Seg {
    l: [f64; 2],
    secs: f64,
    kg: f64,
}

/// A 20 Hz log through the segments (linear ramps between the poses), pressures from
/// the truth with minor masses, plus noise. Returns the samples and the true payload.
fn log(m: &Machine, segs: &[Seg], dx: f64, seed: u64) -> (Samples, Vec<f64>) {
    let dt = 0.05;
    let mut noise = Noise::new(seed, "chassis test");
    let mut s = Samples::default();
    let mut truth_kg = Vec::new();
    let mut from = segs[0].l;
    let mut t = 0.0;
    for seg in segs {
        let truth = with_payload(m, seg.kg, dx);
        let n = (seg.secs / dt).round() as usize;
        for k in 0..n {
            let f = (k + 1) as f64 / n as f64;
            let l1 = from[0] + f * (seg.l[0] - from[0]);
            let l2 = from[1] + f * (seg.l[1] - from[1]);
            let pose = kinematics::forward(&truth, l1, l2).unwrap();
            let fo = statics::forces(&truth, &pose, Default::default(), MINOR);
            let (lp, lr) = split(fo.lift_total / m.lift.count as f64, &m.lift, 2e5);
            let (tp, tr) = split(fo.tilt / m.tilt.count as f64, &m.tilt, 2e5);
            s.time.push(t);
            s.l1ex.push(l1);
            s.l2ex.push(l2);
            for (c, v) in [lp, lr, tp, tr].into_iter().enumerate() {
                s.p[c].push(v + noise.normal(NOISE_PA));
            }
            truth_kg.push(seg.kg);
            t += dt;
        }
        from = seg.l;
    }
    (s, truth_kg)
}

/// Three loading cycles (1500, 3000, 4485 kg): load low, lift, carry high, dump.
fn cycles() -> Vec<Seg> {
    let mut v = vec![Seg {
        l: [0.1, 0.45],
        secs: 4.0,
        kg: 0.0,
    }];
    for kg in [1500.0, 3000.0, 4485.0] {
        v.extend([
            Seg {
                l: [0.1, 0.5],
                secs: 3.0,
                kg,
            },
            Seg {
                l: [0.45, 0.5],
                secs: 4.0,
                kg,
            },
            Seg {
                l: [0.45, 0.5],
                secs: 6.0,
                kg,
            },
            Seg {
                l: [0.5, 0.1],
                secs: 4.0,
                kg: 0.0,
            },
            Seg {
                l: [0.1, 0.45],
                secs: 5.0,
                kg: 0.0,
            },
        ]);
    }
    v
}

#[test]
fn out_of_contact_the_chassis_pins_carry_the_implement_and_the_payload() {
    // Per sample: O + A + C = (every body's mass + payload) g to within the pressure
    // noise propagated (O_x + A_x + C_x = 0 likewise), payload at P (dx = 0).
    let m = Machine::reference();
    let (s, truth) = log(&m, &cycles(), 0.0, 1);
    let st = Defaults::bundled().payload;
    let loads = ch::analyse(&m, ModelKind::Analytical, MINOR, &s, &st, None).unwrap();
    let own = ch::implement_mass(&m, MINOR);
    let g = m.gravity;
    // The noise propagated: central differences of the sums in each pressure.
    let mut checked = 0;
    for i in 0..s.time.len() {
        if loads.pins.state[i] == LoadState::Contact || loads.pins.state[i] == LoadState::Blank {
            continue;
        }
        let p = [s.p[0][i], s.p[1][i], s.p[2][i], s.p[3][i]];
        let sum = |p: [f64; 4]| {
            let r = ch::pins_at(
                &m,
                ModelKind::Analytical,
                MINOR,
                s.l1ex[i],
                s.l2ex[i],
                p,
                LoadState::Carry,
            )
            .unwrap()
            .reactions;
            r.o + r.a + r.c
        };
        let (mut ux, mut uz) = (0.0f64, 0.0f64);
        for k in 0..4 {
            let (mut hi, mut lo) = (p, p);
            hi[k] += 1e5;
            lo[k] -= 1e5;
            let d = (sum(hi) - sum(lo)) / 2e5 * NOISE_PA;
            ux += d.x * d.x;
            uz += d.y * d.y;
        }
        let r = &loads.pins.reactions[i];
        let z = r.o.y + r.a.y + r.c.y - (own + truth[i]) * g;
        let x = r.o.x + r.a.x + r.c.x;
        assert!(
            z.abs() < 5.0 * uz.sqrt(),
            "sample {i}: z residual {z} N, u {} N",
            uz.sqrt()
        );
        // Weighed out of contact the load is vertical: x balances to round-off.
        assert!(
            x.abs() < 5.0 * ux.sqrt() + 1e-6,
            "sample {i}: x residual {x} N, u {} N",
            ux.sqrt()
        );
        checked += 1;
    }
    assert!(checked > s.time.len() / 2, "{checked} of {}", s.time.len());
}

/// Runs the multi-cycle log with the payload's CoG `dx` from P; each carry window's
/// mean carried mass must be within 0.5 % of the true total (docs/model.md §19).
fn carry_windows_within_half_a_percent(dx: f64, windows: usize) {
    let m = Machine::reference();
    let own = ch::implement_mass(&m, MINOR);
    let (s, truth) = log(&m, &cycles(), dx, 2);
    let st = Defaults::bundled().payload;
    let loads = ch::analyse(&m, ModelKind::Analytical, MINOR, &s, &st, None).unwrap();
    let carry = &loads.summary.carry;
    // The empty bucket first, then the three loads (`windows` of them found).
    assert!(carry.len() >= windows, "dx {dx}: {carry:?}");
    for c in carry {
        let i = s.time.iter().position(|t| *t >= c.start_s).unwrap();
        let want = own + truth[i];
        let err = (c.carried_kg - want) / want;
        eprintln!(
            "dx {dx:+.2} m: window {:.1}-{:.1} s carries {:.1} kg, true {want:.1} kg ({:+.3} %)",
            c.start_s,
            c.end_s,
            c.carried_kg,
            100.0 * err
        );
        assert!(err.abs() < 0.005, "dx {dx}: {c:?}, true {want} kg");
    }
}

#[test]
fn each_carry_window_carries_the_true_total_weight() {
    carry_windows_within_half_a_percent(0.0, 4);
}

/// The payload's CoG 0.15 m ahead of and behind P: the (Fx, Fz)-at-P estimate
/// misread the load's moment (measured before the switch: -1.3 % at 4485 kg); the
/// CoG-independent weighing (docs/model.md §17) does not.
#[test]
fn each_carry_window_carries_the_true_total_weight_with_the_payload_off_p() {
    // The payload analysis' contact gating still reads Fx at P, which a load off P
    // shifts: it finds fewer carry windows (one of four at +0.15 m); each one found
    // must still carry the true weight.
    carry_windows_within_half_a_percent(0.15, 1);
    carry_windows_within_half_a_percent(-0.15, 1);
}

#[test]
fn the_command_on_the_demo_loading_log_writes_every_pin_and_the_states() {
    let dir = tempdir();
    let log = root().join("data/demo/lift-cycle-synthetic.csv");
    let out = dir.path().join("out");
    run_expect(
        dir.path(),
        &[
            "chassis",
            log.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--minor-masses",
            "-q",
        ],
        0,
    );
    let csv = std::fs::read_to_string(out.join("chassis.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for pin in ["O", "A", "B", "C", "D", "E", "F", "G", "H"] {
        assert!(
            header.contains(&format!("{pin}_x [N]").as_str()),
            "{header:?}"
        );
        assert!(
            header.contains(&format!("{pin}_z [N]").as_str()),
            "{header:?}"
        );
    }
    for col in [
        "time [s]",
        "front_frame_fx [N]",
        "front_frame_fz [N]",
        "front_frame_my [N m]",
        "state",
        "blank_reason",
    ] {
        assert!(header.contains(&col), "{col}: {header:?}");
    }
    // Per row: the front frame's load is -(O + A + C) (the 0.1 N rounding of the CSV).
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (ox, ax, cx, fx) = (
        col("O_x [N]"),
        col("A_x [N]"),
        col("C_x [N]"),
        col("front_frame_fx [N]"),
    );
    let mut rows = 0;
    for line in csv.lines().skip(1) {
        let v: Vec<&str> = line.split(',').collect();
        if v[ox].is_empty() {
            assert_eq!(v[col("state")], "blank");
            assert!(!v[col("blank_reason")].is_empty());
            continue;
        }
        let g = |k: usize| v[k].parse::<f64>().unwrap();
        assert!((g(fx) + g(ox) + g(ax) + g(cx)).abs() < 0.3, "{line}");
        rows += 1;
    }
    assert!(rows > 700, "{rows}");
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("chassis.json")).unwrap()).unwrap();
    assert_eq!(js["synthetic"], true);
    assert_eq!(js["pins"].as_array().unwrap().len(), 9);
    assert!(js["fatigue"].as_array().unwrap().len() >= 9);
    for stem in [
        "chassis-pins",
        "chassis-front-frame",
        "chassis-polar-O",
        "chassis-spectra",
    ] {
        assert!(
            out.join(format!("{stem}.png")).exists() && out.join(format!("{stem}.svg")).exists()
        );
    }
}

#[test]
fn the_front_axle_key_moves_the_moment_and_is_checked() {
    // A machine file with chassis.front_axle: the moment about the axle X is the one
    // about O plus cross(O - X, F) (moving the reference point of a force system).
    let text = std::fs::read_to_string(root().join("calibrations/reference-16t.toml")).unwrap();
    let with = text.replace(
        "C = [0.1763, 0.0198]",
        "C = [0.1763, 0.0198]\nfront_axle = [0.4, -1.0]",
    );
    let m = Machine::from_toml_str(&with, "axle.toml").unwrap();
    let x = m.front_axle.unwrap();
    let pose = kinematics::forward(&m, 0.3, 0.4).unwrap();
    let r = statics::forces(&m, &pose, Default::default(), MINOR).reactions;
    let (f, m_o) = ch::front_frame(&m, &r, m.o);
    let (_, m_x) = ch::front_frame(&m, &r, x);
    let lever = m.o - x;
    approx::assert_relative_eq!(
        m_x,
        m_o + lever.x * f.y - lever.y * f.x,
        max_relative = 1e-12
    );
    // The implement hangs ahead of O: its weight pitches the front down (M_O < 0).
    assert!(m_o < 0.0 && f.y < 0.0, "{m_o} {f:?}");
    let bad = text.replace(
        "C = [0.1763, 0.0198]",
        "C = [0.1763, 0.0198]\nfront_axle = [nan, -1.0]",
    );
    let e = Machine::from_toml_str(&bad, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.toml") && e.contains("chassis.front_axle"),
        "{e}"
    );
}

#[test]
fn on_the_demo_cycle_logs_each_carry_window_carries_the_true_implement() {
    // The demo's continuous cycles run with an empty bucket (synth: no external
    // load), so with the true machine (the SYNTHETIC truth's masses) every carry
    // window's O + A + C carries the implement's own weight; measured -0.35 % at worst.
    let dir = tempdir();
    let truth = root().join("data/demo/true-machine-synthetic.toml");
    let m = Machine::load(&truth).unwrap();
    let own = ch::implement_mass(&m, MINOR);
    for log in ["lift-cycle-synthetic.csv", "tilt-cycle-synthetic.lvm"] {
        let out = dir.path().join(log);
        let path = root().join("data/demo").join(log);
        let o = run_expect(
            dir.path(),
            &[
                "--machine",
                truth.to_str().unwrap(),
                "chassis",
                path.to_str().unwrap(),
                "--minor-masses",
                "--out",
                out.to_str().unwrap(),
                "--format",
                "json",
                "-q",
            ],
            0,
        );
        let js = crate::util::json(&o);
        let carry = js["carry"].as_array().unwrap();
        assert!(carry.len() >= 3, "{log}: {carry:?}");
        for c in carry {
            let kg = c["carried_kg"].as_f64().unwrap();
            assert!(
                ((kg - own) / own).abs() < 0.005,
                "{log}: {c} against {own} kg"
            );
            assert!(c["sum_x_n"].as_f64().unwrap().abs() < 1e-6, "{log}: {c}");
        }
    }
}

#[test]
fn on_a_synth_loading_log_each_carry_window_carries_the_true_total() {
    // `synth --loading-cycles` (8 cycles, heaps off P, edge contact, carry drift):
    // each carry window the payload analysis finds carries implement + that cycle's
    // true mass to 0.5 % (measured: -0.02 % and +0.11 %; the analysis' contact gating
    // finds 2 of the 8 carry windows, so at least one is required here).
    let dir = tempdir();
    let d = dir.path().join("lc");
    run_expect(
        dir.path(),
        &["synth", "--loading-cycles", "--out", d.to_str().unwrap()],
        0,
    );
    let truth: toml::Value = toml::from_str(
        &std::fs::read_to_string(d.join("loading-cycles-synthetic.truth.toml")).unwrap(),
    )
    .unwrap();
    let log = d.join("loading-cycles-synthetic.csv");
    let out = dir.path().join("out");
    let o = run_expect(
        dir.path(),
        &[
            "chassis",
            log.to_str().unwrap(),
            "--minor-masses",
            "--out",
            out.to_str().unwrap(),
            "--format",
            "json",
            "-q",
        ],
        0,
    );
    let js = crate::util::json(&o);
    let own = js["implement_mass_kg"].as_f64().unwrap();
    let carry = js["carry"].as_array().unwrap();
    assert!(!carry.is_empty(), "{js}");
    for c in carry {
        let (t0, t1) = (c["start_s"].as_f64().unwrap(), c["end_s"].as_f64().unwrap());
        let cycles = truth["cycles"].as_array().unwrap();
        let f = |k: &toml::Value, key: &str| k[key].as_float().unwrap();
        // In a cycle's carry: that cycle's mass; before the first dig or after a
        // dump (until the cycle's end): the empty bucket.
        let kg = if let Some(k) = cycles
            .iter()
            .find(|k| t0 >= f(k, "carry_start_s") - 0.5 && t1 <= f(k, "carry_end_s") + 0.5)
        {
            f(k, "mass_kg")
        } else if t1 <= f(&cycles[0], "dig_start_s") + 0.5
            || (0..cycles.len()).any(|j| {
                let next = cycles
                    .get(j + 1)
                    .map_or(f(&cycles[j], "end_s"), |k| f(k, "dig_start_s"));
                t0 >= f(&cycles[j], "dump_end_s") && t1 <= next + 0.5
            })
        {
            0.0
        } else {
            panic!("no true carry or empty bucket around {t0}-{t1} s")
        };
        let want = own + kg;
        let got = c["carried_kg"].as_f64().unwrap();
        assert!(((got - want) / want).abs() < 0.005, "{c}: true {want} kg");
    }
}
