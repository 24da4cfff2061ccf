//! Purpose-built tables of one run for its step page (payload and the push test,
//! validate, fit-masses, compare-models, pile, chassis): labelled columns with
//! their units, forces in kN saying per cylinder, total or at which point, numbers
//! to the digits their uncertainty supports (a payload beside its u) or to a stated
//! resolution. They are read from the run's JSON (its stdout, kept in `json/`), so a
//! page's number is the step's number, rounded; every other number of the run stays
//! in the generic tables of [`super::json_tables`] below them, folded.
//!
//! A run whose JSON lacks a table's keys gets no such table (an older or a failed
//! run); the generic tables still show what it printed.

use serde_json::Value as Json;

use crate::format::{Digits, Unit};
use crate::table::{Cell, Table};

/// A number at a JSON pointer.
fn f(j: &Json, p: &str) -> Option<f64> {
    j.pointer(p).and_then(Json::as_f64)
}

/// Text at a JSON pointer ("" when absent).
fn s<'a>(j: &'a Json, p: &str) -> &'a str {
    j.pointer(p).and_then(Json::as_str).unwrap_or("")
}

/// An array at a JSON pointer (empty when absent).
fn arr<'a>(j: &'a Json, p: &str) -> &'a [Json] {
    j.pointer(p)
        .and_then(Json::as_array)
        .map_or(&[], Vec::as_slice)
}

fn yes_no(j: &Json, p: &str) -> Cell {
    match j.pointer(p).and_then(Json::as_bool) {
        Some(true) => Cell::text("yes"),
        Some(false) => Cell::text("no"),
        None => Cell::Blank,
    }
}

/// `v ± u` when both are there, the value alone to `d` otherwise.
fn with_u(v: Option<f64>, u: Option<f64>, unit: Unit, d: Digits) -> Cell {
    match (v, u) {
        (Some(v), Some(u)) if u.is_finite() && u > 0.0 => Cell::with_u(v, u, unit),
        (v, _) => Cell::opt(v, unit, d),
    }
}

const S2: Digits = Digits::Decimals(2);
const M3: Digits = Digits::Decimals(3);
/// Forces in kN to 10 N: finer than the pressure transducers resolve on a
/// cylinder (0.1 bar on 100 cm^2 is 100 N), so no digit shown is noise-free
/// pretence and none the data support is lost.
const KN2: Digits = Digits::Decimals(2);
const KG0: Digits = Digits::Decimals(0);

/// A two-column table of labelled quantities (label with its unit, value).
fn facts(title: &str, rows: Vec<(String, Cell)>) -> Option<Table> {
    let rows: Vec<_> = rows
        .into_iter()
        .filter(|(_, c)| *c != Cell::Blank && *c != Cell::Text(String::new()))
        .collect();
    if rows.is_empty() {
        return None;
    }
    let mut t = Table::new(title).col("quantity", "").col("value", "");
    for (k, v) in rows {
        t.push(vec![Cell::text(k), v]);
    }
    Some(t)
}

