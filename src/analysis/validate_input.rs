//! validate's input: a calibrated log ([`Calibrated`]) as the SI arrays the
//! comparison reads ([`Loaded`], samples without a time stamp left out), and both
//! models' curves over the swept extension for the figure and curves.csv.

use crate::analysis::validate::{Samples, Test, model_curve};
use crate::calibrate::Calibrated;
use crate::calibrate::file::FileRef;
use crate::console::Note;
use crate::log::synthetic::Synthetic;
use crate::machine::Machine;
use crate::model::{ModelKind, Options};

/// A log read into SI arrays, with the notes for stderr.
pub struct Loaded {
    pub time: Vec<f64>,
    pub l1ex: Vec<f64>,
    pub l2ex: Vec<f64>,
    pub p: [Vec<f64>; 4],
    pub notes: Vec<Note>,
    /// Whether the log is SYNTHETIC and what says so.
    pub synthetic: Synthetic,
    /// The calibration applied (None: the log needed none).
    pub calibration: Option<FileRef>,
}

impl Loaded {
    /// The arrays as validate's samples.
    pub fn samples(&self) -> Samples<'_> {
        Samples {
            time: &self.time,
            l1ex: &self.l1ex,
            l2ex: &self.l2ex,
            p_lift_piston: &self.p[0],
            p_lift_rod: &self.p[1],
            p_tilt_piston: &self.p[2],
            p_tilt_rod: &self.p[3],
        }
    }
}

/// A calibrated log's time, extensions and pressures; samples without a time stamp
/// are dropped, with a warning naming the first.
pub fn from_calibrated(cal: &Calibrated) -> anyhow::Result<Loaded> {
    let mut notes = Vec::new();
    let [a, b, c, d] = cal.pressures()?;
    // Samples without a time stamp cannot be placed in time: dropped, with a warning.
    let keep: Vec<usize> = (0..cal.time.len())
        .filter(|&i| cal.time[i].is_finite())
        .collect();
    if keep.len() < cal.time.len() {
        let first = (0..cal.time.len())
            .find(|&i| !cal.time[i].is_finite())
            .unwrap_or(0);
        notes.push(Note::warning(format!(
            "{}: {} samples have a blank time stamp and are left out (the first is sample {})",
            cal.source,
            cal.time.len() - keep.len(),
            first + 1
        )));
    }
    let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    Ok(Loaded {
        time: pick(&cal.time),
        l1ex: pick(&cal.l1ex),
        l2ex: pick(&cal.l2ex),
        p: [pick(a), pick(b), pick(c), pick(d)],
        notes,
        synthetic: cal.frame.synthetic,
        calibration: cal.calibration.as_deref().map(FileRef::of).transpose()?,
    })
}

/// Both models' curves over the swept extension at the held one: (swept extension,
/// analytical, numerical), `n + 1` points (NaN where a model fails).
pub fn both_curves(
    m: &Machine,
    opts: Options,
    test: Test,
    held: f64,
    n: usize,
) -> Vec<(f64, f64, f64)> {
    let a = model_curve(m, ModelKind::Analytical, opts, test, held, n);
    let b = model_curve(m, ModelKind::Numerical, opts, test, held, n);
    a.iter().zip(&b).map(|(a, b)| (a.0, a.1, b.1)).collect()
}
