//! The cycles of a SYNTHETIC loading log planned from its spec: per cycle the heap
//! (stratified loads and carry heights), the poses of the path and the phase times,
//! and the contact force. Units: m, rad, s, kg, N.

use anyhow::bail;

use super::LoadingSpec;
use crate::machine::Machine;
use crate::math::{Real, Vec2, deg, rad, v2};
use crate::model::kinematics;
use crate::synth::Noise;
use crate::synth::campaign::Path;
use crate::synth::heap::Heap;

/// One cycle's plan: its heap, the times of its phases and its contact force.
#[derive(Debug, Clone)]
pub(super) struct CyclePlan {
    pub(super) heap: Heap,
    pub(super) bite: Real,
    pub(super) dig0: Real,
    pub(super) breakout: Real,
    pub(super) rise0: Real,
    pub(super) carry0: Real,
    pub(super) carry1: Real,
    pub(super) dump0: Real,
    pub(super) dump1: Real,
    pub(super) end: Real,
    pub(super) force: Vec2,
    /// The bucket angle to gravity (rad) where material starts to leave and where it is gone.
    pub(super) leave_from: Real,
    pub(super) leave_to: Real,
}

impl CyclePlan {
    /// The mass in the bucket (kg) at `t` with the bucket at `angle` to gravity (rad).
    pub(super) fn held(&self, t: Real, angle: Real) -> Real {
        let m = self.heap.mass;
        if t < self.dig0 || t >= self.dump1 {
            0.0
        } else if t < self.breakout {
            self.bite * (t - self.dig0) / (self.breakout - self.dig0)
        } else if t < self.rise0 {
            self.bite
        } else if t < self.carry0 {
            self.bite + (m - self.bite) * (t - self.rise0) / (self.carry0 - self.rise0)
        } else if t < self.dump0 {
            m
        } else {
            let f = ((angle - self.leave_to) / (self.leave_from - self.leave_to)).clamp(0.0, 1.0);
            m * f
        }
    }
    /// The contact force at the cutting edge (N) at `t`: rising (as the penetration
    /// deepens) to breakout, then falling to zero over half the breakout.
    pub(super) fn contact(&self, t: Real) -> Vec2 {
        if t < self.dig0 {
            return Vec2::zeros();
        }
        if t < self.breakout {
            let s = (t - self.dig0) / (self.breakout - self.dig0);
            return self.force * s.powf(1.5);
        }
        let fall = 0.5 * (self.rise0 - self.breakout);
        let u = (t - self.breakout) / fall;
        if u < 1.0 {
            self.force * (1.0 - u)
        } else {
            Vec2::zeros()
        }
    }
}

/// The tilt extension (m) at lift extension `l1` whose bucket angle to the chassis is
/// nearest `theta` (rad), kept `margin` (m) inside the reachable range.
pub(super) fn l2_for(m: &Machine, l1: Real, theta: Real, margin: Real) -> anyhow::Result<Real> {
    let n = 200;
    let reach: Vec<Real> = (0..=n)
        .map(|i| m.tilt.stroke * i as Real / n as Real)
        .filter(|&l2| kinematics::forward(m, l1, l2).is_ok())
        .collect();
    let (Some(&lo), Some(&hi)) = (reach.first(), reach.last()) else {
        bail!("lift extension {l1} m: no tilt extension reaches a pose (check the spec's heights)");
    };
    let (lo, hi) = (lo + margin, hi - margin);
    let angle = |l2: Real| kinematics::forward(m, l1, l2).map(|p| p.theta_bkt);
    // theta_bkt rises with L2 (extending the tilt cylinder curls the bucket).
    let (mut a, mut b) = (lo, hi);
    if !angle(a).is_ok_and(|x| x < theta) {
        return Ok(a);
    }
    if !angle(b).is_ok_and(|x| x > theta) {
        return Ok(b);
    }
    for _ in 0..60 {
        let mid = 0.5 * (a + b);
        if angle(mid).is_ok_and(|x| x < theta) {
            a = mid;
        } else {
            b = mid;
        }
    }
    Ok(0.5 * (a + b))
}

/// Draws a value from stratum `k` (of `n`) of `[lo, hi]`.
pub(super) fn stratum(noise: &mut Noise, [lo, hi]: [Real; 2], k: usize, n: usize) -> Real {
    lo + (hi - lo) * (k as Real + noise.uniform()) / n as Real
}

