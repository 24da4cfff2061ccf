//! The numerical model (Newton loop closure + virtual work) against the analytical
//! model, the independent vectors' `numerical_with_masses` entries, a physical
//! identity with the minor masses, Newton's convergence from the nominal start over
//! the whole reachable grid, and the trends docs/model.md §8 states for the reference machine.

use loadercal::machine::Machine;
use loadercal::math::{Real, Vec2, v2};
use loadercal::model::kinematics::{self, Condition};
use loadercal::model::numerical::{self, Start};
use loadercal::model::{ModelError, Options, statics};
use serde_json::Value;

const OFF: Options = Options {
    minor_masses: false,
};
const ON: Options = Options { minor_masses: true };

fn machine() -> Machine {
    Machine::load(&crate::util::root().join("calibrations/reference-16t.toml")).unwrap()
}

fn vectors() -> Value {
    let path = crate::util::root().join("tests/data/vectors/reference-16t.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Within 1e-6 relative or 1e-3 N, whichever is larger (issue 4, item 5).
fn force_close(got: Real, want: Real, what: &str) {
    let tol = (1e-6 * want.abs()).max(1e-3);
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (tol {tol})"
    );
}

fn vec_close(got: Vec2, want: Vec2, what: &str) {
    force_close(got.x, want.x, &format!("{what} x"));
    force_close(got.y, want.y, &format!("{what} z"));
}

/// Grid point i of n over [0, stroke] (i / (n - 1) of the stroke, as `sweep` uses).
fn at(i: usize, n: usize, stroke: Real) -> Real {
    stroke * i as Real / (n - 1) as Real
}

#[test]
fn without_minor_masses_numerical_equals_analytical_over_the_reachable_grid() {
    // Same physics, two independent solvers: forces, every reaction and the estimate
    // agree to round-off wherever the pose is reachable.
    let m = machine();
    let n = 21;
    let ext = v2(12_000.0, -30_000.0);
    let mut checked = 0;
    for i in 0..n {
        for j in 0..n {
            let (l1, l2) = (at(i, n, m.lift.stroke), at(j, n, m.tilt.stroke));
            let Ok(pa) = kinematics::forward(&m, l1, l2) else {
                continue;
            };
            let tag = format!("l1ex={l1:.4} l2ex={l2:.4}");
            let sol = numerical::solve(&m, l1, l2, Start::Nominal)
                .unwrap_or_else(|e| panic!("{tag}: {e}"));
            for ((name, p), (_, q)) in pa.points().iter().zip(sol.pose.points().iter()) {
                assert!((p - q).norm() < 1e-9, "{tag} point {name}: {p} vs {q}");
            }
            for load in [Vec2::zeros(), ext] {
                let fa = statics::forces(&m, &pa, load, OFF);
                let fnum = numerical::forces_at(&m, &sol, load, OFF).unwrap();
                force_close(fnum.lift_total, fa.lift_total, &format!("{tag} lift"));
                force_close(fnum.tilt, fa.tilt, &format!("{tag} tilt"));
                force_close(fnum.link_tension, fa.link_tension, &format!("{tag} link"));
                for ((name, r), (_, s)) in fnum
                    .reactions
                    .named()
                    .iter()
                    .zip(fa.reactions.named().iter())
                {
                    vec_close(*r, *s, &format!("{tag} reaction {name}"));
                }
            }
            // Estimate: the same measured cylinder forces give the same external force.
            let fa = statics::forces(&m, &pa, ext, OFF);
            let ea = statics::estimate(&m, &pa, fa.lift_total, fa.tilt, OFF);
            let en = numerical::estimate_at(&m, &sol, fa.lift_total, fa.tilt, OFF).unwrap();
            // Round-off of the 6 x 6 inverse grows as 1e-16 |F| / |obs| (docs/model.md §7).
            let tol_f = (1e-6 * ext.norm()).max(1e-3 / ea.obs.abs().min(1.0));
            assert!(
                (en.force - ea.force).norm() <= tol_f,
                "{tag} estimate {} vs {}",
                en.force,
                ea.force
            );
            assert!(
                (en.force - ext).norm() <= tol_f,
                "{tag} estimate {} vs load {ext}",
                en.force
            );
            assert!(
                (en.obs - ea.obs).abs() < 1e-10,
                "{tag} obs {} vs {}",
                en.obs,
                ea.obs
            );
            force_close(
                en.link_tension,
                ea.link_tension,
                &format!("{tag} estimate link"),
            );
            for ((name, r), (_, s)) in en.reactions.named().iter().zip(ea.reactions.named().iter())
            {
                let tol = (1e-6 * s.norm()).max(tol_f);
                assert!(
                    (r - s).norm() <= tol,
                    "{tag} estimate reaction {name}: {r} vs {s}"
                );
            }
            checked += 1;
        }
    }
    // The stroke rectangle minus the dump-stop corner: most of the 441 points are reachable.
    assert!(checked > 300, "only {checked} reachable grid points");
}

#[test]
fn with_minor_masses_both_models_match_the_vectors() {
    // numerical_with_masses: an independent virtual-work model with the link (82 kg)
    // and cylinder masses; our numerical and our closed-form analytical both match it.
    let m = machine();
    let v = vectors();
    let mut n = 0;
    for case in v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["reachable"] == true)
    {
        let (l1, l2) = (
            case["l1ex"].as_f64().unwrap(),
            case["l2ex"].as_f64().unwrap(),
        );
        let ext = v2(
            case["fx"].as_f64().unwrap_or(0.0),
            case["fz"].as_f64().unwrap_or(0.0),
        );
        let want = &case["numerical_with_masses"];
        let (lift, tilt) = (
            want["lift_total_n"].as_f64().unwrap(),
            want["tilt_n"].as_f64().unwrap(),
        );
        let tag = format!("case l1ex={l1} l2ex={l2}");
        let pose = numerical::pose(&m, l1, l2).unwrap_or_else(|e| panic!("{tag}: {e}"));
        let fnum = numerical::forces(&m, &pose, ext, ON).unwrap();
        force_close(fnum.lift_total, lift, &format!("{tag} numerical lift"));
        force_close(fnum.tilt, tilt, &format!("{tag} numerical tilt"));
        let pa = kinematics::forward(&m, l1, l2).unwrap();
        let fa = statics::forces(&m, &pa, ext, ON);
        force_close(fa.lift_total, lift, &format!("{tag} analytical lift"));
        force_close(fa.tilt, tilt, &format!("{tag} analytical tilt"));
        // And every reaction agrees between the two models with the masses on.
        for ((name, r), (_, s)) in fnum
            .reactions
            .named()
            .iter()
            .zip(fa.reactions.named().iter())
        {
            vec_close(*r, *s, &format!("{tag} reaction {name}"));
        }
        force_close(fnum.link_tension, fa.link_tension, &format!("{tag} link"));
        // The estimate inverts the forces with the masses on (round trip to the load).
        let e = numerical::estimate(&m, &pose, fnum.lift_total, fnum.tilt, ON).unwrap();
        assert!(
            (e.force - ext).norm() < 1e-6 * (1.0 + ext.norm()) / e.obs.abs().min(1.0),
            "{tag}: {}",
            e.force
        );
        n += 1;
    }
    assert_eq!(n, 43, "reachable vector cases");
}

