//! chassis: the pins balance the implement per sample (docs/model.md §19) and each
//! carry window carries the true total weight, on an in-memory multi-cycle log made
//! from a truth richer than the estimator (link and cylinder masses, payload CoG
//! away from P, pressure noise); the command on the demo's loading-cycle log.

use loadercal::analysis::chassis::{self as ch, ContactPoint, LoadState};
use loadercal::analysis::payload::{Defaults, Samples};
use loadercal::machine::Machine;
use loadercal::model::{ModelKind, Options, kinematics, statics};
use loadercal::synth::Noise;
use loadercal::synth::campaign::split;

use crate::util::{root, run_expect, tempdir};

const MINOR: Options = Options { minor_masses: true };
/// The command's defaults: analytical, minor masses, contacts at the cutting edge.
const SETUP: ch::Setup = ch::Setup {
    kind: ModelKind::Analytical,
    opts: MINOR,
    contact_point: ContactPoint::Edge,
    min_obs: 0.05,
    dynamics: None,
};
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
    let loads = ch::analyse(&m, &SETUP, &s, &st, None).unwrap();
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
                ContactPoint::Edge,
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

/// Runs the multi-cycle log with the payload's CoG `dx` from P: the loading-cycle
/// finder must weigh all three cycles, and each carry window's mean carried mass
/// must be within 0.5 % of the true total (docs/model.md §19).
fn carry_windows_within_half_a_percent(dx: f64) {
    let m = Machine::reference();
    let own = ch::implement_mass(&m, MINOR);
    let (s, truth) = log(&m, &cycles(), dx, 2);
    let st = Defaults::bundled().payload;
    let loads = ch::analyse(&m, &SETUP, &s, &st, None).unwrap();
    let carry = &loads.summary.carry;
    let found: std::collections::BTreeSet<usize> = carry.iter().filter_map(|c| c.cycle).collect();
    assert_eq!(found.len(), 3, "dx {dx}: {carry:?}");
    let finder: usize = loads.analysis.loading.iter().map(|c| c.carries.len()).sum();
    assert_eq!(
        carry.len(),
        finder,
        "dx {dx}: every weighed carry is balanced"
    );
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
        assert!(truth[i] > 0.0, "a carry of an empty bucket: {c:?}");
        assert!(err.abs() < 0.005, "dx {dx}: {c:?}, true {want} kg");
    }
}

#[test]
fn each_carry_window_carries_the_true_total_weight() {
    carry_windows_within_half_a_percent(0.0);
}

/// The payload's CoG 0.15 m ahead of and behind P: the (Fx, Fz)-at-P estimate
/// misread the load's moment (measured before the switch: -1.3 % at 4485 kg), and
/// the old Fx-at-P contact gating found one carry of three; the states now come
/// from the CoG-independent weighing (docs/model.md §17), which finds all three.
#[test]
fn each_carry_window_carries_the_true_total_weight_with_the_payload_off_p() {
    carry_windows_within_half_a_percent(0.15);
    carry_windows_within_half_a_percent(-0.15);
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
    // load), so with the true machine (the SYNTHETIC truth's masses) every still
    // window off the ground has O + A + C carry the implement's own weight.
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
        // No loading cycle (the bucket is empty): the still windows off the ground
        // are held, not weighed.
        assert!(js["carry"].as_array().unwrap().is_empty(), "{log}");
        let held = js["held"].as_array().unwrap();
        assert!(held.len() >= 3, "{log}: {held:?}");
        for c in held {
            let kg = c["carried_kg"].as_f64().unwrap();
            assert!(
                ((kg - own) / own).abs() < 0.005,
                "{log}: {c} against {own} kg"
            );
            assert!(c["sum_x_n"].as_f64().unwrap().abs() < 1e-6, "{log}: {c}");
        }
    }
}

/// A synth loading log's truth: the implement's true mass (boom and bellcrank from
/// the machine `m` the log was made with; bucket, link and cylinders from the truth
/// file) and per cycle (from its dig to its end, s) the mass it carried (kg).
struct LoadingTruth {
    implement_kg: f64,
    cycles: Vec<(f64, f64, f64)>,
    noise_bar: f64,
}