/// A random order of 0..n (Fisher-Yates).
pub(super) fn shuffled(noise: &mut Noise, n: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = ((noise.uniform() * (i + 1) as Real) as usize).min(i);
        v.swap(i, j);
    }
    v
}

/// The motion and the plan of every cycle.
pub(super) fn plan(
    spec: &LoadingSpec,
    m: &Machine,
    noise: &mut Noise,
) -> anyhow::Result<(Path, Vec<CyclePlan>)> {
    let n = spec.cycles;
    let (loads, heights) = (shuffled(noise, n), shuffled(noise, n));
    let carry_theta = rad(spec.carry_bucket_deg);
    let margin = 0.01;
    let flat = l2_for(m, spec.dig_l1ex_m, 0.0, margin)?;
    let dig_top = spec.dig_l1ex_m + spec.dig_rise_m;
    let dig_end = [dig_top, l2_for(m, dig_top, 0.5 * carry_theta, margin)?];
    let broke_l1 = dig_top + 0.03;
    let broke = [broke_l1, l2_for(m, broke_l1, carry_theta, margin)?];
    let dump_up = [
        spec.dump_l1ex_m,
        l2_for(m, spec.dump_l1ex_m, carry_theta, margin)?,
    ];
    let dumped = [
        spec.dump_l1ex_m,
        l2_for(m, spec.dump_l1ex_m, -std::f64::consts::PI, 0.02)?,
    ];
    let dumped_theta = kinematics::forward(m, dumped[0], dumped[1])?.theta_bkt + m.pitch;
    let leave_from = rad(spec.dump_start_deg);
    if dumped_theta >= leave_from {
        bail!(
            "dump_start_deg = {}: the dumped bucket only reaches {:.1} deg, so the material never leaves",
            spec.dump_start_deg,
            deg(dumped_theta)
        );
    }
    let leave_to = dumped_theta + 0.25 * (leave_from - dumped_theta);
    let mut path = Path::new([spec.dig_l1ex_m, flat]);
    let mut plans = Vec::with_capacity(n);
    let full = spec.load_kg[1].max(1.0);
    for k in 0..n {
        let mass = stratum(noise, spec.load_kg, loads[k], n);
        let carry_l1 = stratum(noise, spec.carry_l1ex_m, heights[k], n);
        let carry = [carry_l1, l2_for(m, carry_l1, carry_theta, margin)?];
        let dx = spec.cog_offset_x_m[0]
            + (spec.cog_offset_x_m[1] - spec.cog_offset_x_m[0]) * noise.uniform();
        let dz = spec.cog_offset_z_m[0]
            + (spec.cog_offset_z_m[1] - spec.cog_offset_z_m[0]) * noise.uniform();
        let reference = kinematics::forward(m, carry[0], carry[1])?.theta_bkt + m.pitch;
        let heap = Heap {
            mass,
            centre: m.bucket.cog + v2(dx, dz),
            half_length: spec.heap_half_length_m,
            reference_angle: reference,
            slump_m_per_rad: spec.slump_m_per_deg * deg(1.0),
            slump_max_m: spec.slump_max_m,
        };
        path.hold(spec.approach_s);
        let dig0 = path.now;
        path.go_in(dig_end, spec.dig_s);
        let breakout = path.now;
        path.go_in(broke, spec.breakout_s);
        let rise0 = path.now;
        path.go(carry, spec.speed_m_per_s);
        let carry0 = path.now;
        path.hold(spec.carry_s);
        let carry1 = path.now;
        path.go(dump_up, spec.speed_m_per_s);
        let dump0 = path.now;
        path.go_in(dumped, spec.dump_s);
        let dump1 = path.now;
        path.hold(1.0);
        path.go([spec.dig_l1ex_m, flat], spec.speed_m_per_s);
        path.hold(spec.pause_s);
        let bite_scale = 0.4 + 0.6 * (mass / full).clamp(0.0, 1.0);
        plans.push(CyclePlan {
            heap,
            bite: mass / (1.0 - spec.spill_fraction),
            dig0,
            breakout,
            rise0,
            carry0,
            carry1,
            dump0,
            dump1,
            end: path.now,
            force: v2(spec.breakout_force_n[0], spec.breakout_force_n[1]) * bite_scale,
            leave_from,
            leave_to,
        });
    }
    Ok((path, plans))
}