#[test]
fn with_minor_masses_the_chassis_carries_every_weight_and_the_load() {
    // Vertical identity (docs/model.md §6): O_z + A_z + C_z = weight of boom, bellcrank,
    // bucket, link and all cylinder cases and rods, plus the downward external load.
    let m = machine();
    let total_kg = m.boom.mass
        + m.bellcrank.mass
        + m.bucket.mass
        + m.link_mass
        + m.lift.count as Real * (m.lift.case_mass + m.lift.rod_mass)
        + m.tilt.count as Real * (m.tilt.case_mass + m.tilt.rod_mass);
    let ext = v2(-8_000.0, -25_000.0);
    for (l1, l2) in [
        (0.0, 0.0),
        (0.2, 0.5),
        (0.5, 0.126),
        (0.828, 0.6294),
        (0.44, 0.37),
    ] {
        let pose = numerical::pose(&m, l1, l2).unwrap();
        let f = numerical::forces(&m, &pose, ext, ON).unwrap();
        let r = f.reactions;
        let want = total_kg * m.gravity - ext.y;
        assert!(
            (r.o.y + r.a.y + r.c.y - want).abs() < 1e-9 * want,
            "l1ex={l1} l2ex={l2}: {} vs {want}",
            r.o.y + r.a.y + r.c.y
        );
        // Horizontally the chassis takes the external force alone.
        assert!((r.o.x + r.a.x + r.c.x + ext.x).abs() < 1e-6, "horizontal");
        // With cylinder weights the rod-end reaction is no longer along the axis:
        // the hydraulic force is the driver's multiplier, not B's axial component.
        let u = (pose.b - pose.a).normalize();
        assert!(
            (r.b.dot(&u) - f.lift_total).abs() > 1.0,
            "rod weight shows in B"
        );
    }
}

