//! `loadercal pile` and `analysis::pile` (docs/model.md §15): hand-calculated values of
//! the default run, the payload check, Coulomb's K_p against Rankine and a textbook
//! value, and the named errors for bad parameters and trajectories.

use approx::assert_relative_eq;
use loadercal::analysis::pile::{self, Params, PileError, Trajectory, coulomb_passive};

use crate::util;

const G: f64 = 9.81;
const RHO: f64 = 2670.0;
const W: f64 = 2.7;
/// S = width x edge thickness = 2.7 m x 0.03 m.
const S: f64 = 0.081;
/// k_c / b + k_phi with b = 0.03 / 2 m: 5270 / 0.015 + 1 515 040 = 1 866 373.33 N/m^3.
const BEKKER: f64 = 5270.0 / 0.015 + 1_515_040.0;
const PHI: f64 = 30.0 * std::f64::consts::PI / 180.0;
const MU: f64 = 0.28;

fn default_run() -> pile::Run {
    let p = Params::default_params().unwrap();
    pile::simulate(&p, &Trajectory::default_for(&p)).unwrap()
}

/// The sample at time `t` of the 1 ms default series.
fn at(r: &pile::Run, t: f64) -> usize {
    let k = (t / 0.001).round() as usize;
    assert_relative_eq!(r.t[k], t, max_relative = 1e-12);
    k
}

/// Default path z = h_p (x / l_p)^2 = 3 (x / 1.5)^2, x = 0.25 t; surface z_s = 2 x.
/// H = z_s - z. kappa = atan(dz/dx) = atan(2 * 3 x / 1.5^2) (central differences of
/// a parabola are exact). Swept area A(x) = int_0^x (2 s - 4/3 s^2) ds = x^2 - 4/9 x^3.
/// K_p = tan^2(60 deg) = 3. zeta = t / 4 rad up to 4 s, then 1 rad.
struct Hand {
    t: f64,
    h: f64,
    kappa_tan: f64,
    area: f64,
    zeta: f64,
}

fn check_instant(r: &pile::Run, hand: &Hand) {
    let k = at(r, hand.t);
    let f1 = BEKKER * hand.h * S;
    let f5 = 0.5 * 3.0 * RHO * G * hand.h * hand.h * W;
    let f3 = RHO * W * hand.area * G;
    let f4 = MU * (f3 * hand.zeta.cos() + f5 * (PHI - hand.zeta).cos());
    let kappa = hand.kappa_tan.atan();
    let k_emp = r.summary.f1_empirical_k;
    let f1e = k_emp * kappa.cos() * RHO * hand.h * S * G;
    assert_relative_eq!(r.h[k], hand.h, max_relative = 1e-12);
    assert_relative_eq!(r.kappa[k], kappa, max_relative = 1e-9);
    assert_relative_eq!(r.f1_bekker[k], f1, max_relative = 1e-12);
    assert_relative_eq!(r.f1_empirical[k], f1e, max_relative = 1e-9);
    assert_relative_eq!(r.f5[k], f5, max_relative = 1e-12);
    // The swept area is a trapezoid sum over 0.25 mm steps: error l_p h^2 f''/12 ~ 1e-8.
    assert_relative_eq!(r.area[k], hand.area, max_relative = 1e-6);
    assert_relative_eq!(r.f3[k], f3, max_relative = 1e-6);
    assert_relative_eq!(r.f4[k], f4, max_relative = 1e-6);
    assert!(
        r.sliding[k],
        "the material slides while the bucket moves through the pile"
    );
}

