//! The payload of a SYNTHETIC loading cycle as a heap of mass points in the bucket
//! (bucket frame: origin H, x forward and z up in the flat pose, m; masses in kg).
//!
//! Richer than the estimator's model (one point load rigidly fixed in the bucket,
//! docs/model.md §17): the heap's points slide along the floor as the bucket's angle to
//! gravity changes (the material slumps towards the low side), the fill grows during the
//! dig, the excess spills over the lip after breakout, and in the dump the material
//! leaves progressively, the front (cutting-edge side) first. Statics needs only the
//! heap's total mass and its centre of gravity ([`Heap::at`]).

use crate::math::{Real, Vec2, v2};

/// The number of mass points along the floor.
pub const POINTS: usize = 7;

/// The heap of one cycle: its shape when full, at the bucket angle it was formed at.
#[derive(Debug, Clone, PartialEq)]
pub struct Heap {
    /// The mass when full (kg), after the spill: the cycle's carry mass.
    pub mass: Real,
    /// The centre of gravity of the full heap (bucket frame, m) at the reference angle.
    pub centre: Vec2,
    /// Half the heap's length along the bucket floor (m).
    pub half_length: Real,
    /// The bucket angle to gravity (rad) the heap settled at (its carry angle).
    pub reference_angle: Real,
    /// Floor-wise slide of the material per radian of bucket angle away from the
    /// reference (m/rad, towards the low side), and its limit (m).
    pub slump_m_per_rad: Real,
    pub slump_max_m: Real,
}

/// The heap's total mass (kg) and centre of gravity (bucket frame, m) at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Load {
    pub mass: Real,
    pub cog: Vec2,
}

impl Heap {
    /// The floor positions (fraction of the half length, -1 back .. 1 front) and the
    /// full heap's share at each (a triangular profile, highest in the middle).
    fn profile() -> [(Real, Real); POINTS] {
        let mut out = [(0.0, 0.0); POINTS];
        let mut total = 0.0;
        for (k, o) in out.iter_mut().enumerate() {
            let s = -1.0 + 2.0 * k as Real / (POINTS - 1) as Real;
            let w = 1.2 - s.abs();
            *o = (s, w);
            total += w;
        }
        for o in &mut out {
            o.1 /= total;
        }
        out
    }

    /// The heap holding `held` kg (0 ..= more than `mass` while overfilled) with the
    /// bucket at `angle` (rad, the bucket's rotation to gravity, positive = rolled
    /// back). Below the full mass the front points are the ones missing (material
    /// leaves over the lip); above it, every point holds proportionally more.
    pub fn at(&self, held: Real, angle: Real) -> Load {
        if held <= 0.0 || self.mass <= 0.0 {
            return Load {
                mass: 0.0,
                cog: self.centre,
            };
        }
        // Rolled back further than at the reference: the floor's front is higher and
        // the material slides back (towards -x in the bucket frame), and the reverse.
        let slide = (-self.slump_m_per_rad * (angle - self.reference_angle))
            .clamp(-self.slump_max_m, self.slump_max_m);
        let scale = (held / self.mass).max(1.0);
        let mut left = held;
        let (mut m, mut moment) = (0.0, Vec2::zeros());
        for (s, w) in Self::profile() {
            let full = w * self.mass * scale;
            let here = full.min(left.max(0.0));
            left -= here;
            let p = self.centre + v2(s * self.half_length + slide, 0.0);
            m += here;
            moment += p * here;
        }
        Load {
            mass: m,
            cog: if m > 0.0 { moment / m } else { self.centre },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn heap() -> Heap {
        Heap {
            mass: 3000.0,
            centre: v2(0.6, 0.3),
            half_length: 0.4,
            reference_angle: 0.2,
            slump_m_per_rad: 0.1,
            slump_max_m: 0.05,
        }
    }

    #[test]
    fn the_full_heap_sits_at_its_centre_at_the_reference_angle() {
        // A symmetric profile: the centre of gravity is the heap's centre.
        let l = heap().at(3000.0, 0.2);
        assert_relative_eq!(l.mass, 3000.0, epsilon = 1e-9);
        assert_relative_eq!(l.cog.x, 0.6, epsilon = 1e-12);
        assert_relative_eq!(l.cog.y, 0.3, epsilon = 1e-12);
    }

    #[test]
    fn rolling_back_slides_the_material_back_up_to_the_limit() {
        // 0.3 rad further back at 0.1 m/rad: 0.03 m back; 1 rad: capped at 0.05 m.
        assert_relative_eq!(heap().at(3000.0, 0.5).cog.x, 0.57, epsilon = 1e-12);
        assert_relative_eq!(heap().at(3000.0, 1.2).cog.x, 0.55, epsilon = 1e-12);
    }

    #[test]
    fn a_partial_heap_has_lost_its_front() {
        // Half the mass left: the back points only, so the CoG moves back, and the
        // mass is what is held.
        let l = heap().at(1500.0, 0.2);
        assert_relative_eq!(l.mass, 1500.0, epsilon = 1e-9);
        assert!(l.cog.x < 0.6 - 0.1, "{}", l.cog.x);
        assert_eq!(heap().at(0.0, 0.2).mass, 0.0);
    }
}