#[test]
fn newton_converges_from_the_nominal_start_over_the_whole_reachable_grid() {
    // Every grid point the analytical model calls reachable is solved from the
    // nominal start on the right branch; every other point fails with the same
    // conditions (stroke, triangle, stop) as the analytical model.
    let m = machine();
    let n = 41;
    let mut worst = 0;
    for i in 0..n {
        for j in 0..n {
            let (l1, l2) = (at(i, n, m.lift.stroke), at(j, n, m.tilt.stroke));
            match (
                kinematics::forward(&m, l1, l2),
                numerical::solve(&m, l1, l2, Start::Nominal),
            ) {
                (Ok(_), Ok(s)) => worst = worst.max(s.iterations),
                (Err(a), Err(ModelError::Unreachable(b))) => {
                    // Same conditions; a stop's angle agrees to round-off.
                    assert_eq!(
                        a.conditions.len(),
                        b.conditions.len(),
                        "l1ex={l1} l2ex={l2}"
                    );
                    for (x, y) in a.conditions.iter().zip(&b.conditions) {
                        match (x, y) {
                            (
                                Condition::Stop {
                                    value: v,
                                    limit: la,
                                    dump: da,
                                },
                                Condition::Stop {
                                    value: w,
                                    limit: lb,
                                    dump: db,
                                },
                            ) => {
                                assert!(
                                    (v - w).abs() < 1e-10 && la == lb && da == db,
                                    "{x:?} vs {y:?}"
                                )
                            }
                            _ => assert_eq!(x, y),
                        }
                    }
                }
                (a, b) => panic!("l1ex={l1} l2ex={l2}: analytical {a:?}, numerical {b:?}"),
            }
        }
    }
    assert!(worst < 3 * numerical::positions::MAX_ITERATIONS);
}

#[test]
fn unreachable_conditions_come_in_the_order_stroke_triangle_stop() {
    let m = machine();
    // Lift beyond its stroke, tilt below zero: two stroke conditions, lift first.
    let Err(ModelError::Unreachable(u)) = numerical::pose(&m, 0.9, -0.01) else {
        panic!()
    };
    assert!(matches!(
        u.conditions[0],
        Condition::Stroke {
            cylinder: "lift",
            ..
        }
    ));
    assert!(matches!(
        u.conditions[1],
        Condition::Stroke {
            cylinder: "tilt",
            ..
        }
    ));
    // The vectors' case (0.8, 0.0346): only the dump stop, at -90.366 deg.
    let Err(ModelError::Unreachable(u)) = numerical::pose(&m, 0.8, 0.0346) else {
        panic!()
    };
    assert_eq!(
        u.to_string(),
        "pose unreachable: bucket angle relative to the boom -90.366 deg is below the dump stop -84.64 deg"
    );
    // A lift length far outside the stroke opens the lift triangle too.
    let Err(ModelError::Unreachable(u)) = numerical::pose(&m, 5.0, 0.3) else {
        panic!()
    };
    assert_eq!(u.conditions[1], Condition::Triangle { name: "O-A-B" });
}