#[test]
fn hand_calculated_values_at_three_instants() {
    let r = default_run();
    // t = 1.5 s: x = 0.375, z = 3 (0.25)^2 = 0.1875, z_s = 0.75 -> H = 0.5625 m;
    // dz/dx = 6 * 0.375 / 2.25 = 1 (kappa 45 deg); A = 0.375^2 - 4/9 0.375^3 = 0.1171875 m^2;
    // F1 = 1 866 373.33 * 0.5625 * 0.081 = 85 036.6 N; zeta = 0.375 rad.
    check_instant(
        &r,
        &Hand {
            t: 1.5,
            h: 0.5625,
            kappa_tan: 1.0,
            area: 0.1171875,
            zeta: 0.375,
        },
    );
    // t = 3 s: x = 0.75, z = 0.75, z_s = 1.5 -> H = 0.75 m (the peak); dz/dx = 2;
    // A = 0.5625 - 4/9 0.421875 = 0.375 m^2 (half of the total, by symmetry);
    // F1 = 113 382.18 N, F5 = 0.5 * 3 * 2670 * 9.81 * 0.5625 * 2.7 = 59 670.2 N,
    // F3 = 2670 * 2.7 * 0.375 * 9.81 = 26 520.1 N, F4 = 0.28 (F3 cos 0.75 + F5 cos(30 deg - 0.75)) = 21 714.6 N.
    check_instant(
        &r,
        &Hand {
            t: 3.0,
            h: 0.75,
            kappa_tan: 2.0,
            area: 0.375,
            zeta: 0.75,
        },
    );
    assert_relative_eq!(r.f1_bekker[at(&r, 3.0)], 113_382.18, max_relative = 1e-6);
    assert_relative_eq!(r.f5[at(&r, 3.0)], 59_670.25, max_relative = 1e-5);
    assert_relative_eq!(r.f4[at(&r, 3.0)], 21_714.6, max_relative = 1e-4);
    // t = 4.5 s: x = 1.125, z = 1.6875, z_s = 2.25 -> H = 0.5625; dz/dx = 3;
    // A = 1.265625 - 4/9 1.423828125 = 0.6328125 m^2; the tilt holds at 1 rad.
    check_instant(
        &r,
        &Hand {
            t: 4.5,
            h: 0.5625,
            kappa_tan: 3.0,
            area: 0.6328125,
            zeta: 1.0,
        },
    );
}

#[test]
fn summary_peaks_and_the_tuned_k() {
    let r = default_run();
    let s = &r.summary;
    assert_relative_eq!(s.duration_s, 6.0, max_relative = 1e-12); // l_p / v = 1.5 / 0.25
    assert_relative_eq!(s.h_max_m, 0.75, max_relative = 1e-12); // h_p / 4 at x = l_p / 2
    assert_relative_eq!(s.h_max_t_s, 3.0, max_relative = 1e-12);
    // F1 and F5 peak when the sinkage depth peaks, and vanish when the bucket leaves.
    assert_eq!(s.f1_bekker_peak_t_s, s.h_max_t_s);
    assert_eq!(s.f5_peak_t_s, s.h_max_t_s);
    let last = r.t.len() - 1;
    assert_eq!((r.f1_bekker[last], r.f5[last], r.f4[last]), (0.0, 0.0, 0.0));
    // F3 rises monotonically.
    assert!(r.f3.windows(2).all(|w| w[1] >= w[0]));
    // K: cos(kappa) H peaks where d/du [3 (u - u^2) / sqrt(1 + 16 u^2)] = 0, i.e.
    // 16 u^3 + 2 u - 1 = 0, u = 0.294877 (x = 0.4423 m, t = 1.769 s), where
    // cos(kappa) H = 0.403381; K = 113 382.18 / (2670 * 9.81 * 0.081 * 0.403381) = 132.4842.
    assert_relative_eq!(s.f1_empirical_k, 132.484168, max_relative = 1e-6);
    assert_relative_eq!(
        s.f1_empirical_peak_n,
        s.f1_bekker_peak_n,
        max_relative = 1e-12
    );
    assert!(
        (s.f1_empirical_peak_t_s - 1.769).abs() < 0.002,
        "{}",
        s.f1_empirical_peak_t_s
    );
    // Phases: crowding to the H peak, filling while the tilt rises (to 4 s), rollback to the exit.
    let ph = &s.phases;
    assert_eq!(ph.crowding.map(|p| (p.start_s, p.end_s)), Some((0.0, 3.0)));
    assert_eq!(ph.filling.map(|p| (p.start_s, p.end_s)), Some((3.0, 4.0)));
    assert_eq!(ph.rollback.map(|p| (p.start_s, p.end_s)), Some((4.0, 6.0)));
}

