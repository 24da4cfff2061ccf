//! Planar maths shared by every model: the scalar and vector aliases, rotations,
//! the 2-D cross product and angle helpers.
//!
//! Frames: x forward, z up; a 2-D vector stores (x, z). Angles are radians inside
//! the program and counter-clockwise positive (a positive angle lifts the front).

use nalgebra::Vector2;

/// The scalar type of every model.
pub type Real = f64;
/// A point or a vector in the side view, stored as (x, z).
pub type Vec2 = Vector2<Real>;

/// Builds a vector from its x and z components.
#[inline]
pub fn v2(x: Real, z: Real) -> Vec2 {
    Vec2::new(x, z)
}

/// Rotates `v` counter-clockwise by `angle` (rad).
#[inline]
pub fn rotate(v: Vec2, angle: Real) -> Vec2 {
    let (s, c) = angle.sin_cos();
    v2(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// The 2-D cross product a_x b_z - a_z b_x (the moment of force `b` at arm `a`).
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> Real {
    a.x * b.y - a.y * b.x
}

/// The direction angle of `v`, atan2(v_z, v_x), in (-pi, pi].
#[inline]
pub fn angle_of(v: Vec2) -> Real {
    v.y.atan2(v.x)
}

/// Wraps an angle (rad) into (-pi, pi].
pub fn wrap(angle: Real) -> Real {
    let two_pi = std::f64::consts::TAU;
    let mut a = angle % two_pi;
    if a <= -std::f64::consts::PI {
        a += two_pi;
    } else if a > std::f64::consts::PI {
        a -= two_pi;
    }
    a
}

/// Degrees to radians.
#[inline]
pub fn rad(deg: Real) -> Real {
    deg.to_radians()
}

/// Radians to degrees.
#[inline]
pub fn deg(rad: Real) -> Real {
    rad.to_degrees()
}

/// Intersection of the circle of radius `r1` about `c1` with the circle of radius
/// `r2` about `c2`, on the side chosen by `ccw`: the point X with
/// cross(c2 - c1, X - c1) > 0 when `ccw` is true, < 0 otherwise.
///
/// Returns `None` when the triangle cannot close (the cosine of the angle at `c1`
/// lies outside [-1, 1], i.e. the half chord's square is negative). Algebraic: the
/// chord's foot at `a` along c1 -> c2 (cosine law), the half chord normal to it.
pub fn circle_intersection(c1: Vec2, r1: Real, c2: Vec2, r2: Real, ccw: bool) -> Option<Vec2> {
    let base = c2 - c1;
    let d2 = base.norm_squared();
    if d2 == 0.0 {
        return None;
    }
    let d = d2.sqrt();
    let a = (r1 * r1 - r2 * r2 + d2) / (2.0 * d);
    let h2 = r1 * r1 - a * a;
    if h2.is_nan() || h2 < 0.0 {
        return None;
    }
    let u = base / d;
    let h = if ccw { h2.sqrt() } else { -h2.sqrt() };
    Some(c1 + u * a + v2(-u.y, u.x) * h)
}

/// A rotation as its (cos, sin): what turns one vector onto another without an
/// angle (the body frames of the forward kinematics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rot(pub Real, pub Real);

impl Rot {
    /// The rotation that turns `from` onto `to` (|from| = |to|).
    #[inline]
    pub fn between(from: Vec2, to: Vec2) -> Rot {
        let k = 1.0 / from.norm_squared();
        Rot(
            (from.x * to.x + from.y * to.y) * k,
            (from.x * to.y - from.y * to.x) * k,
        )
    }

    /// `v` turned by this rotation.
    #[inline]
    pub fn apply(self, v: Vec2) -> Vec2 {
        v2(self.0 * v.x - self.1 * v.y, self.1 * v.x + self.0 * v.y)
    }

    /// The angle (rad) in [-pi, pi].
    #[inline]
    pub fn angle(self) -> Real {
        self.1.atan2(self.0)
    }
}

/// Grid point `i` of `n` (n >= 2) on [0, `span`]: `span * i/(n-1)`, the fraction
/// formed first so that the last point is `span` exactly (a grid's end must not
/// fall one ulp outside a stroke).
#[inline]
pub fn grid_point(span: Real, i: usize, n: usize) -> Real {
    span * (i as Real / (n - 1) as Real)
}

/// n (1 - rho) / (1 + rho) for the lag-1 autocorrelation rho of the finite values
/// (n for rho <= 0), at least 1.
pub fn effective_samples(v: &[f64]) -> f64 {
    let x: Vec<f64> = v.iter().copied().filter(|v| v.is_finite()).collect();
    let n = x.len();
    if n < 3 {
        return n.max(1) as f64;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let var: f64 = x.iter().map(|v| (v - mean) * (v - mean)).sum();
    if var <= 0.0 {
        return n as f64;
    }
    let cov: f64 = x.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
    let rho = cov / var;
    if rho <= 0.0 {
        n as f64
    } else {
        (n as f64 * (1.0 - rho) / (1.0 + rho)).max(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rotation_by_a_quarter_turn_maps_x_to_z() {
        let r = rotate(v2(1.0, 0.0), std::f64::consts::FRAC_PI_2);
        assert_relative_eq!(r.x, 0.0, epsilon = 1e-15);
        assert_relative_eq!(r.y, 1.0, epsilon = 1e-15);
    }

    #[test]
    fn wrap_keeps_pi_and_maps_minus_pi_to_pi() {
        assert_relative_eq!(wrap(std::f64::consts::PI), std::f64::consts::PI);
        assert_relative_eq!(wrap(-std::f64::consts::PI), std::f64::consts::PI);
        assert_relative_eq!(
            wrap(3.0 * std::f64::consts::PI / 2.0),
            -std::f64::consts::FRAC_PI_2
        );
    }

    #[test]
    fn three_four_five_triangle_closes_on_the_chosen_side() {
        // Circle r=3 about the origin and r=4 about (5, 0): the 3-4-5 triangle,
        // apex at (9/5, +-12/5).
        let up = circle_intersection(v2(0.0, 0.0), 3.0, v2(5.0, 0.0), 4.0, true).unwrap();
        assert_relative_eq!(up.x, 1.8, epsilon = 1e-12);
        assert_relative_eq!(up.y, 2.4, epsilon = 1e-12);
        let down = circle_intersection(v2(0.0, 0.0), 3.0, v2(5.0, 0.0), 4.0, false).unwrap();
        assert_relative_eq!(down.y, -2.4, epsilon = 1e-12);
        assert!(circle_intersection(v2(0.0, 0.0), 1.0, v2(5.0, 0.0), 1.0, true).is_none());
    }

    #[test]
    fn a_grid_ends_exactly_on_its_span() {
        // 0.828 * 39 / 39 is 0.8280000000000001 in f64: one ulp past the lift stroke
        // of the reference machine, which made the analytical sweep's last row unreachable.
        let (span, last) = (0.828, 39.0);
        assert!(span * last / last > span);
        assert_eq!(grid_point(0.828, 39, 40), 0.828);
        assert_eq!(grid_point(0.828, 0, 40), 0.0);
        assert_relative_eq!(grid_point(0.828, 13, 40), 0.828 / 3.0, epsilon = 1e-15);
    }

    #[test]
    fn white_noise_keeps_its_samples_and_a_ramp_loses_them() {
        // Alternating values: rho < 0, so n stays n.
        let alt: Vec<f64> = (0..100)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert_eq!(effective_samples(&alt), 100.0);
        // A slow ramp is almost perfectly correlated: few effective samples.
        let ramp: Vec<f64> = (0..100).map(|i| i as f64).collect();
        assert!(effective_samples(&ramp) < 5.0);
    }
}
