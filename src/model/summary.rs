//! The printed results of `pose`, `forces` and `estimate`: a pose, the forces and
//! reactions of a pose, an external-force estimate, as JSON (keys carry their units)
//! and as text tables. The model's numbers as they are, in output units (deg, N, bar).

use std::collections::BTreeMap;

use crate::machine::Machine;
use crate::math::{Vec2, deg};
use crate::model::{Estimate, Forces, ModelKind, Options, Pose, Reactions};

/// A pose as printed (JSON keys carry their units).
#[derive(Debug, serde::Serialize)]
pub struct PoseOut {
    pub l1ex_m: f64,
    pub l2ex_m: f64,
    pub theta_boom_deg: f64,
    pub theta_bkt_deg: f64,
    pub bellcrank_rel_deg: f64,
    pub bucket_rel_deg: f64,
    /// Every point (x, z) in m, chassis frame.
    pub points: BTreeMap<&'static str, [f64; 2]>,
}

impl PoseOut {
    pub fn new(p: &Pose) -> PoseOut {
        PoseOut {
            l1ex_m: p.l1ex,
            l2ex_m: p.l2ex,
            theta_boom_deg: deg(p.theta_boom),
            theta_bkt_deg: deg(p.theta_bkt),
            bellcrank_rel_deg: deg(p.bellcrank_rel()),
            bucket_rel_deg: deg(p.bucket_rel()),
            points: p.points().iter().map(|(n, v)| (*n, [v.x, v.y])).collect(),
        }
    }

    /// The pose as a text table.
    pub fn text(&self) -> String {
        let mut s = String::new();
        s += &format!("lift extension L1ex          {:>10.4} m\n", self.l1ex_m);
        s += &format!("tilt extension L2ex          {:>10.4} m\n", self.l2ex_m);
        s += &format!(
            "boom angle theta_boom        {:>10.3} deg\n",
            self.theta_boom_deg
        );
        s += &format!(
            "bucket angle theta_bkt       {:>10.3} deg (0 = flat, + = curl)\n",
            self.theta_bkt_deg
        );
        s += &format!(
            "bellcrank angle to the boom  {:>10.3} deg\n",
            self.bellcrank_rel_deg
        );
        s += &format!(
            "bucket angle to the boom     {:>10.3} deg\n",
            self.bucket_rel_deg
        );
        s += "point        x [m]      z [m]\n";
        for name in crate::model::kinematics::POINT_NAMES {
            let p = self.points[name];
            s += &format!("{name:<6} {:>10.4} {:>10.4}\n", p[0], p[1]);
        }
        s
    }
}

/// Reactions as printed: `{"O": [fx, fz], ...}` in N.
pub fn reactions_out(r: &Reactions) -> BTreeMap<&'static str, [f64; 2]> {
    r.named().iter().map(|(n, v)| (*n, [v.x, v.y])).collect()
}

/// The reactions as a text table.
pub fn reactions_text(r: &Reactions) -> String {
    let mut s = String::from(
        "pin  (chassis-side body on bucket-side body)   Fx [N]        Fz [N]       |F| [N]\n",
    );
    let what = [
        "chassis -> boom",
        "chassis -> lift cylinders",
        "lift cylinders -> boom",
        "chassis -> tilt cylinder",
        "tilt cylinder -> bellcrank",
        "boom -> bellcrank",
        "bellcrank -> link",
        "link -> bucket",
        "boom -> bucket",
    ];
    for ((name, v), w) in r.named().iter().zip(what) {
        s += &format!(
            "{name:<4} {w:<40} {:>12.1} {:>12.1} {:>12.1}\n",
            v.x,
            v.y,
            v.norm()
        );
    }
    s
}

/// Forces as printed.
#[derive(Debug, serde::Serialize)]
pub struct ForcesOut {
    pub model: ModelKind,
    pub minor_masses: bool,
    pub lift_total_n: f64,
    pub lift_per_cylinder_n: f64,
    pub tilt_n: f64,
    pub link_tension_n: f64,
    pub external_force_n: [f64; 2],
    pub reactions: BTreeMap<&'static str, [f64; 2]>,
    pub pressures_bar: BTreeMap<&'static str, f64>,
    pub pose: PoseOut,
}

impl ForcesOut {
    pub fn new(
        m: &Machine,
        kind: ModelKind,
        opts: Options,
        pose: &Pose,
        f: &Forces,
        ext: Vec2,
    ) -> ForcesOut {
        let mut pressures_bar = BTreeMap::new();
        pressures_bar.insert("lift_piston", f.lift_holding_pressure(m) / 1e5);
        pressures_bar.insert("tilt_piston", f.tilt_holding_pressure(m) / 1e5);
        ForcesOut {
            model: kind,
            minor_masses: opts.minor_masses,
            lift_total_n: f.lift_total,
            lift_per_cylinder_n: f.lift_per_cylinder(m),
            tilt_n: f.tilt,
            link_tension_n: f.link_tension,
            external_force_n: [ext.x, ext.y],
            reactions: reactions_out(&f.reactions),
            pressures_bar,
            pose: PoseOut::new(pose),
        }
    }
}

/// An estimate as printed.
#[derive(Debug, serde::Serialize)]
pub struct EstimateOut {
    pub model: ModelKind,
    pub minor_masses: bool,
    pub lift_total_n: f64,
    pub tilt_n: f64,
    pub fx_n: f64,
    pub fz_n: f64,
    pub payload_kg: f64,
    /// sin of the angle between O->H and H->P; the estimate is singular at 0.
    pub obs: f64,
    pub link_tension_n: f64,
    pub reactions: BTreeMap<&'static str, [f64; 2]>,
    pub pose: PoseOut,
}

impl EstimateOut {
    pub fn new(
        m: &Machine,
        kind: ModelKind,
        opts: Options,
        pose: &Pose,
        lift_total: f64,
        tilt: f64,
        e: &Estimate,
    ) -> EstimateOut {
        EstimateOut {
            model: kind,
            minor_masses: opts.minor_masses,
            lift_total_n: lift_total,
            tilt_n: tilt,
            fx_n: e.force.x,
            fz_n: e.force.y,
            payload_kg: e.payload_kg(m),
            obs: e.obs,
            link_tension_n: e.link_tension,
            reactions: reactions_out(&e.reactions),
            pose: PoseOut::new(pose),
        }
    }
}

/// |obs| below which an estimate is flagged as ill-conditioned.
pub const OBS_WARN: f64 = 0.05;