#[test]
fn a_solver_failure_is_a_solver_error_naming_the_pose_and_the_loop() {
    // Turned half a turn, the start lies beyond reach of the right branch: the
    // facade's error says which pose and which loop, never a silent wrong answer.
    let m = machine();
    let mut bad = numerical::solve(&m, 0.3, 0.3, Start::Nominal)
        .unwrap()
        .angles;
    bad.bucket += 2.8;
    bad.link -= 2.8;
    let Err(ModelError::Solver(msg)) = numerical::solve(&m, 0.3, 0.3, Start::From(bad)) else {
        panic!()
    };
    assert!(msg.starts_with("at L1ex 0.3000 m, L2ex 0.3000 m: Newton iteration did not converge on the link loop H-F-G"), "{msg}");
    assert_eq!(
        ModelError::Solver(msg.clone()).to_string(),
        format!("numerical model: {msg}")
    );
}

/// Tilt force (N) over L2ex at fixed L1ex by the numerical model (no payload).
fn tilt_curve(m: &Machine, l1: Real, opts: Options, steps: usize) -> Vec<(Real, Real)> {
    (0..=steps)
        .map(|j| {
            let l2 = m.tilt.stroke * j as Real / steps as Real;
            let pose = numerical::pose(m, l1, l2).unwrap();
            (
                l2,
                numerical::forces(m, &pose, Vec2::zeros(), opts)
                    .unwrap()
                    .tilt,
            )
        })
        .collect()
}

#[test]
fn tilt_force_at_l1ex_0_5_rises_to_a_peak_near_l2ex_0_126_then_falls() {
    // docs/model.md §8: at L1ex = 0.5 the tilt force is 21.1 kN at L2ex = 0, peaks at
    // 29.6 kN at L2ex = 0.126 m (within 0.10-0.15 m) and ends near -0.4 kN. The
    // figures are given to 0.1 kN and 1 mm: tolerances 0.1 kN and 2 mm.
    let m = machine();
    let curve = tilt_curve(&m, 0.5, OFF, 6294);
    let (l2_peak, peak) = curve
        .iter()
        .copied()
        .fold((0.0, Real::MIN), |a, b| if b.1 > a.1 { b } else { a });
    assert!((0.10..=0.15).contains(&l2_peak), "peak at {l2_peak}");
    assert!((l2_peak - 0.126).abs() <= 0.002, "peak at {l2_peak}");
    assert!((peak - 29_600.0).abs() <= 100.0, "peak {peak}");
    assert!(
        (curve[0].1 - 21_100.0).abs() <= 100.0,
        "start {}",
        curve[0].1
    );
    assert!(
        (curve.last().unwrap().1 + 400.0).abs() <= 100.0,
        "end {}",
        curve.last().unwrap().1
    );
    // After the peak it falls all the way (over-running load).
    let after: Vec<_> = curve.iter().filter(|p| p.0 > l2_peak).collect();
    assert!(
        after.windows(2).all(|w| w[1].1 < w[0].1),
        "falls monotonically after the peak"
    );
}

#[test]
fn with_l2ex_0_the_boom_rises_to_l1ex_0_58() {
    // docs/model.md §8: with the tilt cylinder retracted the dump stop binds above
    // L1ex ~ 0.58 m. Bisect the numerical model's reachability; 0.58 is given to
    // 0.01 m, so the tolerance is 0.005 m.
    let m = machine();
    let reachable = |l1: Real| numerical::pose(&m, l1, 0.0).is_ok();
    assert!(reachable(0.0) && !reachable(m.lift.stroke));
    let (mut lo, mut hi) = (0.0, m.lift.stroke);
    while hi - lo > 1e-6 {
        let mid = 0.5 * (lo + hi);
        if reachable(mid) { lo = mid } else { hi = mid }
    }
    assert!((lo - 0.58).abs() <= 0.005, "limit {lo}");
    // Just past the limit the reason is the dump stop.
    let Err(ModelError::Unreachable(u)) = numerical::pose(&m, hi + 1e-4, 0.0) else {
        panic!()
    };
    assert!(
        matches!(u.conditions[..], [Condition::Stop { dump: true, .. }]),
        "{u}"
    );
}