/// Tables of a `payload` run without `--dynamics` (continuous cycles or the push
/// test).
fn payload(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let cycles = arr(j, "/cycles");
    if !cycles.is_empty() {
        let mut t = Table::new("Loading cycles weighed")
            .col("cycle", "")
            .col("dig from", "s")
            .col("carry from", "s")
            .col("carry to", "s")
            .col("dump at", "s")
            .col("payload ± u (k = 1)", "kg")
            .col("load offset dx from P", "m")
            .col("L1ex", "m")
            .col("L2ex", "m")
            .col("external Fx at P", "kN")
            .col("external Fz at P", "kN")
            .col("samples", "");
        for (i, c) in cycles.iter().enumerate() {
            t.push(vec![
                Cell::count(i + 1),
                Cell::opt(f(c, "/dig_start_s"), Unit::S, S2),
                Cell::opt(f(c, "/start_s"), Unit::S, S2),
                Cell::opt(f(c, "/end_s"), Unit::S, S2),
                Cell::opt(f(c, "/dump_s"), Unit::S, S2),
                with_u(f(c, "/payload_kg"), f(c, "/payload_u_kg"), Unit::Kg, KG0),
                Cell::opt(f(c, "/load_dx_m"), Unit::M, M3),
                Cell::opt(f(c, "/l1ex_m"), Unit::M, M3),
                Cell::opt(f(c, "/l2ex_m"), Unit::M, M3),
                Cell::opt(f(c, "/fx_at_p_n"), Unit::KN, KN2),
                Cell::opt(f(c, "/fz_at_p_n"), Unit::KN, KN2),
                Cell::opt(f(c, "/samples"), Unit::One, Digits::Decimals(0)),
            ]);
        }
        out.push(t.with_note(
            "Each cycle weighed over its longest carry (carry from .. to); payload = the mass in the bucket beyond the empty bucket, ± its standard uncertainty (k = 1, the budget below); dx = where the load's CoG sits ahead of the bucket's CoG P (+ = forward); Fx, Fz = the external force on the bucket at P (+ = forward, up), not a cylinder force.",
        ));
        let mut b = Table::new("Uncertainty budget of each cycle (k = 1)")
            .col("cycle", "")
            .col("pressure accuracy", "kg")
            .col("holding friction", "kg")
            .col("pressure noise", "kg")
            .col("angle calibration", "kg")
            .col("load CoG", "kg")
            .col("total u", "kg");
        for (i, c) in cycles.iter().enumerate() {
            let d = f(c, "/payload_u_kg").map_or(Digits::Decimals(1), Digits::Uncertainty);
            let part = |k: &str| Cell::opt(f(c, &format!("/payload_budget/{k}")), Unit::Kg, d);
            b.push(vec![
                Cell::count(i + 1),
                part("pressure_accuracy_kg"),
                part("holding_friction_kg"),
                part("noise_kg"),
                part("angle_calibration_kg"),
                part("load_cog_kg"),
                Cell::opt(f(c, "/payload_u_kg"), Unit::Kg, d),
            ]);
        }
        out.push(b.with_note(
            "Standard uncertainties of the payload by source; the total is their root sum of squares (docs/model.md §17).",
        ));
    }
    let rejected = arr(j, "/rejected_cycles");
    if !rejected.is_empty() {
        let mut t = Table::new("Loaded stretches not weighed")
            .col("#", "")
            .col("dig from", "s")
            .col("loaded from", "s")
            .col("loaded to", "s")
            .col("dump at", "s")
            .col("why not weighed", "");
        for (i, c) in rejected.iter().enumerate() {
            let why = match c.get("rejected") {
                Some(Json::String(r)) => r.replace('_', " "),
                Some(Json::Null) | None => String::new(),
                Some(other) => other.to_string(),
            };
            t.push(vec![
                Cell::count(i + 1),
                Cell::opt(f(c, "/dig_start_s"), Unit::S, S2),
                Cell::opt(f(c, "/loaded_start_s"), Unit::S, S2),
                Cell::opt(f(c, "/loaded_end_s"), Unit::S, S2),
                Cell::opt(f(c, "/dump_s"), Unit::S, S2),
                Cell::text(why),
            ]);
        }
        out.push(t);
    }
    let contacts = arr(j, "/peaks/contacts");
    if !contacts.is_empty() {
        let mut t = Table::new("Contacts: horizontal-force peaks (pushes, digs)")
            .col("#", "")
            .col("from", "s")
            .col("to", "s")
            .col("duration", "s")
            .col("peak at", "s")
            .col("peak external Fx at P", "kN")
            .col("peak push (Fx out of contact - Fx)", "kN")
            .col("smallest |obs|", "");
        for (i, c) in contacts.iter().enumerate() {
            t.push(vec![
                Cell::count(i + 1),
                Cell::opt(f(c, "/start_s"), Unit::S, S2),
                Cell::opt(f(c, "/end_s"), Unit::S, S2),
                Cell::opt(f(c, "/duration_s"), Unit::S, S2),
                Cell::opt(f(c, "/peak_s"), Unit::S, S2),
                Cell::opt(f(c, "/peak_fx_n"), Unit::KN, KN2),
                Cell::opt(f(c, "/peak_push_n"), Unit::KN, KN2),
                Cell::opt(f(c, "/min_abs_obs"), Unit::One, S2),
            ]);
        }
        out.push(t.with_note(
            "Fx = the external horizontal force on the bucket at P (+ = forward: a push into a pile or wall is negative); push = the machine's push, Fx out of contact less Fx; obs = the estimate's conditioning (docs/model.md §9).",
        ));
    }
    let truth = arr(j, "/synthetic_truth/rows");
    if !truth.is_empty() {
        let mut t = Table::new("Cycles against the SYNTHETIC truth")
            .col("cycle", "")
            .col("truth", "kg")
            .col("weighed ± u (k = 1)", "kg")
            .col("error", "kg")
            .col("error", "% of reading")
            .col("truth dx", "m")
            .col("weighed dx", "m")
            .col("within 2 u", "")
            .col("status", "");
        for r in truth {
            let u = f(r, "/payload_u_kg");
            let d = u.map_or(KG0, Digits::Uncertainty);
            t.push(vec![
                Cell::opt(f(r, "/cycle"), Unit::One, Digits::Decimals(0)),
                Cell::opt(f(r, "/truth_kg"), Unit::Kg, Digits::Sig(4)),
                with_u(f(r, "/payload_kg"), u, Unit::Kg, KG0),
                Cell::opt(f(r, "/error_kg"), Unit::Kg, d),
                Cell::opt(f(r, "/error_pct_of_reading"), Unit::Pct, S2),
                Cell::opt(f(r, "/truth_load_dx_m"), Unit::M, M3),
                Cell::opt(f(r, "/load_dx_m"), Unit::M, M3),
                yes_no(r, "/within_2u"),
                Cell::text(s(r, "/status")),
            ]);
        }
        out.push(t.with_note(format!(
            "{}. Error = weighed - truth, in kg and in % of the weighed payload (the reading).",
            s(j, "/synthetic_truth/note").trim_end_matches('.')
        )));
    }
    let count = |p: &str| f(j, p).map(|v| Cell::num(v, Unit::One, Digits::Decimals(0)));
    out.extend(facts(
        "The log",
        vec![
            ("samples".into(), count("/samples").unwrap_or(Cell::Blank)),
            (
                "duration [s]".into(),
                Cell::opt(f(j, "/duration_s"), Unit::S, S2),
            ),
            (
                "blank samples (a channel missing)".into(),
                count("/blank_samples").unwrap_or(Cell::Blank),
            ),
            (
                "near-singular samples (|obs| below min_obs)".into(),
                count("/near_singular_samples").unwrap_or(Cell::Blank),
            ),
            (
                "ill-conditioned samples (payload u above max_u_kg)".into(),
                count("/ill_conditioned_samples").unwrap_or(Cell::Blank),
            ),
            (
                "samples in contact".into(),
                count("/contact_samples").unwrap_or(Cell::Blank),
            ),
            (
                "steady windows / carry windows".into(),
                match (f(j, "/steady_windows"), f(j, "/carry_windows")) {
                    (Some(a), Some(b)) => Cell::text(format!("{a} / {b}")),
                    _ => Cell::Blank,
                },
            ),
            (
                "loading cycles weighed".into(),
                count("/cycle_count").unwrap_or(Cell::Blank),
            ),
            (
                "external Fx at P out of contact (median of steady windows) [kN]".into(),
                Cell::opt(f(j, "/fx_baseline_n"), Unit::KN, KN2),
            ),
            (
                "model".into(),
                Cell::text(format!(
                    "{}{}",
                    s(j, "/model"),
                    match j.get("minor_masses").and_then(Json::as_bool) {
                        Some(true) => ", with link and cylinder masses",
                        Some(false) => ", massless links",
                        None => "",
                    }
                )),
            ),
        ],
    ));
    out
}

