//! Every loading cycle of SYNTHETIC multi-cycle logs (`synth --loading-cycles`),
//! weighed by `payload` with the nominal machine and default flags, against the
//! per-cycle truth that synth writes beside each log (issue 14's "Done when").
//!
//! synth's truth is richer than the estimator's model: the payload is a 7-point
//! heap that slumps with the bucket angle and spills after breakout, the pressures
//! come from the numerical model with the heap folded into the bucket body, the
//! carry creeps (a 3 mm drift of the lift), the dig is an edge contact rising to
//! breakout, the dump lets the material go front first; link and cylinder masses,
//! 0.5 bar pressure and 0.02 deg angle noise. A truth cycle is "found" when a
//! weighed cycle's carry window overlaps its carry.

use std::path::Path;

use crate::util::{json, root, run_expect, tempdir};

/// One truth cycle and what `payload` made of it.
struct Case {
    seed: u64,
    truth_kg: f64,
    /// (payload_kg, payload_u_kg) of the weighed cycle over its carry, if any.
    weighed: Option<(f64, f64)>,
}

impl Case {
    fn show(&self) -> String {
        format!(
            "seed {}: truth {:.1} kg, weighed {:?}",
            self.seed, self.truth_kg, self.weighed
        )
    }
    fn error_kg(&self) -> Option<f64> {
        self.weighed.map(|(m, _)| m - self.truth_kg)
    }
    /// Within max(0.5 % of the reading, 15 kg) (issue 14).
    fn within_target(&self) -> bool {
        self.weighed
            .is_some_and(|(m, _)| (m - self.truth_kg).abs() <= (0.005 * m.abs()).max(15.0))
    }
    /// Within 2 standard uncertainties (k = 1) of the truth; a cycle not weighed is not.
    fn within_2u(&self) -> bool {
        self.weighed
            .is_some_and(|(m, u)| (m - self.truth_kg).abs() <= 2.0 * u)
    }
}

/// What a study gives: every truth cycle, and how many cycles `payload` listed
/// (weighed and rejected) in all.
struct Study {
    cases: Vec<Case>,
    listed: usize,
}

/// synth (with the plan's keys `spec`, TOML, on top of the default plan) and
/// payload for each seed; the truth cycles matched to the weighed ones.
fn study(dir: &Path, spec: &str, seeds: &[u64]) -> Study {
    let plan = dir.join("plan.toml");
    std::fs::write(&plan, spec).unwrap();
    let mut cases = Vec::new();
    let mut listed = 0;
    for &seed in seeds {
        let d = dir.join(format!("seed{seed}"));
        let seed_s = seed.to_string();
        run_expect(
            dir,
            &[
                "synth",
                "--loading-spec",
                plan.to_str().unwrap(),
                "--seed",
                &seed_s,
                "--out",
                d.to_str().unwrap(),
                "-q",
            ],
            0,
        );
        let out = run_expect(
            dir,
            &[
                "payload",
                d.join("loading-cycles-synthetic.csv").to_str().unwrap(),
                "--out",
                d.join("out").to_str().unwrap(),
                "--format",
                "json",
                "-q",
            ],
            0,
        );
        let j = json(&out);
        let weighed = j["cycles"].as_array().unwrap();
        listed += weighed.len() + j["rejected_cycles"].as_array().unwrap().len();
        let truth: toml::Value = toml::from_str(
            &std::fs::read_to_string(d.join("loading-cycles-synthetic.truth.toml")).unwrap(),
        )
        .unwrap();
        for t in truth["cycles"].as_array().unwrap() {
            let f = |k: &str| t[k].as_float().unwrap();
            let (c0, c1) = (f("carry_start_s"), f("carry_end_s"));
            let hit = weighed
                .iter()
                .find(|c| c["start_s"].as_f64().unwrap() < c1 && c["end_s"].as_f64().unwrap() > c0);
            cases.push(Case {
                seed,
                truth_kg: f("mass_kg"),
                weighed: hit.map(|c| {
                    (
                        c["payload_kg"].as_f64().unwrap(),
                        c["payload_u_kg"].as_f64().unwrap(),
                    )
                }),
            });
        }
    }
    Study { cases, listed }
}

/// The bundled pressure spec's accuracy as a bound on a sensor's offset (bar): its
/// `accuracy` (%FS, rectangular) of the range.
fn spec_accuracy_bar() -> f64 {
    let spec: toml::Value = toml::from_str(
        &std::fs::read_to_string(root().join("calibrations/pressure-spec-default.toml")).unwrap(),
    )
    .unwrap();
    let d = &spec["default"];
    assert_eq!(d["accuracy"]["unit"].as_str(), Some("%FS"));
    assert_eq!(d["pressure_unit"].as_str(), Some("bar"));
    let range = d["pressure"].as_array().unwrap();
    let span = range[1].as_float().unwrap() - range[0].as_float().unwrap();
    d["accuracy"]["value"].as_float().unwrap() / 100.0 * span
}

fn worst(cases: &[Case]) -> f64 {
    cases
        .iter()
        .filter_map(Case::error_kg)
        .map(f64::abs)
        .fold(0.0, f64::max)
}

