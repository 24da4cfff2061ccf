//! The outputs of a sensor calibration ([`Calibration`] from
//! [`crate::calibrate::session::fit_session`]): the JSON summary (its struct), the
//! summary for a person (text), and the `validate` commands to run next. `loadercal
//! fit-sensors` prints them; nothing here reads or writes a file (the next commands
//! list the session's folder, names only).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::calibrate::apply::BESIDE_LOG;
use crate::calibrate::file::{AngleCalibration, Calibration};
use crate::calibrate::sensors::{AngleSensor, STUDENTIZED_LIMIT};
use crate::format::sig7 as sig;

/// The JSON summary.
#[derive(Debug, serde::Serialize)]
pub struct Summary<'a> {
    pub calibration_file: String,
    pub report_files: Vec<String>,
    pub calibration: &'a Calibration,
}

/// The `validate` commands that use the calibration just written: for the other
/// logs beside the session that have a channel map there (up to three), which find
/// `calibration.toml` by themselves, else with `--calibration`.
pub fn next_commands(session: &Path, out: &Path, machine: Option<&Path>) -> Vec<String> {
    let dir = session.parent().unwrap_or(Path::new(""));
    let found_beside = same_file(&dir.join(BESIDE_LOG), out);
    let machine = machine
        .map(|p| format!(" --machine {}", p.display()))
        .unwrap_or_default();
    let cal = if found_beside {
        String::new()
    } else {
        format!(" --calibration {}", out.display())
    };
    let session_name = session.file_name();
    let mut logs: Vec<PathBuf> = std::fs::read_dir(if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    })
    .map(|rd| {
        rd.filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.file_name() != session_name && is_mapped_log(p))
            .collect()
    })
    .unwrap_or_default();
    logs.sort();
    let shown = |p: &Path| match dir.as_os_str().is_empty() {
        true => p.file_name().map(PathBuf::from).unwrap_or_default(),
        false => p.to_path_buf(),
    };
    let mut lines: Vec<String> = logs
        .iter()
        .take(3)
        .map(|p| format!("loadercal{machine} validate {}{cal}", shown(p).display()))
        .collect();
    if lines.is_empty() {
        lines.push(format!("loadercal{machine} validate LOG{cal}"));
    }
    lines
}

/// A log file (by extension) with its `<stem>.map.toml` beside it.
fn is_mapped_log(p: &Path) -> bool {
    let ext = p
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let is_log =
        ["xlsx", "xlsm", "xls", "ods", "csv", "tsv", "lvm", "tdms"].contains(&ext.as_str());
    is_log && p.with_extension("map.toml").is_file()
}

fn same_file(a: &Path, b: &Path) -> bool {
    matches!((std::fs::canonicalize(a), std::fs::canonicalize(b)), (Ok(x), Ok(y)) if x == y)
}

pub fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// The calibration's default path: `calibration.toml` beside the session, where
/// validate, payload and convert look for it.
pub fn default_out(session: &Path) -> PathBuf {
    session.parent().unwrap_or(Path::new("")).join(BESIDE_LOG)
}

/// The report page's default folder: `reports/fit-sensors/<session stem>/`.
pub fn default_report_dir(session: &Path) -> PathBuf {
    let stem = session
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "session".into());
    PathBuf::from("reports").join("fit-sensors").join(stem)
}

/// The channel map as the calibration names it: "header names", else its file name.
pub fn map_name(map_used: &str) -> String {
    if map_used == "header names" {
        map_used.to_string()
    } else {
        file_name(Path::new(map_used))
    }
}

/// Refuses a `--tape-error-mm` that is not a standard error (finite, >= 0 mm).
pub fn check_tape_error_mm(mm: f64) -> anyhow::Result<()> {
    if !(mm.is_finite() && mm >= 0.0) {
        anyhow::bail!("--tape-error-mm {mm}: expected a standard error >= 0 mm");
    }
    Ok(())
}

/// Where the calibration's pressure maps came from: the spec file `given`
/// (--pressure-spec) by its file name only, so the calibration's bytes do not
/// depend on where the spec lay; else the bundled spec, with a note saying so.
pub fn name_spec(
    cal: &mut Calibration,
    given: Option<&Path>,
    notes: &mut Vec<crate::console::Note>,
) {
    match given {
        Some(p) => cal.pressure_spec = file_name(p),
        None => notes.push(bundled_spec_note()),
    }
}

/// The note when the pressure maps come from the bundled spec.
pub fn bundled_spec_note() -> crate::console::Note {
    crate::console::Note::info(format!(
        "pressure maps from {} (0.5-4.5 V over 0-400 bar): pass --pressure-spec for your sensors",
        crate::calibrate::pressure::DEFAULT_SPEC_PATH
    ))
}