#[test]
fn payload_check_default() {
    // Area between z = 2x and z = 4/3 x^2 over 0..1.5 m: h_p l_p / 6 = 0.75 m^2;
    // volume 0.75 * 2.7 = 2.025 m^3; payload 2.025 * 2670 * 9.81 = 53 040.2175 N.
    let s = default_run().summary;
    assert_relative_eq!(s.area_m2, 0.75, max_relative = 1e-6);
    assert_relative_eq!(s.volume_m3, 2.025, max_relative = 1e-6);
    assert_relative_eq!(s.payload_check_n, 53_040.217_5, max_relative = 1e-6);
    assert_relative_eq!(s.f3_final_n, 53_040.217_5, max_relative = 1e-6);
    assert!(s.payload_check_ok && s.payload_check_rel_diff.abs() < 1e-9);
}

#[test]
fn payload_check_of_a_path_with_a_corner_read_from_csv() {
    // Enters the face horizontally at z = 0.2 m (surface 2x meets it at x = 0.1 m),
    // runs to x = 0.5 m, then rises vertically out of the pile (surface 1.0 m there).
    // Swept area: the triangle (0.1, 0.2), (0.5, 0.2), (0.5, 1.0) = 0.5 * 0.4 * 0.8 = 0.16 m^2.
    let mut csv = String::from("t [s],x [mm],z [m],tilt [deg]\n");
    let mut pts: Vec<(f64, f64)> = (0..=6).map(|i| (-0.1 + 0.1 * f64::from(i), 0.2)).collect();
    pts.extend((1..=5).map(|i| (0.5, 0.2 + 0.2 * f64::from(i))));
    for (i, (x, z)) in pts.iter().enumerate() {
        csv.push_str(&format!(
            "{},{},{},{}\n",
            0.4 * i as f64,
            x * 1e3,
            z,
            2.0 * i as f64
        ));
    }
    let tr = Trajectory::from_csv(&csv, "corner.csv").unwrap();
    assert_relative_eq!(tr.tilt[1], 2f64.to_radians(), max_relative = 1e-12);
    let p = Params::default_params().unwrap();
    let r = pile::simulate(&p, &tr).unwrap();
    let s = &r.summary;
    assert_relative_eq!(s.area_m2, 0.16, max_relative = 1e-9);
    assert_relative_eq!(s.f3_final_n, 0.16 * W * RHO * G, max_relative = 1e-9);
    assert!(s.payload_check_ok);
    // The deepest point is the corner (0.5, 0.2): H = 1.0 - 0.2 = 0.8 m.
    assert_relative_eq!(s.h_max_m, 0.8, max_relative = 1e-12);
    // No sliding on the vertical rise (xdot = 0 there once both neighbours are at x = 0.5).
    let k = 8; // pts[8] = (0.5, 0.6)
    assert!(!r.sliding[k] && r.f4[k] == 0.0);
}

#[test]
fn k_p_reduces_to_rankine_for_a_vertical_wall_without_friction_on_a_level_surface() {
    for phi_deg in [5.0, 15.0, 25.0, 30.0, 37.5, 45.0, 60.0] {
        let phi = f64::to_radians(phi_deg);
        let rankine = (std::f64::consts::FRAC_PI_4 + phi / 2.0).tan().powi(2);
        let kp = coulomb_passive(phi, 0.0, std::f64::consts::FRAC_PI_2, 0.0).unwrap();
        assert_relative_eq!(kp, rankine, max_relative = 1e-12);
    }
}

#[test]
fn k_p_with_wall_friction_matches_the_hand_value() {
    // phi 30, delta 10, beta_w 90, i 0: sin^2(60) / (sin(100) [1 - sqrt(sin 40 sin 30 / sin 100)]^2)
    // = 0.75 / (0.984808 * (1 - 0.571272)^2) = 4.1433 (Coulomb tables list 4.14).
    let r = f64::to_radians;
    let kp = coulomb_passive(r(30.0), r(10.0), r(90.0), 0.0).unwrap();
    assert_relative_eq!(kp, 4.1433, max_relative = 1e-4);
}