/// The default plan (8 cycles, loads 0-4485 kg, CoG offsets up to 0.15 m, carry
/// heights 0.10-0.55 m, no offsets, no friction), seeds 1-5: all 40 cycles found,
/// none extra, every carry within max(0.5 %, 15 kg) of its truth. Measured: 40 of
/// 40, worst 9.2 kg. Before the carry windows allowed a creep (a quasi-static
/// 5 mm/s), seed 5 lost two cycles as too_short (a 3 mm drift leaves under 2 s of
/// strict stillness) and one of 56 kg as never_still (lighter than
/// `min_cycle_payload_kg`, its carry was not taken into the cycle).
#[test]
fn every_cycle_of_the_default_plan_is_found_and_weighed_within_half_a_percent() {
    let dir = tempdir();
    let s = study(dir.path(), "", &[1, 2, 3, 4, 5]);
    assert_eq!(s.cases.len(), 40);
    assert_eq!(s.listed, 40, "cycles listed besides the truth's");
    let bad: Vec<String> = s
        .cases
        .iter()
        .filter(|c| !c.within_target())
        .map(Case::show)
        .collect();
    assert!(bad.is_empty(), "{bad:#?}");
    // Not weighed to the target by luck of a wide band: the worst is 9.2 kg.
    assert!(worst(&s.cases) < 15.0);
}

/// Coverage with pressure offsets uniform within the spec's accuracy (+-1 bar), the
/// default plan (8 cycles) and seeds 1-5: at least 95 % of the 40 cycles within 2 u
/// of the truth (a cycle not weighed counts as outside). Measured: 40 of 40 within
/// 2 u, worst error 83.4 kg. The full 200-cycle study is the ignored test below.
/// At least 95 % of the cases within 2 u (issue 14), the others shown on failure.
fn assert_coverage(cases: &[Case], covered: usize) {
    assert!(
        covered as f64 >= 0.95 * cases.len() as f64,
        "{covered} of {} within 2 u: {:#?}",
        cases.len(),
        cases
            .iter()
            .filter(|c| !c.within_2u())
            .map(Case::show)
            .collect::<Vec<_>>()
    );
}

#[test]
fn payload_u_covers_the_truth_with_pressure_offsets_within_the_spec_accuracy() {
    let dir = tempdir();
    let acc = spec_accuracy_bar();
    assert_eq!(acc, 1.0, "0.25 %FS of 400 bar");
    let s = study(
        dir.path(),
        &format!("pressure_offset_bar = {acc}\n"),
        &[1, 2, 3, 4, 5],
    );
    assert_eq!(s.cases.len(), 40);
    let covered = s.cases.iter().filter(|c| c.within_2u()).count();
    assert_coverage(&s.cases, covered);
}

/// The 200-cycle study of issue 14: 5 seeds x 40 cycles, pressure offsets within
/// the spec's accuracy: at least 95 % within 2 u. About 2 min of CPU in the dev
/// profile; `cargo test -- --ignored coverage_over_200`. Measured (this code): 200 of
/// 200 weighed, 200 within 2 u, 80 within max(0.5 %, 15 kg), worst error 88.5 kg,
/// no cycle listed besides the truth's.
#[test]
#[ignore]
fn coverage_over_200_cycles_with_pressure_offsets() {
    let dir = tempdir();
    let acc = spec_accuracy_bar();
    let s = study(
        dir.path(),
        &format!("pressure_offset_bar = {acc}\ncycles = 40\n"),
        &[1, 2, 3, 4, 5],
    );
    assert_eq!(s.cases.len(), 200);
    let covered = s.cases.iter().filter(|c| c.within_2u()).count();
    let found = s.cases.iter().filter(|c| c.weighed.is_some()).count();
    let target = s.cases.iter().filter(|c| c.within_target()).count();
    eprintln!(
        "200-cycle study: {found} weighed, {covered} within 2 u, {target} within max(0.5 %, 15 kg), worst {:.1} kg, {} listed",
        worst(&s.cases),
        s.listed
    );
    assert!(covered >= 190, "{covered} of 200 within 2 u");
}

/// With synth's sticky friction on (per cylinder Coulomb 1400 N lift and 900 N tilt,
/// the dynamics truth's magnitudes, viscous 10 kN s/m; at rest half the last
/// motion's Coulomb force holds), the default plan, seeds 1-5: only the coverage is
/// checked (issue 14), at least 95 % of the 40 cycles within 2 u (a cycle not
/// weighed counts as outside). Measured: 40 of 40 weighed and within 2 u; the
/// errors are -55 to -82 kg (the creeping carry's friction: its longest
/// quasi-static window lies where the lift retracts, the friction carrying part of
/// the load), none within max(0.5 %, 15 kg). Before the creeping carries were
/// exempt from the fixed-load-point fit, friction flipping with the creep flagged 3
/// of the 40 as in contact.
#[test]
fn payload_u_covers_the_truth_with_sticky_friction() {
    let dir = tempdir();
    let s = study(
        dir.path(),
        "lift_friction = { coulomb_n = 1400.0, viscous_n_s_per_m = 10000.0 }\n\
         tilt_friction = { coulomb_n = 900.0, viscous_n_s_per_m = 10000.0 }\n",
        &[1, 2, 3, 4, 5],
    );
    assert_eq!(s.cases.len(), 40);
    let covered = s.cases.iter().filter(|c| c.within_2u()).count();
    eprintln!(
        "friction on: {covered} of 40 within 2 u, worst error {:.1} kg",
        worst(&s.cases)
    );
    assert_coverage(&s.cases, covered);
}