/// The text summary.
pub fn text(cal: &Calibration, machine: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "session: {} (channel map: {})",
        cal.session, cal.channel_map
    );
    let _ = writeln!(
        s,
        "machine: {machine} (geometry sha256 {})",
        &cal.machine.geometry_sha256[..16]
    );
    let _ = writeln!(
        s,
        "tape error: {} mm per hand-measured extension",
        cal.tape_error_mm
    );
    for sensor in AngleSensor::ALL {
        if let Some(a) = cal.angle(sensor) {
            s.push('\n');
            s.push_str(&sensor_text(sensor, a, cal.tape_error_mm));
        }
    }
    let _ = writeln!(s, "\npressure maps (spec: {}):", cal.pressure_spec);
    for (role, p) in &cal.pressure {
        let _ = writeln!(
            s,
            "  {role:<14} p [bar] = {:.4} + {:.4} * x [{u}]   valid {} .. {} {u}{}",
            p.offset_bar,
            p.gain_bar_per_unit,
            sig(p.valid_min),
            sig(p.valid_max),
            match p.zero_reading {
                Some(z) => format!(
                    "   zero reading {z} {} (offset correction {:.3} bar)",
                    p.input_unit, p.offset_correction_bar
                ),
                None => "   no zero reading".into(),
            },
            u = p.input_unit
        );
    }
    s
}

fn sensor_text(sensor: AngleSensor, a: &AngleCalibration, tape_mm: f64) -> String {
    let mut s = String::new();
    let u = &a.input_unit;
    let _ = writeln!(s, "{}: {}", sensor.name(), a.angle);
    let _ = writeln!(
        s,
        "  {} poses, {} samples; output noise (pooled std) {:.3e} {u}",
        a.poses, a.samples, a.output_noise
    );
    let loo: Vec<String> = a
        .loo_rms_deg
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if v.is_finite() {
                format!("degree {} {:.4}", i + 1, v)
            } else {
                format!("degree {} -", i + 1)
            }
        })
        .collect();
    let _ = writeln!(
        s,
        "  degree {} ({}); leave-one-out RMS [deg]: {}",
        a.degree,
        match a.degree_chosen_by {
            crate::calibrate::sensors::DegreeChoice::LeaveOneOut => "chosen by leave-one-out error",
            crate::calibrate::sensors::DegreeChoice::Given => "given by --degree",
        },
        loo.join(", ")
    );
    let _ = writeln!(
        s,
        "  angle [deg] = sum c_k u^k, u = (x [{u}] - {}) / {}",
        sig(a.centre),
        sig(a.scale)
    );
    for (k, c) in a.coefficients_deg.iter().enumerate() {
        let _ = writeln!(
            s,
            "    c{k} = {c:>12.6} +- {:.6} deg",
            a.covariance_deg2[k][k].max(0.0).sqrt()
        );
    }
    let _ = writeln!(
        s,
        "  R^2 {:.8}; residuals: RMS {:.4} deg, max {:.4} deg, std {:.4} deg",
        a.r_squared, a.rms_residual_deg, a.max_residual_deg, a.residual_std_deg
    );
    let _ = writeln!(
        s,
        "  valid output range {} .. {} {u} (tolerance {:.3e} {u}); angles {:.3} .. {:.3} deg",
        sig(a.valid_min),
        sig(a.valid_max),
        a.tolerance,
        a.angle_deg(a.valid_min).min(a.angle_deg(a.valid_max)),
        a.angle_deg(a.valid_min).max(a.angle_deg(a.valid_max))
    );
    let max_tape = a
        .points
        .iter()
        .map(|p| p.tape_angle_std_deg)
        .fold(0.0, f64::max);
    let _ = writeln!(
        s,
        "  tape error {tape_mm} mm -> angle error {:.4} deg RMS over the poses (max {:.4} deg)",
        a.tape_angle_rms_deg, max_tape
    );
    let out: Vec<String> = a
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.stands_out)
        .map(|(i, p)| {
            format!(
                "pose {} (sample {}, L1ex {:.4} m, L2ex {:.4} m): residual {:.4} deg, t = {:.2}",
                i + 1,
                p.first_sample,
                p.l1ex_m,
                p.l2ex_m,
                p.residual_deg,
                p.studentized.unwrap_or(f64::NAN)
            )
        })
        .collect();
    if out.is_empty() {
        let _ = writeln!(
            s,
            "  poses that stand out (|studentized| > {STUDENTIZED_LIMIT}): none"
        );
    } else {
        let _ = writeln!(
            s,
            "  poses that stand out (|studentized| > {STUDENTIZED_LIMIT}):"
        );
        for o in out {
            let _ = writeln!(s, "    {o}");
        }
    }
    s
}