#[test]
fn lift_force_at_l2ex_0_4_rises_from_84_1_to_107_2_kn() {
    // docs/model.md §8: at L2ex = 0.4 the lift force rises from 84.1 to 107.2 kN over the
    // stroke (figures to 0.1 kN), towards a semi-plateau.
    let m = machine();
    let lift = |l1: Real| {
        let pose = numerical::pose(&m, l1, 0.4).unwrap();
        numerical::forces(&m, &pose, Vec2::zeros(), OFF)
            .unwrap()
            .lift_total
    };
    assert!((lift(0.0) - 84_100.0).abs() <= 100.0, "{}", lift(0.0));
    assert!(
        (lift(m.lift.stroke) - 107_200.0).abs() <= 100.0,
        "{}",
        lift(m.lift.stroke)
    );
    let curve: Vec<Real> = (0..=40).map(|i| lift(at(i, 41, m.lift.stroke))).collect();
    assert!(
        curve.windows(2).all(|w| w[1] > w[0]),
        "rises over the whole stroke"
    );
    // Semi-plateau: the last quarter of the stroke adds less than the first.
    assert!(curve[40] - curve[30] < curve[10] - curve[0]);
}

/// (min, max) over the reachable 41 x 41 grid of what the minor masses add to a force.
fn minor_mass_effect(m: &Machine, pick: fn(&loadercal::model::Forces) -> Real) -> (Real, Real) {
    let (mut lo, mut hi) = (Real::MAX, Real::MIN);
    let n = 41;
    for i in 0..n {
        for j in 0..n {
            let (l1, l2) = (at(i, n, m.lift.stroke), at(j, n, m.tilt.stroke));
            let Ok(sol) = numerical::solve(m, l1, l2, Start::Nominal) else {
                continue;
            };
            let on = pick(&numerical::forces_at(m, &sol, Vec2::zeros(), ON).unwrap());
            let off = pick(&numerical::forces_at(m, &sol, Vec2::zeros(), OFF).unwrap());
            lo = lo.min(on - off);
            hi = hi.max(on - off);
        }
    }
    (lo, hi)
}

#[test]
fn minor_masses_add_7_1_to_8_3_kn_to_the_lift_force() {
    // docs/model.md §8: with the link and cylinder masses the lift force is 7.1-8.3 kN
    // higher (over the reachable workspace; figures to 0.1 kN).
    let (lo, hi) = minor_mass_effect(&machine(), |f| f.lift_total);
    assert!(
        (lo - 7_100.0).abs() <= 100.0 && (hi - 8_300.0).abs() <= 100.0,
        "{lo} .. {hi}"
    );
}

#[test]
fn minor_masses_change_the_tilt_force_by_minus_0_7_to_plus_1_1_kn() {
    // docs/model.md §8: with the masses the tilt force is -0.7 to +1.1 kN different
    // (over the reachable workspace, figures to 0.1 kN), lower at large tilt extensions.
    let m = machine();
    let (lo, hi) = minor_mass_effect(&m, |f| f.tilt);
    assert!(
        (lo + 700.0).abs() <= 100.0 && (hi - 1_100.0).abs() <= 100.0,
        "{lo} .. {hi}"
    );
    let pose = numerical::pose(&m, 0.44, m.tilt.stroke).unwrap();
    let tilt = |o| numerical::forces(&m, &pose, Vec2::zeros(), o).unwrap().tilt;
    assert!(tilt(ON) < tilt(OFF), "lower at full tilt extension");
}