fn loading_truth(path: &std::path::Path, m: &Machine) -> LoadingTruth {
    let t: toml::Value = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let f = |v: &toml::Value, k: &str| {
        v[k].as_float()
            .or_else(|| v[k].as_integer().map(|i| i as f64))
            .unwrap()
    };
    let implement_kg = m.boom.mass
        + m.bellcrank.mass
        + f(&t, "bucket_mass_kg")
        + f(&t, "link_mass_kg")
        + f(&t, "lift_count") * (f(&t, "lift_case_mass_kg") + f(&t, "lift_rod_mass_kg"))
        + f(&t, "tilt_count") * (f(&t, "tilt_case_mass_kg") + f(&t, "tilt_rod_mass_kg"));
    let cycles = t["cycles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (f(c, "dig_start_s"), f(c, "end_s"), f(c, "mass_kg")))
        .collect();
    LoadingTruth {
        implement_kg,
        cycles,
        noise_bar: f(&t, "pressure_noise_bar"),
    }
}

/// Runs `chassis` with default flags (the machine the log was made with) and checks
/// that the loading-cycle finder weighed a carry in each of the truth's cycles, that
/// every carry it weighed is balanced, and that each one's mean O_z + A_z + C_z is
/// within 0.5 % of the true total weight (implement + that cycle's mass).
fn every_carry_carries_the_true_total(log: &std::path::Path, machine: Option<&std::path::Path>) {
    let dir = tempdir();
    let m = machine.map_or_else(Machine::reference, |p| Machine::load(p).unwrap());
    let truth = loading_truth(&log.with_extension("truth.toml"), &m);
    let out = dir.path().join("out");
    let mut args = vec![];
    if let Some(p) = machine {
        args.extend(["--machine", p.to_str().unwrap()]);
    }
    args.extend([
        "chassis",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--format",
        "json",
        "-q",
    ]);
    let js = crate::util::json(&run_expect(dir.path(), &args, 0));
    // The command's implement mass is the machine file's: the truth's own sum.
    let own = js["implement_mass_kg"].as_f64().unwrap();
    approx::assert_relative_eq!(own, truth.implement_kg, max_relative = 1e-12);
    let carry = js["carry"].as_array().unwrap();
    let mut hit = vec![0; truth.cycles.len()];
    for c in carry {
        let (t0, t1) = (c["start_s"].as_f64().unwrap(), c["end_s"].as_f64().unwrap());
        let k = truth
            .cycles
            .iter()
            .position(|(a, b, _)| t0 >= *a && t1 <= *b)
            .unwrap_or_else(|| panic!("a carry outside every true cycle: {c}"));
        hit[k] += 1;
        let want = truth.implement_kg + truth.cycles[k].2;
        let got = c["carried_kg"].as_f64().unwrap();
        let sum_z = c["sum_z_n"].as_f64().unwrap();
        eprintln!(
            "{}: cycle {}: {t0:.2}-{t1:.2} s: O_z + A_z + C_z {sum_z:.0} N = {got:.1} kg, true {want:.1} kg ({:+.3} %)",
            log.display(),
            k + 1,
            100.0 * (got - want) / want
        );
        assert!(((got - want) / want).abs() < 0.005, "{c}: true {want} kg");
        approx::assert_relative_eq!(sum_z, got * m.gravity, max_relative = 1e-9);
    }
    assert!(
        hit.iter().all(|h| *h > 0),
        "cycles without a carry: {hit:?}"
    );
    // Every carry the finder weighed (as `payload` lists them) is in the balance.
    let weighed: usize = js["carry"].as_array().unwrap().len();
    assert_eq!(weighed, hit.iter().sum::<usize>());
    assert!(weighed >= truth.cycles.len(), "{weighed}");
}

#[test]
fn on_the_demo_loading_log_every_carry_carries_the_true_total() {
    // The demo's 8 cycles (0.33-4.4 t, heaps off P, edge contact, carry drift), with
    // the machine it was made with (true-machine-synthetic.toml) and default flags:
    // measured 15 carries in the 8 cycles, -0.23 % to +0.20 % (seed 3: 13, -0.21 % to +0.18 %).
    let demo = root().join("data/demo");
    every_carry_carries_the_true_total(
        &demo.join("loading-cycles-synthetic.csv"),
        Some(&demo.join("true-machine-synthetic.toml")),
    );
}

#[test]
fn on_a_synth_loading_log_every_carry_carries_the_true_total() {
    // `synth --loading-cycles` with another seed (other heaps, noise and spill) on the
    // nominal machine: 8 cycles, each must be weighed.
    let dir = tempdir();
    let d = dir.path().join("lc");
    run_expect(
        dir.path(),
        &[
            "synth",
            "--loading-cycles",
            "--seed",
            "3",
            "--out",
            d.to_str().unwrap(),
        ],
        0,
    );
    every_carry_carries_the_true_total(&d.join("loading-cycles-synthetic.csv"), None);
}

#[test]
fn on_the_demo_loading_log_each_carry_sample_balances_within_the_pressure_noise() {
    // Per sample of every weighed carry: O_z + A_z + C_z - (implement + true mass) g
    // within 5 standard deviations of the log's pressure noise (the truth's 0.5 bar
    // per channel) propagated through the sum by central differences, and
    // O_x + A_x + C_x = 0 (the weighed load is vertical on level ground).
    let demo = root().join("data/demo");
    let mpath = demo.join("true-machine-synthetic.toml");
    let m = Machine::load(&mpath).unwrap();
    let log = demo.join("loading-cycles-synthetic.csv");
    let truth = loading_truth(&demo.join("loading-cycles-synthetic.truth.toml"), &m);
    let (s, _) = loadercal::calibrate::samples::load_samples(&log, None, None, &m, false).unwrap();
    let st = Defaults::bundled().payload;
    let loads = ch::analyse(&m, &SETUP, &s, &st, None).unwrap();
    let noise_pa = truth.noise_bar * 1e5;
    let (mut n, mut sum_z2) = (0usize, 0.0);
    for i in (0..s.time.len()).filter(|&i| loads.pins.state[i] == LoadState::Carry) {
        let kg = truth
            .cycles
            .iter()
            .find(|(a, b, _)| s.time[i] >= *a && s.time[i] <= *b)
            .unwrap()
            .2;
        let p = [s.p[0][i], s.p[1][i], s.p[2][i], s.p[3][i]];
        let sum = |p: [f64; 4]| {
            let r = ch::pins_at(
                &m,
                SETUP.kind,
                MINOR,
                s.l1ex[i],
                s.l2ex[i],
                p,
                LoadState::Carry,
                ContactPoint::Edge,
            )
            .unwrap()
            .reactions;
            r.o + r.a + r.c
        };
        let mut uz2 = 0.0;
        for k in 0..4 {
            let (mut hi, mut lo) = (p, p);
            hi[k] += 1e5;
            lo[k] -= 1e5;
            uz2 += ((sum(hi) - sum(lo)).y / 2e5 * noise_pa).powi(2);
        }
        let r = &loads.pins.reactions[i];
        let z = r.o.y + r.a.y + r.c.y - (truth.implement_kg + kg) * m.gravity;
        let x = r.o.x + r.a.x + r.c.x;
        assert!(
            z.abs() < 5.0 * uz2.sqrt(),
            "t {} s: z residual {z:.0} N, u {:.0} N",
            s.time[i],
            uz2.sqrt()
        );
        assert!(
            x.abs() < 1e-6 * z.abs().max(1.0) + 1e-6,
            "t {} s: x {x} N",
            s.time[i]
        );
        sum_z2 += z * z / uz2;
        n += 1;
    }
    // The residuals are noise: their RMS in units of u near 1 (measured below).
    let rms = (sum_z2 / n as f64).sqrt();
    eprintln!("{n} carry samples, RMS residual {rms:.2} u");
    assert!(n > 500 && rms < 1.5, "{n} samples, RMS {rms:.2} u");
}

#[test]
fn the_axle_load_transfer_follows_the_lever_rule() {
    // Hand calculation (docs/model.md §20): a machine rigid in the side view on two
    // axles. The empty implement (no minor masses: boom at T, bellcrank at K, bucket
    // at P) weighs W at x_cg, so the ground loads change by
    // dN_front = W (x_cg - x_r) / (x_f - x_r), dN_rear = W (x_f - x_cg) / (x_f - x_r);
    // a horizontal push Fx at the cutting edge (height z_e above the ground contacts
    // z_g) adds dN_front = (z_e - z_g) Fx / (x_f - x_r) and the opposite at the rear.
    let text = std::fs::read_to_string(root().join("calibrations/reference-16t.toml")).unwrap();
    let keys = "C = [0.1763, 0.0198]\nfront_axle = [0.9, -1.2]\nrear_axle = [-2.3, -1.2]\nwheel_radius = 0.8";
    let m =
        Machine::from_toml_str(&text.replace("C = [0.1763, 0.0198]", keys), "axles.toml").unwrap();
    let bare = Options {
        minor_masses: false,
    };
    let pose = kinematics::forward(&m, 0.3, 0.4).unwrap();
    let r = statics::forces(&m, &pose, Default::default(), bare).reactions;
    let (df, dr) = ch::axle_transfer(&m, &r).unwrap();
    let masses = [m.boom.mass, m.bellcrank.mass, m.bucket.mass];
    let w: f64 = masses.iter().sum::<f64>() * m.gravity;
    let x_cg = (masses[0] * pose.t.x + masses[1] * pose.k.x + masses[2] * pose.p.x)
        / masses.iter().sum::<f64>();
    let (xf, xr) = (0.9, -2.3);
    approx::assert_relative_eq!(df, w * (x_cg - xr) / (xf - xr), max_relative = 1e-9);
    approx::assert_relative_eq!(dr, w * (xf - x_cg) / (xf - xr), max_relative = 1e-9);
    // The implement hangs ahead of the front axle: the rear unloads.
    assert!(x_cg > xf && dr < 0.0 && df > w, "{x_cg} {df} {dr}");
    let push = -20e3;
    let at = ch::forces_load_at(
        &m,
        ModelKind::Analytical,
        bare,
        &pose,
        loadercal::math::v2(push, 0.0),
        pose.edge,
    )
    .unwrap()
    .reactions;
    let (pf, pr) = ch::axle_transfer(&m, &at).unwrap();
    let z_g = -1.2 - 0.8;
    approx::assert_relative_eq!(
        pf - df,
        (pose.edge.y - z_g) * push / (xf - xr),
        max_relative = 1e-9
    );
    approx::assert_relative_eq!(pr - dr, -(pf - df), max_relative = 1e-9);
    // A rear axle ahead of the front one is refused, naming the key.
    let bad = text.replace(
        "C = [0.1763, 0.0198]",
        "C = [0.1763, 0.0198]\nfront_axle = [0.9, -1.2]\nrear_axle = [1.5, -1.2]",
    );
    let e = Machine::from_toml_str(&bad, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.toml") && e.contains("chassis.rear_axle"),
        "{e}"
    );
}

#[test]
fn a_contact_estimate_at_the_edge_returns_the_force_put_there() {
    // Round trip: a known force at the cutting edge gives cylinder forces (forward
    // statics, both models); the estimate at the edge from them returns that force and
    // the same reactions.
    let m = Machine::reference();
    for kind in [ModelKind::Analytical, ModelKind::Numerical] {
        let pose = loadercal::model::pose(&m, kind, 0.15, 0.45).unwrap();
        let ext = loadercal::math::v2(-35e3, -12e3);
        let f = ch::forces_load_at(&m, kind, MINOR, &pose, ext, pose.edge).unwrap();
        let (got, r) =
            ch::estimate_at_point(&m, kind, MINOR, &pose, [f.lift_total, f.tilt], pose.edge)
                .unwrap();
        approx::assert_relative_eq!(got.x, ext.x, max_relative = 1e-8);
        approx::assert_relative_eq!(got.y, ext.y, max_relative = 1e-8);
        approx::assert_relative_eq!(r.o.x, f.reactions.o.x, max_relative = 1e-8);
        approx::assert_relative_eq!(r.c.y, f.reactions.c.y, max_relative = 1e-8);
    }
}
