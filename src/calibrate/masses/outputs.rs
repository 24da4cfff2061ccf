//! The outputs of fit-masses ([`Summary`]): the summary for a person (text),
//! params.csv and windows.csv. `loadercal fit-masses` writes them beside summary.json
//! (the struct itself); nothing here reads or writes a file.

use std::fmt::Write as _;

use super::Summary;

/// The report's default folder: `reports/fit-masses/<stem of the corrected machine>/`.
pub fn default_report_dir(out: &std::path::Path) -> std::path::PathBuf {
    std::path::PathBuf::from("reports/fit-masses").join(out.file_stem().unwrap_or_default())
}

/// The nominal machine as the summary names it: the file `--machine` names, else
/// the bundled reference.
pub fn nominal_name(machine: Option<&std::path::Path>) -> String {
    machine
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| crate::machine::REFERENCE_PATH.to_string())
}

/// The summary for a person: the windows, the fit's rank and conditioning, every
/// parameter (nominal, fitted ± std error, correction), each body's CoG, what was
/// held at nominal, and the residuals before and after.
pub fn text(s: &Summary) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "nominal machine: {}", s.nominal_machine);
    let _ = writeln!(t, "corrected machine: {}", s.corrected_machine);
    let _ = writeln!(
        t,
        "windows: {} used, {} excluded (L1ex below the ground-contact limit); {} distinct poses; model {} with link and cylinder masses",
        s.windows_used,
        s.windows_excluded,
        s.distinct_poses,
        s.model.name()
    );
    let _ = writeln!(t, "parameterisation: {}", s.parameterisation);
    let _ = writeln!(
        t,
        "rank {}, condition number {}, weighted residual sigma {}, bounds active {}\n",
        s.rank,
        crate::format::sig(s.condition_number, 3),
        crate::format::sig(s.weighted_residual_sigma, 3),
        s.bounds_active
    );
    // Through the one number formatter: each value to the digits its standard error
    // supports, the unit shown.
    use crate::format::{Digits, Unit, number, quantity, with_uncertainty};
    let unit_of = |u: &str| match u {
        "kg" => Unit::Kg,
        "kg m" => Unit::KgM,
        "m" => Unit::M,
        _ => Unit::One,
    };
    let _ = writeln!(
        t,
        "{:<26} {:>12} {:>22} {:>12} {:>6}",
        "parameter", "nominal", "fitted ± std error", "correction", "unit"
    );
    for p in &s.params {
        let u = unit_of(p.unit);
        let at = Digits::Uncertainty(p.std_error);
        let fitted = with_uncertainty(p.fitted, p.std_error, Unit::One);
        let _ = writeln!(
            t,
            "{:<26} {:>12} {:>22} {:>12} {:>6}",
            p.name,
            number(p.nominal, u, at),
            fitted,
            number(p.correction, u, at),
            p.unit
        );
    }
    for c in &s.cog {
        let mass = match c.mass_u_kg {
            Some(u) => with_uncertainty(c.mass_kg, u, Unit::Kg),
            None => format!(
                "{} (held at nominal)",
                quantity(c.mass_kg, Unit::Kg, Digits::Sig(4))
            ),
        };
        let _ = writeln!(
            t,
            "{}: mass {mass}; CoG (body frame) x {}, z {} (nominal x {}, z {})",
            c.body,
            with_uncertainty(c.cog_m[0], c.cog_u_m[0], Unit::M),
            with_uncertainty(c.cog_m[1], c.cog_u_m[1], Unit::M),
            quantity(
                c.nominal_cog_m[0],
                Unit::M,
                Digits::Uncertainty(c.cog_u_m[0])
            ),
            quantity(
                c.nominal_cog_m[1],
                Unit::M,
                Digits::Uncertainty(c.cog_u_m[1])
            ),
        );
    }
    for h in &s.held {
        let _ = writeln!(
            t,
            "held at nominal: {} ({}); would need {}",
            h.name, h.reason, h.would_identify
        );
    }
    let _ = writeln!(
        t,
        "\nresiduals (measured - model)   lift RMS [kN]  lift max [kN]  tilt RMS [kN]  tilt max [kN]  (lift: both cylinders)"
    );
    let kn = |v: f64| number(v, Unit::KN, Digits::Decimals(3));
    for (name, r) in [
        ("before (nominal)", &s.before),
        ("after (corrected)", &s.after),
    ] {
        let _ = writeln!(
            t,
            "{:<30} {:>13} {:>14} {:>14} {:>14}",
            name,
            kn(r.lift_rms_n),
            kn(r.lift_max_abs_n),
            kn(r.tilt_rms_n),
            kn(r.tilt_max_abs_n)
        );
    }
    t
}

/// params.csv: one row per fitted parameter, then one per parameter held at nominal.
pub fn params_csv(s: &Summary) -> String {
    let mut csv = String::from("parameter,unit,nominal,fitted,correction,std_error,unbounded\n");
    for p in &s.params {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{}",
            p.name, p.unit, p.nominal, p.fitted, p.correction, p.std_error, p.unbounded
        );
    }
    for h in &s.held {
        let _ = writeln!(csv, "{},held at nominal,,,,,", h.name);
    }
    csv
}

/// windows.csv: one row per steady window with its residuals before and after.
pub fn windows_csv(s: &Summary) -> String {
    let mut w = String::from(
        "log,start [s],end [s],samples,l1ex [m],l2ex [m],lift_total [N],tilt [N],excluded,lift residual before [N],lift residual after [N],tilt residual before [N],tilt residual after [N]\n",
    );
    let opt = |v: Option<f64>| v.map(|x| format!("{x}")).unwrap_or_default();
    for r in &s.windows {
        let _ = writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.log,
            r.start_s,
            r.end_s,
            r.samples,
            r.l1ex_m,
            r.l2ex_m,
            r.lift_total_n,
            r.tilt_n,
            r.excluded,
            opt(r.lift_residual_before_n),
            opt(r.lift_residual_after_n),
            opt(r.tilt_residual_before_n),
            opt(r.tilt_residual_after_n)
        );
    }
    w
}
