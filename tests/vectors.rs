//! The shared independent vectors (tests/data/vectors/reference-16t.json, from a
//! separate numpy implementation of docs/model.md): every case, every point, angle, force
//! and reaction of the analytical model; the pressure cases; the unreachable cases.

use loadercal::machine::Machine;
use loadercal::math::{deg, v2};
use loadercal::model::{Options, kinematics, statics};
use serde_json::Value;

fn vectors() -> Value {
    let path = crate::util::root().join("tests/data/vectors/reference-16t.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn machine() -> Machine {
    Machine::load(&crate::util::root().join("calibrations/reference-16t.toml")).unwrap()
}

/// Forces within 1e-6 relative or 1e-3 N, whichever is larger (issue 2, item 8).
fn force_close(got: f64, want: f64, what: &str) {
    let tol = (1e-6 * want.abs()).max(1e-3);
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (tol {tol})"
    );
}

fn close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (tol {tol})"
    );
}

fn ext_of(case: &Value) -> loadercal::math::Vec2 {
    v2(
        case["fx"].as_f64().unwrap_or(0.0),
        case["fz"].as_f64().unwrap_or(0.0),
    )
}

#[test]
fn every_reachable_case_matches_points_angles_forces_reactions() {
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
        let tag = format!("case l1ex={l1} l2ex={l2}");
        let pose = kinematics::forward(&m, l1, l2).unwrap_or_else(|e| panic!("{tag}: {e}"));
        close(
            deg(pose.theta_boom),
            case["theta_boom_deg"].as_f64().unwrap(),
            1e-9,
            &tag,
        );
        close(
            deg(pose.theta_bkt),
            case["theta_bkt_deg"].as_f64().unwrap(),
            1e-9,
            &tag,
        );
        close(
            deg(pose.bellcrank_rel()),
            case["bellcrank_rel_deg"].as_f64().unwrap(),
            1e-9,
            &tag,
        );
        close(
            deg(pose.bucket_rel()),
            case["bucket_rel_deg"].as_f64().unwrap(),
            1e-9,
            &tag,
        );
        for (name, p) in pose.points() {
            let want = &case["points"][name];
            close(
                p.x,
                want[0].as_f64().unwrap(),
                1e-9,
                &format!("{tag} point {name} x"),
            );
            close(
                p.y,
                want[1].as_f64().unwrap(),
                1e-9,
                &format!("{tag} point {name} z"),
            );
        }
        let f = statics::forces(&m, &pose, ext_of(case), Options::default());
        force_close(
            f.lift_total,
            case["lift_total_n"].as_f64().unwrap(),
            &format!("{tag} lift_total"),
        );
        force_close(
            f.lift_per_cylinder(&m),
            case["lift_per_cylinder_n"].as_f64().unwrap(),
            &format!("{tag} lift/cyl"),
        );
        force_close(
            f.tilt,
            case["tilt_n"].as_f64().unwrap(),
            &format!("{tag} tilt"),
        );
        force_close(
            f.link_tension,
            case["link_tension_n"].as_f64().unwrap(),
            &format!("{tag} link"),
        );
        for (name, r) in f.reactions.named() {
            let want = &case["reactions"][name];
            force_close(
                r.x,
                want[0].as_f64().unwrap(),
                &format!("{tag} reaction {name} x"),
            );
            force_close(
                r.y,
                want[1].as_f64().unwrap(),
                &format!("{tag} reaction {name} z"),
            );
        }
        let p = &case["pressures_bar"];
        close(
            f.lift_holding_pressure(&m) / 1e5,
            p["lift_piston"].as_f64().unwrap(),
            1e-6,
            &format!("{tag} p lift"),
        );
        close(
            f.tilt_holding_pressure(&m) / 1e5,
            p["tilt_piston"].as_f64().unwrap(),
            1e-6,
            &format!("{tag} p tilt"),
        );
        // The inverse problem fed this case's own forces gives the external force back.
        let e = statics::estimate(&m, &pose, f.lift_total, f.tilt, Options::default());
        let want = &case["estimate_from_forces"];
        close(
            e.obs,
            want["obs"].as_f64().unwrap(),
            1e-9,
            &format!("{tag} obs"),
        );
        let ext = ext_of(case);
        close(e.force.x, ext.x, 1e-6, &format!("{tag} estimate fx"));
        close(e.force.y, ext.y, 1e-6, &format!("{tag} estimate fz"));
        n += 1;
    }
    // The file holds 43 reachable cases; a silent filter would pass on none.
    assert_eq!(n, 43);
}

#[test]
fn pressure_cases_give_force_and_payload() {
    let m = machine();
    let v = vectors();
    let mut n = 0;
    for case in v["pressure_cases"].as_array().unwrap() {
        n += 1;
        let g = |k: &str| case[k].as_f64().unwrap();
        let tag = format!("pressure case l1ex={} l2ex={}", g("l1ex"), g("l2ex"));
        let lift = m
            .lift
            .force_from_pressures(g("p_lift_piston_bar") * 1e5, g("p_lift_rod_bar") * 1e5);
        let tilt = m
            .tilt
            .force_from_pressures(g("p_tilt_piston_bar") * 1e5, g("p_tilt_rod_bar") * 1e5);
        force_close(lift, g("lift_per_cylinder_n"), &tag);
        force_close(lift * m.lift.count as f64, g("lift_total_n"), &tag);
        force_close(tilt, g("tilt_n"), &tag);
        let pose = kinematics::forward(&m, g("l1ex"), g("l2ex")).unwrap();
        let e = statics::estimate(
            &m,
            &pose,
            lift * m.lift.count as f64,
            tilt,
            Options::default(),
        );
        force_close(e.force.x, g("fx_n"), &format!("{tag} fx"));
        force_close(e.force.y, g("fz_n"), &format!("{tag} fz"));
        close(
            e.payload_kg(&m),
            g("payload_kg"),
            1e-6 * g("payload_kg").abs(),
            &format!("{tag} payload"),
        );
        for (name, r) in e.reactions.named() {
            let want = &case["reactions"][name];
            force_close(
                r.x,
                want[0].as_f64().unwrap(),
                &format!("{tag} reaction {name} x"),
            );
            force_close(
                r.y,
                want[1].as_f64().unwrap(),
                &format!("{tag} reaction {name} z"),
            );
        }
    }
    // The file holds 3 pressure cases; an emptied list would pass on none.
    assert_eq!(n, 3, "pressure cases");
}

#[test]
fn unreachable_cases_are_refused_with_the_vectors_reason() {
    let m = machine();
    let v = vectors();
    let mut n = 0;
    for case in v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["reachable"] == false)
    {
        let (l1, l2) = (
            case["l1ex"].as_f64().unwrap(),
            case["l2ex"].as_f64().unwrap(),
        );
        let err = kinematics::forward(&m, l1, l2).unwrap_err();
        let why = case["why"].as_str().unwrap();
        assert!(
            err.to_string().contains(why),
            "l1ex={l1} l2ex={l2}: got `{err}`, want `{why}`"
        );
        let rel = deg(err.bucket_rel.unwrap());
        close(
            rel,
            case["bucket_rel_deg"].as_f64().unwrap(),
            1e-9,
            "bucket_rel of an unreachable case",
        );
        n += 1;
    }
    assert_eq!(n, 4);
}