/// The validate run's force label: "lift force per cylinder (2 cylinders)".
fn basis(j: &Json) -> String {
    let b = s(j, "/force_basis");
    if b.is_empty() {
        "cylinder force".into()
    } else {
        b.into()
    }
}

/// The unit of a validate force column, saying what the force is of: "kN per
/// cylinder" (the lift force of one of two), else "kN (1 cylinder)".
fn force_unit(basis: &str) -> &'static str {
    if basis.contains("per cylinder") {
        "kN per cylinder"
    } else if basis.contains("total") {
        "kN total"
    } else {
        "kN (1 cylinder)"
    }
}

fn validate(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let b = basis(j);
    let u = force_unit(&b);
    let mut m = Table::new(format!("Measured against each model: {b}"))
        .col("model", "")
        .col("windows", "")
        .col("mean of measured - model", u)
        .col("RMS of measured - model", u)
        .col("RMS difference", "% of RMS measured")
        .col("largest |measured - model|", u)
        .col("link and cylinder masses", "");
    for k in ["analytical", "numerical"] {
        let p = |x: &str| format!("/models/{k}/{x}");
        if j.pointer(&format!("/models/{k}")).is_none() {
            continue;
        }
        m.push(vec![
            Cell::text(k),
            Cell::opt(f(j, &p("windows")), Unit::One, Digits::Decimals(0)),
            Cell::opt(f(j, &p("mean_n")), Unit::KN, KN2),
            Cell::opt(f(j, &p("rms_n")), Unit::KN, KN2),
            Cell::opt(f(j, &p("rms_pct")), Unit::Pct, S2),
            Cell::opt(f(j, &p("max_abs_n")), Unit::KN, KN2),
            yes_no(j, &p("minor_masses")),
        ]);
    }
    if !m.rows.is_empty() {
        out.push(m.with_note(format!(
            "{} machine; differences over the steady-state windows in the statistics; the closer model: {}.",
            s(j, "/machine_state"),
            s(j, "/closer")
        )));
    }
    let windows = arr(j, "/windows");
    if !windows.is_empty() {
        let mut t = Table::new(format!("Steady-state windows: {b}"))
            .col("window", "")
            .col("from", "s")
            .col("to", "s")
            .col("samples", "")
            .col("L1ex", "m")
            .col("L2ex", "m")
            .col("measured", u)
            .col("its spread (std)", u)
            .col("analytical", u)
            .col("numerical", u)
            .col("measured - analytical", u)
            .col("measured - numerical", u)
            .col("in the statistics", "");
        for (i, w) in windows.iter().enumerate() {
            let row = vec![
                Cell::count(i + 1),
                Cell::opt(f(w, "/start_s"), Unit::S, S2),
                Cell::opt(f(w, "/end_s"), Unit::S, S2),
                Cell::opt(f(w, "/samples"), Unit::One, Digits::Decimals(0)),
                Cell::opt(f(w, "/l1ex_m"), Unit::M, M3),
                Cell::opt(f(w, "/l2ex_m"), Unit::M, M3),
                Cell::opt(f(w, "/measured_n"), Unit::KN, KN2),
                Cell::opt(f(w, "/measured_std_n"), Unit::KN, KN2),
                Cell::opt(f(w, "/analytical_n"), Unit::KN, KN2),
                Cell::opt(f(w, "/numerical_n"), Unit::KN, KN2),
                Cell::opt(f(w, "/measured_minus_analytical_n"), Unit::KN, KN2),
                Cell::opt(f(w, "/measured_minus_numerical_n"), Unit::KN, KN2),
                match w.get("in_statistics").and_then(Json::as_bool) {
                    Some(true) => Cell::text("yes"),
                    Some(false) => Cell::text("no: below --min-l1ex"),
                    None => Cell::Blank,
                },
            ];
            let class = (w.get("in_statistics") == Some(&Json::Bool(false))).then_some("muted");
            t.push_class(row, class);
        }
        out.push(t.with_note(
            "Each window's mean; + = pushing (piston side loaded); the differences in % of the measured force are in windows.csv and the JSON below.",
        ));
    }
    out
}

