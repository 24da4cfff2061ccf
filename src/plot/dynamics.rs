//! Figures of `fit-dynamics` (docs/model.md §18): (1) per actuator, the friction seen
//! in each sliding sample (measured force minus the identified dynamics, N per
//! cylinder) against the extension rate, with the identified friction law at the
//! median force; (2) per calibration lift, the measured and modelled lift-cylinder
//! force (kN per cylinder) over time (no friction modelled at rest: it is anywhere
//! in its stiction band there); (3) per calibration lift, its log against time
//! ([`crate::plot::logcheck`]) with the samples the fit uses shaded.

use std::path::{Path, PathBuf};

use crate::calibrate::dynamics::{Identified, model_force};
use crate::calibrate::samples::Samples;
use crate::machine::Machine;
use crate::plot::logcheck;
use crate::plot::{Legend, LineChart, Panel, Series, SeriesStyle, color, render};

/// The friction figure.
pub fn friction(id: &Identified) -> LineChart {
    let mut panels = Vec::new();
    for (i, name) in ["lift", "tilt"].iter().enumerate() {
        let fr = id.fit.friction(i);
        let c0 = id.fit.friction_col(i);
        let mut pts = Vec::new();
        let mut forces = Vec::new();
        for r in id.rows.iter().filter(|r| r.actuator == i) {
            let dynamic: f64 = (0..c0)
                .chain(c0 + 4..r.x.len())
                .map(|c| r.x[c] * id.fit.estimate[c])
                .sum();
            let v = id.lifts[r.lift].data.motion[r.sample].qd[i];
            pts.push((v, (r.y - dynamic) * 1e-3));
            forces.push(id.lifts[r.lift].data.force[i][r.sample].abs());
        }
        forces.sort_by(f64::total_cmp);
        let f_med = forces.get(forces.len() / 2).copied().unwrap_or(0.0);
        let vmax = pts.iter().map(|p| p.0.abs()).fold(0.0, f64::max);
        let curve = |sign: f64| -> Vec<(f64, f64)> {
            (1..=40)
                .map(|k| {
                    let v = sign * vmax * k as f64 / 40.0;
                    (v, fr.force(v, f_med) * 1e-3)
                })
                .collect()
        };
        let mut p = Panel::new(
            "extension rate [m/s]",
            format!("{name} friction per cylinder [kN]"),
            vec![
                Series::points("measured - modelled dynamics", pts).with_color(color(0)),
                Series::line(
                    format!("identified, |F| = {:.0} kN", f_med * 1e-3),
                    curve(1.0),
                )
                .with_color(color(3)),
                Series::line("", curve(-1.0)).with_color(color(3)),
            ],
        );
        p.title = Some(format!("{name} cylinder"));
        p.legend = Legend::UpperLeft;
        panels.push(p);
    }
    LineChart::stacked("Friction against rate (fit-dynamics)", panels).with_size((900, 900))
}

/// The measured and modelled lift force over one calibration lift.
pub fn lift_force(m: &Machine, id: &Identified, l: usize) -> LineChart {
    let lift = &id.lifts[l];
    let mut meas = Vec::new();
    let mut model = Vec::new();
    for (k, r) in id.regs[l].iter().enumerate() {
        let t = lift.data.time[k];
        meas.push((t, lift.data.force[0][k] * 1e-3));
        if let Some(r) = r {
            let rate_min = id.file.selection.rate_min_m_per_s;
            let f = model_force(
                m,
                &id.fit,
                &r.at,
                &lift.data,
                k,
                0,
                lift.payload_kg,
                rate_min,
            );
            model.push((t, f * 1e-3));
        }
    }
    let mut p = Panel::new(
        "time [s]",
        "lift force per cylinder [kN]",
        vec![
            Series::line("measured", meas).with_color(color(0)),
            Series::line("modelled (inertia + friction)", model)
                .with_color(color(3))
                .with_style(SeriesStyle::Dashed),
        ],
    );
    p.legend = Legend::UpperRight;
    LineChart::stacked(
        format!(
            "{} ({} kg): measured vs modelled",
            lift.name, lift.payload_kg
        ),
        vec![p],
    )
}

/// The time-series check plot of calibration lift `l` read into `s`: the samples
/// the fit uses (a cylinder sliding) shaded.
pub fn lift_check(m: &Machine, id: &Identified, l: usize, s: &Samples) -> LineChart {
    let lift = &id.lifts[l];
    let mut used = vec![false; s.time.len()];
    for r in id.rows.iter().filter(|r| r.lift == l) {
        if let Some(u) = used.get_mut(r.sample) {
            *u = true;
        }
    }
    let synthetic = crate::log::synthetic::of_name(&lift.name).is_synthetic();
    let title = logcheck::title(&lift.name, synthetic, &format!(" ({} kg)", lift.payload_kg));
    let counts = (m.lift.count as usize, m.tilt.count as usize);
    logcheck::calibration_lift_figure(s, &lift.data, &used, &title, counts)
}

/// Writes every figure into `dir` (with `samples`, each lift's samples as read, the
/// lifts' check plots); returns the files.
pub fn write_all(
    m: &Machine,
    id: &Identified,
    samples: &[Samples],
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = render(&friction(id), &dir.join("friction"))?;
    for l in 0..id.lifts.len() {
        let stem = id.lifts[l]
            .name
            .rsplit_once('.')
            .map(|(s, _)| s.to_string())
            .unwrap_or_else(|| id.lifts[l].name.clone());
        out.extend(render(
            &lift_force(m, id, l),
            &dir.join(format!("force-{stem}")),
        )?);
        if let Some(s) = samples.get(l) {
            out.extend(render(
                &lift_check(m, id, l, s),
                &dir.join(logcheck::stem_of(&id.lifts[l].name)),
            )?);
        }
    }
    Ok(out)
}
