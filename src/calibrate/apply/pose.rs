//! The pose channels of a calibrated log (docs/model.md §4, §5, §10): both angles (rad)
//! and both extensions (m), the missing pair from the logged one by inverse
//! (extensions from angles) or forward (angles from extensions) kinematics.

use anyhow::bail;

use crate::console::Note;
use crate::log::{Frame, Role};
use crate::machine::Machine;
use crate::math::Real;
use crate::model::kinematics;
use crate::units::Quantity;

/// The pose channels of a log, each complete.
pub(super) struct PoseChannels {
    pub(super) boom: Vec<Real>,
    pub(super) bellcrank: Vec<Real>,
    pub(super) l1ex: Vec<Real>,
    pub(super) l2ex: Vec<Real>,
    pub(super) extensions_from_log: bool,
}

/// Both angles and both extensions: the logged ones, the missing pair from the other
/// by inverse (extensions from angles) or forward (angles from extensions)
/// kinematics. Extensions in V or mA are ignored with a note.
pub(super) fn pose_channels(
    frame: &Frame,
    machine: &Machine,
    boom: Option<Vec<Real>>,
    bellcrank: Option<Vec<Real>>,
    notes: &mut Vec<Note>,
) -> anyhow::Result<PoseChannels> {
    let src = &frame.source;
    let length_col = |r: &Role| {
        frame
            .get(r)
            .filter(|c| c.unit.quantity() == Quantity::Length)
    };
    let ext = match (length_col(&Role::L1ex), length_col(&Role::L2ex)) {
        (Some(a), Some(b)) => Some((a.values.clone(), b.values.clone())),
        _ => None,
    };
    for r in [Role::L1ex, Role::L2ex] {
        if let Some(c) = frame.get(&r)
            && c.unit.quantity() != Quantity::Length
        {
            notes.push(Note::info(format!(
                "{src}: {r} is a sensor output ({}); loadercal has no calibration for extension sensors, so it is ignored",
                c.unit
            )));
        }
    }
    let extensions_from_log = ext.is_some();
    let (boom, bellcrank, l1ex, l2ex) = match (boom, bellcrank, ext) {
        (Some(th), Some(ps), Some((l1, l2))) => (th, ps, l1, l2),
        (Some(th), Some(ps), None) => {
            let (l1, l2) = extensions_of(machine, &th, &ps);
            (th, ps, l1, l2)
        }
        (_, _, Some((l1, l2))) => {
            let (th, ps) = angles_of(machine, &l1, &l2, src, notes);
            (th, ps, l1, l2)
        }
        (boom, bellcrank, None) => {
            let missing: Vec<&str> = [
                ("boom_angle", boom.is_none()),
                ("bellcrank_angle", bellcrank.is_none()),
            ]
            .iter()
            .filter(|(_, m)| *m)
            .map(|(r, _)| *r)
            .collect();
            bail!(
                "{src}: no channel for {} and no l1ex/l2ex in m or mm (map: {}): the pose needs both angle sensors or both extensions",
                missing.join(" and "),
                frame.map_used
            );
        }
    };
    Ok(PoseChannels {
        boom,
        bellcrank,
        l1ex,
        l2ex,
        extensions_from_log,
    })
}

/// L1ex, L2ex (m) from the two angles (rad) by inverse kinematics; blank where an
/// angle is.
fn extensions_of(machine: &Machine, th: &[Real], ps: &[Real]) -> (Vec<Real>, Vec<Real>) {
    // The samples are independent: solved in parallel, gathered in order.
    use rayon::prelude::*;
    th.par_iter()
        .zip(ps)
        .with_min_len(4096)
        .map(|(&t, &p)| {
            if t.is_finite() && p.is_finite() {
                let e = kinematics::inverse(machine, t, p);
                (e.l1ex, e.l2ex)
            } else {
                (Real::NAN, Real::NAN)
            }
        })
        .unzip()
}

/// The boom and bellcrank angles (rad) from the logged extensions by forward
/// kinematics; blank (and counted in a warning) where the linkage cannot assemble.
fn angles_of(
    machine: &Machine,
    l1: &[Real],
    l2: &[Real],
    src: &str,
    notes: &mut Vec<Note>,
) -> (Vec<Real>, Vec<Real>) {
    // The samples are independent: solved in parallel, gathered in order.
    use rayon::prelude::*;
    let poses: Vec<Option<(Real, Real)>> = l1
        .par_iter()
        .zip(l2)
        .with_min_len(4096)
        .map(|(&a, &b)| {
            (a.is_finite() && b.is_finite())
                .then(|| {
                    kinematics::solve_boom(machine, a)
                        .and_then(|bp| kinematics::solve_linkage(machine, &bp, b).ok())
                })
                .flatten()
                .map(|p| (p.theta_boom, p.bellcrank_rel()))
        })
        .collect();
    let (mut th, mut ps) = (Vec::with_capacity(l1.len()), Vec::with_capacity(l1.len()));
    let mut unsolved = (0usize, None);
    for (i, pose) in poses.into_iter().enumerate() {
        let (t, p) = pose.unwrap_or_else(|| {
            // Both logged, yet no pose: the linkage cannot assemble them.
            if l1[i].is_finite() && l2[i].is_finite() {
                unsolved.0 += 1;
                unsolved.1.get_or_insert(i);
            }
            (Real::NAN, Real::NAN)
        });
        th.push(t);
        ps.push(p);
    }
    notes.push(Note::info(format!(
        "{src}: no angle channels; boom and bellcrank angles from the logged extensions by forward kinematics"
    )));
    if let (count, Some(first)) = unsolved {
        notes.push(Note::warning(format!(
            "{src}: {count} samples have extensions the linkage cannot assemble (first at sample {}); their angles are blank",
            first + 1
        )));
    }
    (th, ps)
}