fn fit_masses(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let params = arr(j, "/params");
    if !params.is_empty() {
        let mut t = Table::new("Fitted parameters")
            .col("parameter", "")
            .col("unit", "")
            .col("nominal", "")
            .col("fitted ± standard error", "")
            .col("correction", "")
            .col("without the bounds", "");
        for p in params {
            let se = f(p, "/std_error");
            let d = se.map_or(Digits::Sig(4), Digits::Uncertainty);
            t.push(vec![
                Cell::text(s(p, "/name")),
                Cell::text(s(p, "/unit")),
                Cell::opt(f(p, "/nominal"), Unit::One, d),
                with_u(f(p, "/fitted"), se, Unit::One, Digits::Sig(4)),
                Cell::opt(f(p, "/correction"), Unit::One, d),
                Cell::opt(f(p, "/unbounded"), Unit::One, d),
            ]);
        }
        out.push(t.with_note(s(j, "/parameterisation").to_string()));
    }
    let mut r = Table::new("Residuals of the steady-state windows, measured - model")
        .col("force", "")
        .col("RMS before (nominal)", "kN")
        .col("largest |residual| before", "kN")
        .col("RMS after (corrected)", "kN")
        .col("largest |residual| after", "kN");
    for (k, label) in [
        ("lift", "lift force, total of the lift cylinders"),
        ("tilt", "tilt force, total of the tilt cylinders"),
    ] {
        let g = |w: &str, x: &str| f(j, &format!("/{w}/{k}_{x}_n"));
        if g("before", "rms").is_none() {
            continue;
        }
        r.push(vec![
            Cell::text(label),
            Cell::opt(g("before", "rms"), Unit::KN, KN2),
            Cell::opt(g("before", "max_abs"), Unit::KN, KN2),
            Cell::opt(g("after", "rms"), Unit::KN, KN2),
            Cell::opt(g("after", "max_abs"), Unit::KN, KN2),
        ]);
    }
    if !r.rows.is_empty() {
        out.push(r);
    }
    out.extend(facts(
        "The fit",
        vec![
            (
                "windows used / excluded".into(),
                match (f(j, "/windows_used"), f(j, "/windows_excluded")) {
                    (Some(a), Some(b)) => Cell::text(format!("{a} / {b}")),
                    _ => Cell::Blank,
                },
            ),
            (
                "distinct poses".into(),
                Cell::opt(f(j, "/distinct_poses"), Unit::One, Digits::Decimals(0)),
            ),
            (
                "rank of the regression".into(),
                Cell::opt(f(j, "/rank"), Unit::One, Digits::Decimals(0)),
            ),
            (
                "condition number".into(),
                Cell::opt(f(j, "/condition_number"), Unit::One, Digits::Sig(3)),
            ),
            (
                "weighted residual sigma (1 = as the noise predicts)".into(),
                Cell::opt(f(j, "/weighted_residual_sigma"), Unit::One, Digits::Sig(3)),
            ),
            (
                "bounds active".into(),
                Cell::opt(f(j, "/bounds_active"), Unit::One, Digits::Decimals(0)),
            ),
        ],
    ));
    out
}

fn compare_models(j: &Json) -> Vec<Table> {
    let d = arr(j, "/differences");
    if d.is_empty() {
        return Vec::new();
    }
    let mut t = Table::new("Numerical against analytical model over the reachable grid")
        .col("quantity", "")
        .col("models", "")
        .col("unit", "")
        .col("smallest difference", "")
        .col("largest difference", "")
        .col("largest |difference|", "")
        .col("at L1ex", "m")
        .col("at L2ex", "m")
        .col("poses compared", "");
    for x in d {
        // Forces in the JSON are in N: shown in kN, as on every page.
        let (unit, label) = match s(x, "/unit") {
            "N" => (Unit::KN, "kN"),
            "deg" => (Unit::Deg, "deg"),
            _ => (Unit::One, s(x, "/unit")),
        };
        let g = |k: &str| Cell::opt(f(x, &format!("/{k}")), unit, Digits::Sig(2));
        t.push(vec![
            Cell::text(s(x, "/quantity")),
            Cell::text(s(x, "/models")),
            Cell::text(label),
            g("min"),
            g("max"),
            g("max_abs"),
            Cell::opt(f(x, "/at_l1ex_m"), Unit::M, M3),
            Cell::opt(f(x, "/at_l2ex_m"), Unit::M, M3),
            Cell::opt(f(x, "/points"), Unit::One, Digits::Decimals(0)),
        ]);
    }
    vec![t.with_note(
        "Differences numerical - analytical; the rows without minor masses compare the same physics by two methods (a difference near 1e-13 is rounding); the rows with minor masses show what the link and cylinder masses add. Forces in kN as the quantity says (total or per cylinder).",
    )]
}

fn pile(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let mut t = Table::new("Digging forces: peaks")
        .col("force", "")
        .col("peak", "kN")
        .col("at", "s");
    for (label, v, at) in [
        (
            "F1 penetration, Bekker",
            "f1_bekker_peak_n",
            "f1_bekker_peak_t_s",
        ),
        (
            "F1 penetration, empirical",
            "f1_empirical_peak_n",
            "f1_empirical_peak_t_s",
        ),
        (
            "F4 friction of the material on the floor",
            "f4_peak_n",
            "f4_peak_t_s",
        ),
        (
            "F5 passive earth pressure ahead of the bucket",
            "f5_peak_n",
            "f5_peak_t_s",
        ),
        ("F3 payload weight, at the end", "f3_final_n", "exit_t_s"),
    ] {
        if f(j, &format!("/{v}")).is_none() {
            continue;
        }
        t.push(vec![
            Cell::text(label),
            Cell::opt(f(j, &format!("/{v}")), Unit::KN, KN2),
            Cell::opt(f(j, &format!("/{at}")), Unit::S, Digits::Decimals(3)),
        ]);
    }
    if !t.rows.is_empty() {
        out.push(t.with_note(
            "Magnitudes of the forces the pile puts on the bucket (docs/model.md §15), over the bucket's whole width; F1 empirical is scaled so that its peak equals Bekker's; F4 acts while the material slides on the floor (edge in the pile and moving), so it ends with a step when the edge leaves the pile at the end of the rollback.",
        ));
    }
    if let Some(Json::Object(ph)) = j.get("phases") {
        let mut p = Table::new("Phases of the dig")
            .col("phase", "")
            .col("from", "s")
            .col("to", "s");
        for (k, v) in ph {
            p.push(vec![
                Cell::text(k.clone()),
                Cell::opt(f(v, "/start_s"), Unit::S, Digits::Decimals(3)),
                Cell::opt(f(v, "/end_s"), Unit::S, Digits::Decimals(3)),
            ]);
        }
        out.push(p);
    }
    out.extend(facts(
        "The simulation",
        vec![
            (
                "duration [s]".into(),
                Cell::opt(f(j, "/duration_s"), Unit::S, Digits::Decimals(3)),
            ),
            (
                "largest sinkage depth H (pile surface above the edge) [m]".into(),
                Cell::opt(f(j, "/h_max_m"), Unit::M, M3),
            ),
            (
                "passive earth pressure coefficient K_p".into(),
                Cell::opt(f(j, "/k_p"), Unit::One, Digits::Sig(4)),
            ),
            (
                "area between the pile surface and the edge path [m^2]".into(),
                Cell::opt(f(j, "/area_m2"), Unit::One, Digits::Sig(4)),
            ),
            (
                "payload volume [m^3]".into(),
                Cell::opt(f(j, "/volume_m3"), Unit::One, Digits::Sig(4)),
            ),
            (
                "payload mass at the end [kg]".into(),
                Cell::opt(f(j, "/mass_final_kg"), Unit::Kg, KG0),
            ),
            (
                "payload check |F3 - rho g V| / (rho g V)".into(),
                Cell::opt(f(j, "/payload_check_rel_diff"), Unit::One, Digits::Sig(2)),
            ),
            ("parameters".into(), Cell::text(s(j, "/params"))),
            ("edge path".into(), Cell::text(s(j, "/trajectory"))),
        ],
    ));
    out
}