fn params_err(toml: &str) -> PileError {
    Params::from_toml(Some((toml, "bad.toml"))).unwrap_err()
}

#[test]
fn named_parameter_errors() {
    // i = -40 deg with phi = 30 deg: sin(phi + i) = sin(-10 deg) < 0.
    let e = params_err("[passive]\nbackfill_slope_deg = -40.0\n");
    assert!(matches!(e, PileError::NegativeRadicand { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.starts_with("bad.toml: ") && msg.contains("negative radicand"),
        "{msg}"
    );
    // i >= phi.
    let e = params_err("[passive]\nbackfill_slope_deg = 30.0\n");
    assert!(matches!(e, PileError::BackfillSlope { .. }), "{e:?}");
    assert!(e.to_string().contains("passive.backfill_slope_deg"), "{e}");
    // The thesis's pile face as the backfill slope: 63.44 deg > phi.
    assert!(matches!(
        params_err("[passive]\nbackfill_slope_deg = 63.44\n"),
        PileError::BackfillSlope { .. }
    ));
    // An angle out of range.
    let e = params_err("[material]\nfriction_angle_deg = 95.0\n").to_string();
    assert!(
        e.contains("material.friction_angle_deg") && e.contains("95") && e.contains("out of range"),
        "{e}"
    );
    // A length that must be positive.
    let e = params_err("[pile]\nheight_m = -3.0\n").to_string();
    assert!(e.contains("pile.height_m") && e.contains("-3"), "{e}");
}

#[test]
fn named_trajectory_errors() {
    let p = Params::default_params().unwrap();
    // Above the pile all along.
    let above = "t [s],x [m],z [m],tilt [rad]\n0,0,1,0\n1,1,3.5,0\n2,2,4,0\n";
    let tr = Trajectory::from_csv(above, "above.csv").unwrap();
    let e = pile::simulate(&p, &tr).unwrap_err();
    assert!(matches!(e, PileError::NeverEnters { .. }), "{e:?}");
    assert!(e.to_string().starts_with("above.csv: "), "{e}");
    // Ends 0.5 m below the surface at x = 1 m (surface 2 m).
    let inside = "t [s],x [m],z [m],tilt [rad]\n0,0,0,0\n1,0.5,0.5,0\n2,1,1.5,0\n";
    let tr = Trajectory::from_csv(inside, "inside.csv").unwrap();
    let e = pile::simulate(&p, &tr).unwrap_err();
    assert!(matches!(e, PileError::EndsInside { .. }), "{e:?}");
    assert!(e.to_string().contains("0.5 m below the surface"), "{e}");
    // A bad cell: file, row, column and value.
    let bad = "t [s],x [m],z [m],tilt [rad]\n0,0,0,0\n1,abc,0.5,0\n";
    let e = Trajectory::from_csv(bad, "bad.csv")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("bad.csv: row 2 (line 3), column `x [m]`") && e.contains("\"abc\""),
        "{e}"
    );
    // A column without a unit, a missing column, time going back.
    let e = Trajectory::from_csv("t [s],x,z [m],tilt [rad]\n0,0,0,0\n", "u.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("column 2 (`x`) has no unit"), "{e}");
    let e = Trajectory::from_csv("t [s],x [m],z [m]\n0,0,0\n", "m.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("no column `tilt`"), "{e}");
    let e = Trajectory::from_csv("t [s],x [m],z [m],tilt [rad]\n0,0,0,0\n0,1,0,0\n", "t.csv")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("row 2 (line 3)") && e.contains("does not increase"),
        "{e}"
    );
    let e = Trajectory::from_csv("t [s],x [m],z [bar],tilt [rad]\n0,0,0,0\n", "q.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`z [bar]`"), "{e}");
}

#[test]
fn the_command_writes_csv_figures_and_json() {
    let dir = util::tempdir();
    let out = util::run_expect(dir.path(), &["pile", "--out", "p", "--format", "json"], 0);
    let j = util::json(&out);
    for key in [
        "duration_s",
        "h_max_m",
        "h_max_t_s",
        "f1_bekker_peak_n",
        "f1_bekker_peak_t_s",
        "f1_empirical_k",
        "f1_empirical_peak_t_s",
        "f3_final_n",
        "f4_peak_n",
        "f4_peak_t_s",
        "f5_peak_n",
        "f5_peak_t_s",
        "area_m2",
        "volume_m3",
        "payload_check_n",
        "phases",
    ] {
        assert!(j.get(key).is_some(), "JSON key {key} missing:\n{j:#}");
    }
    assert_relative_eq!(j["h_max_m"].as_f64().unwrap(), 0.75, max_relative = 1e-12);
    assert_relative_eq!(
        j["payload_check_n"].as_f64().unwrap(),
        53_040.217_5,
        max_relative = 1e-6
    );
    let csv = std::fs::read_to_string(dir.path().join("p/pile-simulation.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("t [s],x [m],z [m],tilt [rad]") && header.contains("F5 [N]"),
        "{header}"
    );
    assert_eq!(
        csv.lines().count(),
        6002,
        "a header and 6001 samples at 1 ms"
    );
    for stem in [
        "pile-path",
        "pile-sinkage",
        "pile-f1",
        "pile-f3",
        "pile-f4",
        "pile-f5",
        "pile-forces",
    ] {
        let png = std::fs::read(dir.path().join(format!("p/{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is a PNG");
        let svg = std::fs::read_to_string(dir.path().join(format!("p/{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{stem}.svg is an SVG");
    }
    // Same inputs, same bytes.
    let again = util::run_expect(
        dir.path(),
        &["pile", "--out", "q", "--format", "json", "-q"],
        0,
    );
    let csv2 = std::fs::read_to_string(dir.path().join("q/pile-simulation.csv")).unwrap();
    assert!(csv == csv2, "the series CSV is deterministic");
    let j2 = util::json(&again);
    assert_eq!(j["f3_final_n"], j2["f3_final_n"]);
}

#[test]
fn the_command_refuses_bad_parameters_with_status_2() {
    let dir = util::tempdir();
    std::fs::write(
        dir.path().join("p.toml"),
        "[passive]\nbackfill_slope_deg = 63.44\n",
    )
    .unwrap();
    let out = util::run_expect(dir.path(), &["pile", "--params", "p.toml", "--out", "o"], 2);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("p.toml") && err.contains("backfill_slope_deg") && err.contains("63.44"),
        "{err}"
    );
    std::fs::write(
        dir.path().join("tr.csv"),
        "t [s],x [m],z [m],tilt [rad]\n0,0,5,0\n1,1,5,0\n",
    )
    .unwrap();
    let out = util::run_expect(
        dir.path(),
        &["pile", "--trajectory", "tr.csv", "--out", "o"],
        2,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("tr.csv") && err.contains("never enters the pile"),
        "{err}"
    );
}

#[test]
fn a_failed_payload_check_exits_with_status_1() {
    // In the pile (H 0.2 m at x = 0.25), out above the face (z 1.5 > 1.0 at x = 0.5),
    // in again (z 1.0 < 1.5 at x = 0.75), out (z 2.5 > 2.0 at x = 1.0). The swept
    // payload counts only the parts below the surface; the outline between the path
    // and the surface subtracts the part above it, so the two disagree.
    let dir = util::tempdir();
    let csv = "t [s],x [m],z [m],tilt [rad]\n0,0,0,0\n1,0.25,0.3,0.1\n2,0.5,1.5,0.2\n3,0.75,1.0,0.3\n4,1.0,2.5,0.4\n";
    std::fs::write(dir.path().join("twice.csv"), csv).unwrap();
    let out = util::run_expect(
        dir.path(),
        &[
            "pile",
            "--trajectory",
            "twice.csv",
            "--out",
            "o",
            "--format",
            "json",
        ],
        1,
    );
    let j = util::json(&out);
    assert_eq!(j["payload_check_ok"], false);
    assert!(String::from_utf8_lossy(&out.stderr).contains("payload check failed"));
}
