//! The time-series check plots of the logs the stages read: stacked panels over time
//! (s) of the four pressures (bar), the two extensions (m) and the cylinder forces
//! from the pressures (kN, each label saying total or per cylinder), with what the
//! stage made of the samples shaded on every panel, and the blank samples. [`figure`]:
//! a log weighed by `payload` (continuous cycles, the push test; the chassis page
//! links it; also each log of `scale-test`): steady-state windows, contacts, samples
//! left unweighed. [`lifts_figure`]: a log weighed in motion (`payload --dynamics`):
//! the lifts weighed and those not. [`calibration_lift_figure`]: a calibration lift of
//! `fit-dynamics`: the samples in the fit. [`session_figure`]: a calibration session
//! of `fit-sensors`: its hand-measured extensions and angle-sensor outputs, the
//! samples in no pose shaded.
//!
//! A long log is drawn as its envelope: the time axis cut into [`BUCKETS`] equal
//! spans and, in each, the samples where a channel has its smallest or largest
//! value (and its first blank), each channel its own, so every extreme and gap a
//! pixel column holds is drawn while the figure stays small. The shading comes
//! from every sample.

use crate::analysis::payload::Samples;
use crate::analysis::weighing::Analysis;
use crate::calibrate::motion::Prepared;
use crate::log::Frame;

use super::LineChart;
use super::timeseries::{
    PointTrack, Shading, Track, blank_spans, check_chart, check_chart_points, spans_of,
};

/// Time spans a long log is reduced to (about one per device pixel of the PNG).
pub const BUCKETS: usize = 1500;

/// The indices of `time` kept to draw `series` (each as long as `time`): all of them
/// for a short log, else per bucket of equal time span, the first and last sample,
/// each series' smallest and largest value and its first blank, in order.
pub fn envelope(time: &[f64], series: &[&[f64]], buckets: usize) -> Vec<usize> {
    envelope_in(&bucket_ranges(time, buckets), series)
}

/// The samples `start..end` of each bucket of [`envelope`] (a short log: each
/// sample its own bucket, so all are kept): found once, for each series' own
/// envelope.
pub fn bucket_ranges(time: &[f64], buckets: usize) -> Vec<(usize, usize)> {
    let n = time.len();
    if n <= 4 * buckets.max(1) {
        return (0..n).map(|i| (i, i + 1)).collect();
    }
    let (t0, t1) = (time[0], time[n - 1]);
    let width = (t1 - t0) / buckets as f64;
    let bucket = |t: f64| {
        if width > 0.0 && t.is_finite() {
            (((t - t0) / width).floor().max(0.0) as usize).min(buckets - 1)
        } else {
            0
        }
    };
    let mut ranges = Vec::with_capacity(buckets);
    let mut start = 0;
    while start < n {
        let b = bucket(time[start]);
        let mut end = start + 1;
        while end < n && bucket(time[end]) == b {
            end += 1;
        }
        ranges.push((start, end));
        start = end;
    }
    ranges
}

/// [`envelope`] over the buckets `ranges` ([`bucket_ranges`]).
pub fn envelope_in(ranges: &[(usize, usize)], series: &[&[f64]]) -> Vec<usize> {
    let mut keep = Vec::new();
    let mut idx = Vec::with_capacity(2 + 3 * series.len());
    for &(start, end) in ranges {
        idx.clear();
        idx.extend([start, end - 1]);
        for v in series {
            let (mut lo, mut hi, mut nan) = (None::<usize>, None::<usize>, None::<usize>);
            for (i, &x) in v.iter().enumerate().take(end).skip(start) {
                if !x.is_finite() {
                    nan.get_or_insert(i);
                    continue;
                }
                if lo.is_none_or(|j| x < v[j]) {
                    lo = Some(i);
                }
                if hi.is_none_or(|j| x > v[j]) {
                    hi = Some(i);
                }
            }
            idx.extend([lo, hi, nan].into_iter().flatten());
        }
        idx.sort_unstable();
        idx.dedup();
        keep.extend_from_slice(&idx);
    }
    keep
}