fn chassis(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let rows: Vec<&Json> = arr(j, "/pins")
        .iter()
        .chain(arr(j, "/front_frame"))
        .collect();
    if !rows.is_empty() {
        let mut t = Table::new("Pin loads: peaks and percentiles of |F|")
            .col("pin", "")
            .col("peak |F|", "kN")
            .col("Fx at the peak", "kN")
            .col("Fz at the peak", "kN")
            .col("direction at the peak", "deg")
            .col("at", "s")
            .col("state", "")
            .col("L1ex", "m")
            .col("L2ex", "m")
            .col("median |F|", "kN")
            .col("95th percentile", "kN")
            .col("99th percentile", "kN")
            .col("mean direction", "deg");
        for p in rows {
            t.push(vec![
                Cell::text(s(p, "/pin")),
                Cell::opt(f(p, "/peak/magnitude_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/peak/x_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/peak/z_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/peak/direction_deg"), Unit::Deg, Digits::Decimals(1)),
                Cell::opt(f(p, "/peak/time_s"), Unit::S, S2),
                Cell::text(s(p, "/peak/state")),
                Cell::opt(f(p, "/peak/l1ex_m"), Unit::M, M3),
                Cell::opt(f(p, "/peak/l2ex_m"), Unit::M, M3),
                Cell::opt(f(p, "/magnitude/p50_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/magnitude/p95_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/magnitude/p99_n"), Unit::KN, KN2),
                Cell::opt(f(p, "/mean_direction_deg"), Unit::Deg, Digits::Decimals(1)),
            ]);
        }
        out.push(t.with_note(
            "The reaction at each pin of the side view (docs/model.md §6): the force the body on the chassis side applies to the body on the bucket side, at A and B the sum over the lift cylinders; directions counter-clockwise from +x (forward); the front frame carries -(O + A + C).",
        ));
    }
    let fatigue = arr(j, "/fatigue");
    if !fatigue.is_empty() {
        let mut t = Table::new("Rainflow counts and damage-equivalent load ranges")
            .col("signal", "")
            .col("cycles", "")
            .col("largest range", "kN")
            .col("DEL, S-N slope 3", "kN")
            .col("DEL, slope 5", "kN")
            .col("DEL, slope 10", "kN");
        for x in fatigue {
            t.push(vec![
                Cell::text(s(x, "/signal")),
                Cell::opt(f(x, "/cycles"), Unit::One, Digits::Decimals(1)),
                Cell::opt(f(x, "/max_range_n"), Unit::KN, KN2),
                Cell::opt(f(x, "/del_m3_n"), Unit::KN, KN2),
                Cell::opt(f(x, "/del_m5_n"), Unit::KN, KN2),
                Cell::opt(f(x, "/del_m10_n"), Unit::KN, KN2),
            ]);
        }
        let refs = f(j, "/reference_cycles").map_or(String::new(), |n| {
            format!(" over {} reference cycles", crate::format::sig(n, 6))
        });
        out.push(t.with_note(format!(
            "ASTM E1049-85 rainflow counts (half cycles count 0.5); damage-equivalent constant-amplitude ranges{refs}."
        )));
    }
    let carry = arr(j, "/carry");
    if !carry.is_empty() {
        let mut t = Table::new("Weighed carries: the pins' balance")
            .col("cycle", "")
            .col("from", "s")
            .col("to", "s")
            .col("mean Fx of O + A + C", "kN")
            .col("mean Fz of O + A + C", "kN")
            .col("mass carried", "kg")
            .col("payload (carried - implement)", "kg")
            .col("payload weighed", "kg");
        for c in carry {
            t.push(vec![
                Cell::opt(f(c, "/cycle"), Unit::One, Digits::Decimals(0)),
                Cell::opt(f(c, "/start_s"), Unit::S, S2),
                Cell::opt(f(c, "/end_s"), Unit::S, S2),
                Cell::opt(f(c, "/sum_x_n"), Unit::KN, KN2),
                Cell::opt(f(c, "/sum_z_n"), Unit::KN, KN2),
                Cell::opt(f(c, "/carried_kg"), Unit::Kg, Digits::Decimals(1)),
                Cell::opt(f(c, "/payload_kg"), Unit::Kg, Digits::Decimals(1)),
                Cell::opt(f(c, "/weighed_payload_kg"), Unit::Kg, Digits::Decimals(1)),
            ]);
        }
        out.push(t.with_note(
            "Out of contact the chassis pins carry the implement and its load: (O + A + C) z / g is the mass carried; less the implement's mass it is the payload, which matches the payload step's weighing.",
        ));
    }
    let st = |k: &str| f(j, &format!("/states/{k}"));
    out.extend(facts(
        "The log",
        vec![
            (
                "samples".into(),
                Cell::opt(f(j, "/samples"), Unit::One, Digits::Decimals(0)),
            ),
            (
                "duration [s]".into(),
                Cell::opt(f(j, "/duration_s"), Unit::S, S2),
            ),
            (
                "samples carry / contact / rest / moving / blank".into(),
                match (
                    st("carry"),
                    st("contact"),
                    st("rest"),
                    st("moving"),
                    st("blank"),
                ) {
                    (Some(a), Some(b), Some(c), Some(d), Some(e)) => {
                        Cell::text(format!("{a} / {b} / {c} / {d} / {e}"))
                    }
                    _ => Cell::Blank,
                },
            ),
            (
                "implement mass [kg]".into(),
                Cell::opt(f(j, "/implement_mass_kg"), Unit::Kg, Digits::Decimals(1)),
            ),
            (
                "peak front-frame moment about O [kN m]".into(),
                Cell::opt(f(j, "/front_my_peak_nm"), Unit::KN, KN2),
            ),
            (
                "at [s]".into(),
                Cell::opt(f(j, "/front_my_peak_s"), Unit::S, S2),
            ),
            (
                "peak moment about the front axle [kN m]".into(),
                Cell::opt(f(j, "/axle_my_peak_nm"), Unit::KN, KN2),
            ),
            ("contact point".into(), Cell::text(s(j, "/contact_point"))),
        ],
    ));
    out
}