#[test]
fn sweep_prints_the_statistics_of_both_models_identically_run_to_run() {
    // The JSON keys the issue names; the numerical model sweeps to the same numbers
    // (same physics); two runs give the same bytes (fixed-order reductions).
    let dir = crate::util::tempdir();
    // The massless-link model (the statistics below are the thesis's).
    let args = [
        "sweep",
        "--n",
        "40",
        "--format",
        "json",
        "--no-minor-masses",
    ];
    let a = crate::util::run_expect(dir.path(), &args, 0);
    let b = crate::util::run_expect(dir.path(), &args, 0);
    assert_eq!(a.stdout, b.stdout, "same output run to run");
    let v = crate::util::json(&a);
    let num = crate::util::json(&crate::util::run_expect(
        dir.path(),
        &[
            "sweep",
            "--n",
            "40",
            "--format",
            "json",
            "--model",
            "numerical",
            "--no-minor-masses",
        ],
        0,
    ));
    // 40 x 40 grid minus the dump-stop corner (high lift, tilt retracted).
    let reachable = v["reachable"].as_u64().unwrap();
    assert!(reachable > 1500 && reachable < 1600, "{reachable}");
    assert_eq!(num["reachable"], v["reachable"]);
    for key in ["theta_bkt_deg", "lift_total_n", "tilt_n"] {
        for s in ["min", "max", "mean"] {
            let (x, y) = (v[key][s].as_f64().unwrap(), num[key][s].as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-6 * x.abs().max(1.0),
                "{key}.{s}: {x} vs {y}"
            );
        }
    }
    // The vectors' corner case (0, 0): theta_bkt -95.036 deg is the grid's minimum.
    assert!((v["theta_bkt_deg"]["min"].as_f64().unwrap() + 95.03599965582286).abs() < 1e-9);
    let on = crate::util::json(&crate::util::run_expect(
        dir.path(),
        &["sweep", "--n", "40", "--format", "json", "--minor-masses"],
        0,
    ));
    let d =
        on["lift_total_n"]["mean"].as_f64().unwrap() - v["lift_total_n"]["mean"].as_f64().unwrap();
    assert!(
        d > 7_100.0 && d < 8_300.0,
        "the minor masses add {d} N on average"
    );
}

#[test]
fn sweep_refuses_a_grid_of_one_point() {
    let dir = crate::util::tempdir();
    let out = crate::util::run_expect(dir.path(), &["sweep", "--n", "1"], 2);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--n 1: expected at least 2 grid points per stroke"),
        "{err}"
    );
}

#[test]
fn compare_models_writes_figures_data_and_a_summary() {
    let dir = crate::util::tempdir();
    let out = crate::util::run_expect(
        dir.path(),
        &[
            "compare-models",
            "--n",
            "25",
            "--out",
            "cmp",
            "--format",
            "json",
        ],
        0,
    );
    let v = crate::util::json(&out);
    assert_eq!(v["reach_disagreements"], 0);
    for stem in [
        "boom-angle",
        "bucket-angle",
        "bucket-angle-difference",
        "lift-force",
        "tilt-force",
    ] {
        for ext in ["png", "svg"] {
            let p = dir.path().join("cmp").join(format!("{stem}.{ext}"));
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{}",
                p.display()
            );
        }
    }
    for csv in [
        "boom-angle",
        "bucket-angle",
        "lift-force",
        "tilt-force",
        "differences",
    ] {
        assert!(
            dir.path().join("cmp").join(format!("{csv}.csv")).exists(),
            "{csv}.csv"
        );
    }
    // Same physics: round-off; the minor masses add 7.1-8.3 kN of lift (docs/model.md §8).
    for d in v["differences"].as_array().unwrap() {
        let (models, max_abs) = (
            d["models"].as_str().unwrap(),
            d["max_abs"].as_f64().unwrap(),
        );
        if models.contains("with minor masses") {
            if d["quantity"].as_str().unwrap().starts_with("lift") {
                assert!(
                    d["min"].as_f64().unwrap() > 7_000.0 && max_abs < 8_400.0,
                    "{d}"
                );
            }
        } else {
            assert!(max_abs < 1e-6, "{d}");
        }
    }
    // The lift CSV has one row per grid point plus the header.
    let lift = std::fs::read_to_string(dir.path().join("cmp/lift-force.csv")).unwrap();
    assert_eq!(lift.lines().count(), 26);
    assert!(lift.starts_with("l2ex [m],l1ex [m],lift force total analytical [N]"));
    // A fixed extension outside the stroke is refused with the flag and the range.
    let bad = crate::util::run_expect(
        dir.path(),
        &["compare-models", "--l1ex-fixed", "0.2,0.9"],
        2,
    );
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("--l1ex-fixed 0.9: expected lift extensions in m within [0, 0.828]"),
        "{err}"
    );
}