/// One log's traces for its check plot, SI (Pa, m, N; converted to bar, m, kN here).
pub struct Traces<'a> {
    /// s
    pub time: &'a [f64],
    /// Lift piston, lift rod, tilt piston, tilt rod (Pa).
    pub p: [&'a [f64]; 4],
    /// m
    pub l1ex: &'a [f64],
    pub l2ex: &'a [f64],
    /// Cylinder forces (N), each labelled with what it is of ("lift, per cylinder").
    pub forces: Vec<(String, &'a [f64])>,
}

impl<'a> Traces<'a> {
    /// The pressures and extensions of `s`, no force yet.
    pub fn of(s: &'a Samples) -> Traces<'a> {
        Traces {
            time: &s.time,
            p: [&s.p[0], &s.p[1], &s.p[2], &s.p[3]],
            l1ex: &s.l1ex,
            l2ex: &s.l2ex,
            forces: Vec::new(),
        }
    }

    /// With a force trace (N) labelled `label`.
    pub fn with_force(mut self, label: impl Into<String>, f: &'a [f64]) -> Traces<'a> {
        self.forces.push((label.into(), f));
        self
    }
}

/// "lift, total (2 cylinders)" / "tilt (1 cylinder)": what a total force is of.
pub fn total_label(name: &str, count: usize) -> String {
    if count > 1 {
        format!("{name}, total ({count} cylinders)")
    } else {
        format!("{name} (1 cylinder)")
    }
}

/// "lift, per cylinder (2 cylinders)" / "tilt (1 cylinder)": one cylinder's force.
pub fn per_cylinder_label(name: &str, count: usize) -> String {
    if count > 1 {
        format!("{name}, per cylinder ({count} cylinders)")
    } else {
        format!("{name} (1 cylinder)")
    }
}

/// The check plot's title: "SYNTHETIC: FILE: the log against time", `what` after
/// the file name when given (" (3000 kg)").
pub fn title(file: &str, synthetic: bool, what: &str) -> String {
    format!(
        "{}{file}{what}: the log against time",
        if synthetic { "SYNTHETIC: " } else { "" }
    )
}

/// The stem of the check plot of log `log` in a folder holding several:
/// `<log stem>-log-time-series`.
pub fn stem_of(log: &str) -> String {
    let name = std::path::Path::new(log)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!("{name}-{CHECK_STEM}")
}

/// The stem of a check plot alone in its folder.
pub const CHECK_STEM: &str = "log-time-series";

/// The check chart of `tr` with `shade` (blanks found from every sample when the
/// shading has none), a long log drawn as its [`envelope`].
pub fn chart(title: &str, tr: &Traces, mut shade: Shading) -> LineChart {
    let bar = |p: &[f64]| p.iter().map(|x| x / 1e5).collect::<Vec<f64>>();
    let kn = |f: &[f64]| f.iter().map(|x| x / 1e3).collect::<Vec<f64>>();
    let mut tracks = vec![
        Track {
            y_label: "pressure [bar]".into(),
            series: vec![
                ("lift piston".into(), bar(tr.p[0])),
                ("lift rod".into(), bar(tr.p[1])),
                ("tilt piston".into(), bar(tr.p[2])),
                ("tilt rod".into(), bar(tr.p[3])),
            ],
        },
        Track {
            y_label: "extension [m]".into(),
            series: vec![
                ("L1ex (lift)".into(), tr.l1ex.to_vec()),
                ("L2ex (tilt)".into(), tr.l2ex.to_vec()),
            ],
        },
    ];
    if !tr.forces.is_empty() {
        tracks.push(Track {
            y_label: "cylinder force [kN]".into(),
            series: tr
                .forces
                .iter()
                .map(|(name, f)| (name.clone(), kn(f)))
                .collect(),
        });
    }
    let t = tr.time;
    let blanks = shade
        .blanks
        .take()
        .unwrap_or_else(|| blank_spans(t, &tracks));
    // Each series its own envelope (its extremes per bucket, not every series'):
    // a series' line turns only where it does, and far fewer points are drawn.
    let ranges = bucket_ranges(t, BUCKETS);
    let tracks: Vec<PointTrack> = tracks
        .into_iter()
        .map(|k| PointTrack {
            y_label: k.y_label,
            series: k
                .series
                .into_iter()
                .map(|(name, v)| {
                    let keep = envelope_in(&ranges, &[&v]);
                    (name, keep.iter().map(|&i| (t[i], v[i])).collect())
                })
                .collect(),
        })
        .collect();
    check_chart_points(title, t, tracks, blanks, &shade)
}

/// The check figure of a payload analysis of `s`; `counts` the lift and tilt
/// cylinders (the force panel's label says the lift force is their total).
pub fn figure(s: &Samples, a: &Analysis, title: &str, counts: (usize, usize)) -> LineChart {
    let tr = Traces::of(s)
        .with_force(total_label("lift", counts.0), &a.series.lift_n)
        .with_force(total_label("tilt", counts.1), &a.series.tilt_n);
    let t = &s.time;
    let at = |i: usize| t.get(i).copied().unwrap_or(f64::NAN);
    // Unweighed: every input there (not a blank) but no payload (a failed pose,
    // |obs| below min_obs, or u above max_u_kg).
    let inputs_blank = |i: usize| {
        s.p.iter()
            .chain([&s.l1ex, &s.l2ex])
            .any(|v| !v[i].is_finite())
    };
    let unweighed: Vec<bool> = (0..t.len())
        .map(|i| !inputs_blank(i) && !a.weigh.mass_kg.get(i).is_some_and(|m| m.is_finite()))
        .collect();
    let shade = Shading {
        steady: a
            .windows
            .iter()
            .map(|w| (at(w.start), at(w.end.saturating_sub(1))))
            .collect(),
        rejected: spans_of(t, &unweighed),
        rejected_label: "not weighed (singular, u too large, failed)".into(),
        contacts: spans_of(t, &a.weigh.contact),
        ..Shading::default()
    };
    chart(title, &tr, shade)
}

/// The traces of `s` with the per-cylinder forces the dynamic model takes (`p`).
fn per_cylinder_traces<'a>(s: &'a Samples, p: &'a Prepared, counts: (usize, usize)) -> Traces<'a> {
    Traces::of(s)
        .with_force(per_cylinder_label("lift", counts.0), &p.force[0])
        .with_force(per_cylinder_label("tilt", counts.1), &p.force[1])
}

/// The check figure of a log weighed in motion (`payload --dynamics`): the lifts
/// weighed (their weighing windows) and the lifts not weighed shaded; the forces per
/// cylinder as the dynamic model takes them (`p` from [`crate::calibrate::motion`]).
pub fn lifts_figure(
    s: &Samples,
    p: &Prepared,
    lifts: &[crate::analysis::lifts::Lift],
    title: &str,
    counts: (usize, usize),
) -> LineChart {
    let tr = per_cylinder_traces(s, p, counts);
    let shade = Shading {
        steady: lifts
            .iter()
            .filter(|l| l.quality.rejected.is_none())
            .filter_map(|l| l.window.as_ref().map(|w| (w.start_s, w.end_s)))
            .collect(),
        steady_label: "lifts weighed (their windows)".into(),
        rejected: lifts
            .iter()
            .filter(|l| l.quality.rejected.is_some())
            .map(|l| (l.start_s, l.end_s))
            .collect(),
        rejected_label: "lifts not weighed".into(),
        ..Shading::default()
    };
    chart(title, &tr, shade)
}

/// The check figure of a calibration lift of `fit-dynamics`: the samples the fit
/// uses (`used`, a cylinder sliding) shaded, the forces per cylinder as the fit
/// takes them.
pub fn calibration_lift_figure(
    s: &Samples,
    p: &Prepared,
    used: &[bool],
    title: &str,
    counts: (usize, usize),
) -> LineChart {
    let tr = per_cylinder_traces(s, p, counts);
    let shade = Shading {
        steady: spans_of(&s.time, used),
        steady_label: "samples in the fit (sliding)".into(),
        ..Shading::default()
    };
    chart(title, &tr, shade)
}

/// The check figure of a calibration session (`fit-sensors`): the hand-measured
/// extensions (m) and the angle sensors' outputs (V, or mA for a current output)
/// against time, the samples that belong to no hand-measured pose shaded (the fit
/// averages each pose's samples, [`crate::calibrate::sensors::group_poses`], and
/// skips these); the title counts the poses.
pub fn session_figure(frame: &Frame, title: &str) -> LineChart {
    use crate::log::Role;
    use crate::units::Quantity;
    let col = |r: Role| frame.get(&r).map(|c| c.values.as_slice());
    let nan = vec![f64::NAN; frame.time.len()];
    let l1 = col(Role::L1ex).unwrap_or(&nan);
    let l2 = col(Role::L2ex).unwrap_or(&nan);
    let mut tracks = vec![Track {
        y_label: "hand-measured extension [m]".into(),
        series: vec![
            ("L1ex (lift)".into(), l1.to_vec()),
            ("L2ex (tilt)".into(), l2.to_vec()),
        ],
    }];
    for (q, label, scale) in [
        (Quantity::Voltage, "angle-sensor output [V]", 1.0),
        (Quantity::Current, "angle-sensor output [mA]", 1e3),
    ] {
        let series: Vec<(String, Vec<f64>)> = [
            (Role::BoomAngle, "boom angle sensor"),
            (Role::BellcrankAngle, "bellcrank angle sensor"),
        ]
        .into_iter()
        .filter_map(|(r, name)| {
            let c = frame.get(&r).filter(|c| c.unit.quantity() == q)?;
            Some((
                name.to_string(),
                c.values.iter().map(|v| v * scale).collect(),
            ))
        })
        .collect();
        if !series.is_empty() {
            tracks.push(Track {
                y_label: label.into(),
                series,
            });
        }
    }
    let mut in_pose = vec![false; frame.time.len()];
    let (groups, _) = crate::calibrate::sensors::group_poses(l1, l2);
    for i in groups.iter().flat_map(|g| &g.rows) {
        if let Some(x) = in_pose.get_mut(*i) {
            *x = true;
        }
    }
    // A session is a run of poses, each a few samples: every sample with both
    // extensions is in one, so the ones shaded are those the fit skips.
    let skipped: Vec<bool> = in_pose.iter().map(|x| !x).collect();
    let shade = Shading {
        rejected: spans_of(&frame.time, &skipped),
        rejected_label: "skipped (an extension blank)".into(),
        ..Shading::default()
    };
    let title = format!("{title} ({} poses)", groups.len());
    check_chart(&title, &frame.time, &tracks, &shade)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_calibration_lift_shades_the_samples_in_the_fit_and_labels_forces_per_cylinder() {
        // 10 samples at 1 s; the fit uses samples 3..=5: one band from 2.5 to 5.5 s
        // (half a sample either side), on the panel with the fewest series (the
        // extensions: 2), its legend naming what it is.
        let n = 10;
        let time: Vec<f64> = (0..n).map(f64::from).collect();
        let s = Samples {
            time: time.clone(),
            l1ex: vec![0.3; n as usize],
            l2ex: vec![0.2; n as usize],
            p: std::array::from_fn(|k| vec![1e6 * (k + 1) as f64; n as usize]),
            angles: None,
            angle_u: None,
            pressure_u: None,
        };
        let p = Prepared {
            time,
            force: [vec![1e5; n as usize], vec![5e4; n as usize]],
            ..Prepared::default()
        };
        let used: Vec<bool> = (0..n).map(|i| (3..=5).contains(&i)).collect();
        let c = calibration_lift_figure(&s, &p, &used, "t", (2, 1));
        assert_eq!(c.panels.len(), 3);
        let band = c.panels[1]
            .series
            .iter()
            .find(|x| x.name == "samples in the fit (sliding)")
            .expect("the band's legend on the extensions' panel");
        let xs: Vec<f64> = band
            .points
            .iter()
            .map(|q| q.0)
            .filter(|x| x.is_finite())
            .collect();
        assert_eq!(xs.iter().copied().fold(f64::INFINITY, f64::min), 2.5);
        assert_eq!(xs.iter().copied().fold(f64::NEG_INFINITY, f64::max), 5.5);
        // Pressures in bar (1e6 Pa = 10 bar), forces in kN per cylinder; the bands
        // (unnamed off the extensions' panel) come before the data.
        let data = |k: usize, name: &str| -> f64 {
            let s = c.panels[k].series.iter().find(|x| x.name == name);
            s.unwrap_or_else(|| panic!("no {name}")).points[0].1
        };
        assert_eq!(data(0, "lift piston"), 10.0);
        assert_eq!(data(0, "tilt rod"), 40.0);
        assert_eq!(data(2, "lift, per cylinder (2 cylinders)"), 100.0);
        assert_eq!(data(2, "tilt (1 cylinder)"), 50.0);
    }

    #[test]
    fn the_envelope_keeps_every_extreme_and_the_first_blank_of_each_bucket() {
        // 10 000 samples over 10 s in 100 buckets of 100 samples: a spike at 4321, a
        // dip at 8765, a blank at 5000; a sine elsewhere.
        let time: Vec<f64> = (0..10_000).map(|i| i as f64 * 1e-3).collect();
        let mut v: Vec<f64> = time.iter().map(|t| (t * 3.0).sin()).collect();
        v[4321] = 50.0;
        v[8765] = -50.0;
        v[5000] = f64::NAN;
        let series = [v.as_slice()];
        let keep = envelope(&time, &series, 100);
        assert!(keep.len() <= 100 * 5, "{}", keep.len());
        for i in [0, 4321, 8765, 5000, 9_999] {
            assert!(keep.contains(&i), "{i}");
        }
        // Every bucket keeps its own largest value: the envelope's maxima are the
        // data's, bucket by bucket.
        for b in 0..100 {
            let r = b * 100..(b + 1) * 100;
            let top = r
                .clone()
                .filter(|i| v[*i].is_finite())
                .map(|i| v[i])
                .fold(f64::MIN, f64::max);
            let kept = keep
                .iter()
                .filter(|i| r.contains(*i) && v[**i].is_finite())
                .map(|i| v[*i])
                .fold(f64::MIN, f64::max);
            assert_eq!(top, kept, "bucket {b}");
        }
        // A short log is kept whole.
        assert_eq!(envelope(&time[..300], &[&v[..300]], 100).len(), 300);
        // A long log whose time never moves is one bucket: its first and last
        // sample, the extremes and the first blank (5), not every sample.
        let still = vec![1.0; 10_000];
        assert_eq!(
            envelope(&still, &series, 100),
            vec![0, 4321, 5000, 8765, 9_999]
        );
    }
}