fn fit_sensors(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let fits: Vec<(&str, &Json)> = ["boom_angle", "bellcrank_angle"]
        .into_iter()
        .filter_map(|k| j.pointer(&format!("/calibration/{k}")).map(|v| (k, v)))
        .collect();
    if !fits.is_empty() {
        let mut t = Table::new("Angle-sensor fits")
            .col("angle", "")
            .col("output", "")
            .col("degree", "")
            .col("poses / samples", "")
            .col("RMS residual", "deg")
            .col("largest |residual|", "deg")
            .col("leave-one-out RMS by degree 1, 2, ...", "deg")
            .col("from the tape's error alone, RMS", "deg")
            .col("output noise", "sensor unit")
            .col("R²", "");
        for (_, c) in &fits {
            let loo = arr(c, "/loo_rms_deg")
                .iter()
                .filter_map(Json::as_f64)
                .map(|v| crate::format::decimals(v, 3))
                .collect::<Vec<_>>()
                .join(", ");
            t.push(vec![
                Cell::text(s(c, "/angle")),
                Cell::text(s(c, "/input_unit")),
                Cell::text(format!(
                    "{} ({})",
                    f(c, "/degree").map_or(String::new(), |d| d.to_string()),
                    s(c, "/degree_chosen_by")
                )),
                Cell::text(format!(
                    "{} / {}",
                    f(c, "/poses").unwrap_or(f64::NAN),
                    f(c, "/samples").unwrap_or(f64::NAN)
                )),
                Cell::opt(f(c, "/rms_residual_deg"), Unit::Deg, M3),
                Cell::opt(f(c, "/max_residual_deg"), Unit::Deg, M3),
                Cell::text(loo),
                Cell::opt(f(c, "/tape_angle_rms_deg"), Unit::Deg, M3),
                Cell::opt(f(c, "/output_noise"), Unit::One, Digits::Sig(2)),
                Cell::opt(f(c, "/r_squared"), Unit::One, Digits::Decimals(5)),
            ]);
        }
        out.push(t.with_note(
            "Residual = angle from the tape-measured pose - fitted angle; the degree is the one with the smallest leave-one-out RMS; the tape column is the angle error the tape's own error (tape_error_mm) gives, the floor of any fit.",
        ));
        for (_, c) in &fits {
            let pts = arr(c, "/points");
            if pts.is_empty() {
                continue;
            }
            let unit = s(c, "/input_unit");
            let mut t = Table::new(format!("Calibration poses: {}", s(c, "/angle")))
                .col("pose", "")
                .col("L1ex", "m")
                .col("L2ex", "m")
                .col("samples", "")
                .col("output", unit)
                .col("its spread (std)", unit)
                .col("angle from the pose", "deg")
                .col("fitted", "deg")
                .col("residual", "deg")
                .col("leverage", "")
                .col("studentized residual", "")
                .col("stands out", "");
            for (i, x) in pts.iter().enumerate() {
                t.push(vec![
                    Cell::count(i + 1),
                    Cell::opt(f(x, "/l1ex_m"), Unit::M, M3),
                    Cell::opt(f(x, "/l2ex_m"), Unit::M, M3),
                    Cell::opt(f(x, "/samples"), Unit::One, Digits::Decimals(0)),
                    Cell::opt(f(x, "/output"), Unit::One, Digits::Decimals(4)),
                    Cell::opt(f(x, "/output_std"), Unit::One, Digits::Sig(2)),
                    Cell::opt(f(x, "/angle_deg"), Unit::Deg, M3),
                    Cell::opt(f(x, "/fitted_deg"), Unit::Deg, M3),
                    Cell::opt(f(x, "/residual_deg"), Unit::Deg, M3),
                    Cell::opt(f(x, "/leverage"), Unit::One, S2),
                    Cell::opt(f(x, "/studentized"), Unit::One, S2),
                    yes_no(x, "/stands_out"),
                ]);
            }
            out.push(t);
        }
    }
    if let Some(Json::Object(p)) = j.pointer("/calibration/pressure") {
        let mut t = Table::new("Pressure maps")
            .col("channel", "")
            .col("output", "")
            .col("gain", "bar per output unit")
            .col("offset", "bar")
            .col("offset correction", "bar")
            .col("output range", "")
            .col("pressure range", "bar")
            .col("accuracy, standard uncertainty", "bar");
        let pair = |v: &Json, k: &str| {
            let a: Vec<String> = arr(v, k)
                .iter()
                .filter_map(Json::as_f64)
                .map(|x| crate::format::sig(x, 4))
                .collect();
            a.join(" .. ")
        };
        for (k, v) in p {
            t.push(vec![
                Cell::text(k.clone()),
                Cell::text(s(v, "/input_unit")),
                Cell::opt(f(v, "/gain_bar_per_unit"), Unit::One, Digits::Sig(6)),
                Cell::opt(f(v, "/offset_bar"), Unit::Bar, Digits::Sig(6)),
                Cell::opt(f(v, "/offset_correction_bar"), Unit::Bar, M3),
                Cell::text(pair(v, "/output_range")),
                Cell::text(pair(v, "/pressure_range_bar")),
                Cell::opt(f(v, "/accuracy_u_bar"), Unit::Bar, Digits::Sig(2)),
            ]);
        }
        out.push(t.with_note(format!(
            "pressure [bar] = gain x output + offset + offset correction; from {}.",
            s(j, "/calibration/pressure_spec")
        )));
    }
    out
}

fn scale_test(j: &Json) -> Vec<Table> {
    let mut out = Vec::new();
    let est = arr(j, "/summary/estimators");
    if !est.is_empty() {
        let mut t = Table::new("Each estimator's errors and its offset and gain")
            .col("estimator", "")
            .col("loaded rows", "")
            .col("error from", "% of reading")
            .col("to", "% of reading")
            .col("mean error", "% of reading")
            .col("RMS error", "% of reading")
            .col("RMS error", "kg")
            .col("largest |error|", "% of full scale")
            .col("empty-tared RMS error", "% of reading")
            .col("offset ± SE", "kg")
            .col("gain ± SE", "")
            .col("residual RMS of the line", "kg");
        for e in est {
            t.push(vec![
                Cell::text(s(e, "/estimator")),
                Cell::opt(f(e, "/n"), Unit::One, Digits::Decimals(0)),
                Cell::opt(f(e, "/min_error_pct"), Unit::Pct, S2),
                Cell::opt(f(e, "/max_error_pct"), Unit::Pct, S2),
                Cell::opt(f(e, "/mean_error_pct"), Unit::Pct, S2),
                Cell::opt(f(e, "/rms_error_pct"), Unit::Pct, S2),
                Cell::opt(f(e, "/rms_error_kg"), Unit::Kg, Digits::Decimals(1)),
                Cell::opt(f(e, "/max_abs_error_pct_full"), Unit::Pct, S2),
                Cell::opt(f(e, "/tared/rms_error_pct"), Unit::Pct, S2),
                with_u(
                    f(e, "/fit/offset_kg"),
                    f(e, "/fit/offset_se_kg"),
                    Unit::Kg,
                    KG0,
                ),
                with_u(
                    f(e, "/fit/gain"),
                    f(e, "/fit/gain_se"),
                    Unit::One,
                    Digits::Decimals(4),
                ),
                Cell::opt(f(e, "/fit/residual_rms_kg"), Unit::Kg, Digits::Decimals(1)),
            ]);
        }
        out.push(t.with_note(
            "error = estimate - scale payload (raw, not tared), over the loaded rows; offset and gain: the least-squares line estimate = offset + gain x scale payload over every row, ± its standard error (the scale's own uncertainty is in the JSON's offset_u, gain_u).",
        ));
    }
    let cmp = arr(j, "/summary/comparisons");
    if !cmp.is_empty() {
        let mut t = Table::new("Can two estimators be told apart?")
            .col("estimators", "")
            .col("mean difference", "kg")
            .col("what the data say", "");
        for c in cmp {
            t.push(vec![
                Cell::text(format!("{} - {}", s(c, "/a"), s(c, "/b"))),
                Cell::opt(f(c, "/mean_difference_kg"), Unit::Kg, KG0),
                Cell::text(s(c, "/statement")),
            ]);
        }
        out.push(t);
    }
    out.extend(facts(
        "The test",
        vec![
            ("tare row".into(), Cell::text(s(j, "/summary/tare_test"))),
            (
                "tare reading [kg]".into(),
                Cell::opt(f(j, "/summary/tare_reading_kg"), Unit::Kg, KG0),
            ),
            (
                "full scale (largest payload) [kg]".into(),
                Cell::opt(f(j, "/summary/full_scale_payload_kg"), Unit::Kg, KG0),
            ),
            (
                "scale accuracy taken as".into(),
                Cell::text(s(j, "/summary/scale_accuracy_distribution")),
            ),
            (
                "flagged rows".into(),
                Cell::opt(
                    f(j, "/summary/flagged_rows"),
                    Unit::One,
                    Digits::Decimals(0),
                ),
            ),
            ("model".into(), Cell::text(s(j, "/model"))),
        ],
    ));
    out
}

/// The purpose-built tables of a run of step `step` from its JSON; None when the
/// step has none (its generic tables are then shown open).
pub fn tables(step: &str, j: &Json) -> Option<Vec<Table>> {
    if !j.is_object() {
        return None;
    }
    let t = match step {
        "payload" => payload(j),
        "validate" | "validate-corrected" => validate(j),
        "fit-masses" => fit_masses(j),
        "fit-sensors" => fit_sensors(j),
        "scale-test" => scale_test(j),
        "compare-models" => compare_models(j),
        "pile" => pile(j),
        "chassis" => chassis(j),
        _ => return None,
    };
    (!t.is_empty()).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cycle_row_shows_its_payload_to_its_uncertainty_and_forces_in_kn() {
        let j = serde_json::json!({
            "cycles": [{
                "start_s": 11.3, "end_s": 18.548, "dig_start_s": 2.101, "dump_s": 22.553,
                "payload_kg": 2816.88, "payload_u_kg": 90.89, "load_dx_m": 0.07068,
                "l1ex_m": 0.51388, "l2ex_m": 0.38657, "fx_at_p_n": 5264.33,
                "fz_at_p_n": -26668.27, "samples": 146,
                "payload_budget": {"pressure_accuracy_kg": 48.137, "holding_friction_kg": 77.01,
                    "noise_kg": 3.519, "angle_calibration_kg": 1.173, "load_cog_kg": 0.0}
            }]
        });
        let t = tables("payload", &j).unwrap();
        let h = t[0].to_html();
        // u = 90.89 kg: two significant digits of u, 91; the value to the same place.
        assert!(h.contains("<td class=\"num\">2817 ± 91</td>"), "{h}");
        // -26668.27 N is -26.67 kN (to 10 N).
        assert!(h.contains("<td class=\"num\">-26.67</td>"), "{h}");
        assert!(
            h.contains("external Fz at P <span class=\"unit\">[kN]</span>"),
            "{h}"
        );
        // The budget to the place of the total's second digit (1 kg): 77.01 -> 77.
        let b = t[1].to_html();
        assert!(b.contains("<td class=\"num\">77</td>"), "{b}");
        assert!(b.contains("<td class=\"num\">91</td>"), "{b}");
    }

    #[test]
    fn validate_labels_say_per_cylinder_and_compare_models_shows_kn() {
        let j = serde_json::json!({
            "force_basis": "lift force per cylinder (2 cylinders)",
            "models": {"analytical": {"windows": 8, "mean_n": -3227.85, "rms_n": 3238.40,
                "rms_pct": 6.463, "max_abs_n": 3609.91, "minor_masses": true}},
            "windows": [{"start_s": 0.0, "end_s": 5.099, "samples": 103, "l1ex_m": 0.0214,
                "l2ex_m": 0.3704, "measured_n": 29045.61, "in_statistics": false}]
        });
        let t = tables("validate", &j).unwrap();
        let h = t[0].to_html();
        assert!(
            h.contains(
                "<h3>Measured against each model: lift force per cylinder (2 cylinders)</h3>"
            ),
            "{h}"
        );
        assert!(
            h.contains("RMS of measured - model <span class=\"unit\">[kN per cylinder]</span>"),
            "{h}"
        );
        assert!(h.contains("<td class=\"num\">3.24</td>"), "{h}");
        let w = t[1].to_html();
        assert!(w.contains("<td class=\"num\">29.05</td>"), "{w}");
        assert!(w.contains("no: below --min-l1ex"), "{w}");
        let c = serde_json::json!({"differences": [{"quantity": "lift force (total)",
            "models": "numerical - analytical", "unit": "N", "min": -2.0e-10,
            "max": 2.04e-10, "max_abs": 2.04e-10, "at_l1ex_m": 0.5, "at_l2ex_m": null,
            "points": 60}]});
        let h = tables("compare-models", &c).unwrap()[0].to_html();
        // 2.04e-10 N = 2.04e-13 kN, two significant digits.
        assert!(h.contains("<td class=\"num\">2.0e-13</td>"), "{h}");
        assert!(h.contains("<td>kN</td>"), "{h}");
    }

    #[test]
    fn a_step_without_purpose_built_tables_gets_none() {
        assert!(tables("fleet", &serde_json::json!({"rows": []})).is_none());
        assert!(tables("payload", &Json::Null).is_none());
    }

    #[test]
    fn scale_test_lines_and_sensor_fits_read_as_the_uncertainty_allows() {
        let j = serde_json::json!({"summary": {"estimators": [{"estimator": "soa", "n": 3,
            "fit": {"offset_kg": -6.636916, "offset_se_kg": 1.858477,
                    "gain": 0.9915418, "gain_se": 0.00066451}}]}});
        let h = tables("scale-test", &j).unwrap()[0].to_html();
        // SE 1.86 kg: to 0.1 kg; SE 0.00066: to 1e-5 (GUM: two digits of the SE).
        assert!(h.contains("<td class=\"num\">-6.6 ± 1.9</td>"), "{h}");
        assert!(
            h.contains("<td class=\"num\">0.99154 ± 0.00066</td>"),
            "{h}"
        );
        let c = serde_json::json!({"calibration": {"boom_angle": {"angle": "boom angle",
            "input_unit": "V", "degree": 1, "degree_chosen_by": "leave-one-out",
            "poses": 19, "samples": 151, "rms_residual_deg": 0.2048217,
            "loo_rms_deg": [0.23886, 0.26271]}}});
        let h = tables("fit-sensors", &c).unwrap()[0].to_html();
        assert!(
            h.contains("<td>1 (leave-one-out)</td><td>19 / 151</td><td class=\"num\">0.205</td>"),
            "{h}"
        );
        assert!(h.contains("<td>0.239, 0.263</td>"), "{h}");
    }
}
