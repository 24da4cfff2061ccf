//! Positions of the numerical model: Newton iteration on the three loop-closure
//! equations of the mechanism, in joint coordinates (body rotations and cylinder
//! axis directions, rad, chassis frame).
//!
//! Each loop has the form `p1 + len u(y) = p0 + R(x) s`: a point `s` of a body that
//! turns by `x` about `p0` meets the far end of a member of length `len` that turns
//! by `y` about `p1`. The loops are solved in their dependency order (lift loop
//! O-A-B, tilt loop C-E-D with E from the boom, link loop H-F-G with F from the
//! bellcrank and H from the boom), each a 2 x 2 Newton iteration. Nothing here
//! solves a triangle in closed form; the triangle inequality is only used to say
//! *why* a loop cannot close, and the assembly branch is checked after convergence.

use crate::machine::Machine;
use crate::math::{Real, Vec2, angle_of, cross, rotate, v2};

/// Largest Newton step (rad) in either unknown: keeps the iteration on the branch it starts on.
const MAX_STEP: Real = 0.5;
/// Iteration limit per loop.
pub const MAX_ITERATIONS: usize = 60;
/// Converged when the loop-closure residual is below this many metres per metre of loop size.
const TOLERANCE: Real = 1e-13;

/// The joint coordinates of a solved mechanism (rad, chassis frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Angles {
    /// Boom frame rotation about O.
    pub boom: Real,
    /// Bellcrank frame rotation about E.
    pub bellcrank: Real,
    /// Bucket frame rotation about H (0 = flat).
    pub bucket: Real,
    /// Direction of the link F -> G.
    pub link: Real,
    /// Direction of the lift cylinder axis A -> B.
    pub lift_axis: Real,
    /// Direction of the tilt cylinder axis C -> D.
    pub tilt_axis: Real,
}

/// Where a Newton iteration starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// The machine file's drawing orientation: boom frame on the chassis axes,
    /// bellcrank frame parallel to the boom frame, bucket frame flat; the link and
    /// the cylinder axes point from their first pin to their second in that configuration.
    Nominal,
    /// A previous solution (a neighbouring pose).
    From(Angles),
}

/// One of the three loops, named by its triangle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loop {
    Lift,
    Tilt,
    Link,
}

impl Loop {
    /// The triangle the loop closes, as docs/model.md §4 names it.
    pub fn triangle(self) -> &'static str {
        match self {
            Loop::Lift => "O-A-B",
            Loop::Tilt => "C-E-D",
            Loop::Link => "H-F-G",
        }
    }
    fn what(self) -> &'static str {
        match self {
            Loop::Lift => "lift loop",
            Loop::Tilt => "tilt loop",
            Loop::Link => "link loop",
        }
    }
}

/// Why the positions could not be found.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// The loop cannot close for any rotation (triangle inequality fails).
    Open(Loop),
    /// Newton stopped without meeting the tolerance.
    NoConvergence {
        lp: Loop,
        residual: Real,
        iterations: usize,
    },
    /// Converged, but on the other assembly branch: the cross product has the wrong sign (m^2).
    WrongBranch {
        lp: Loop,
        expression: &'static str,
        value: Real,
        positive: bool,
    },
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Open(lp) => write!(f, "the {} {} cannot close", lp.what(), lp.triangle()),
            Failure::NoConvergence {
                lp,
                residual,
                iterations,
            } => write!(
                f,
                "Newton iteration did not converge on the {} {}: loop-closure residual {residual:.3e} m after {iterations} iterations",
                lp.what(),
                lp.triangle()
            ),
            Failure::WrongBranch {
                lp,
                expression,
                value,
                positive,
            } => write!(
                f,
                "Newton iteration converged to the wrong assembly branch of the {} {}: {expression} = {value:.4e} m^2, expected {}",
                lp.what(),
                lp.triangle(),
                if *positive { "> 0" } else { "< 0" }
            ),
        }
    }
}

/// The solved positions: joint coordinates plus the Newton iterations they took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solved {
    pub angles: Angles,
    /// Newton iterations over all three loops.
    pub iterations: usize,
}

/// `d/dx R(x) s` = the quarter-turn of R(x) s.
#[inline]
fn perp(v: Vec2) -> Vec2 {
    v2(-v.y, v.x)
}

#[inline]
fn unit(a: Real) -> Vec2 {
    let (s, c) = a.sin_cos();
    v2(c, s)
}

/// Closes `p1 + len u(y) = p0 + R(x) s` by Newton from (x, y). Returns (x, y, iterations).
fn close(
    lp: Loop,
    p0: Vec2,
    s: Vec2,
    p1: Vec2,
    len: Real,
    start: (Real, Real),
) -> Result<(Real, Real, usize), Failure> {
    let d = (p1 - p0).norm();
    let r = s.norm();
    if !(d <= r + len && r <= d + len && len <= d + r) {
        return Err(Failure::Open(lp));
    }
    let tol = TOLERANCE * (d + r + len);
    let (mut x, mut y) = start;
    let mut res = Real::INFINITY;
    let mut polished = false;
    for it in 0..=MAX_ITERATIONS {
        let rs = rotate(s, x);
        let uy = unit(y);
        let f = p1 + uy * len - p0 - rs;
        res = f.norm();
        // Within tolerance: one more (quadratically convergent) step takes the
        // residual to round-off, then stop.
        if res <= tol && (polished || res == 0.0 || it == MAX_ITERATIONS) {
            return Ok((x, y, it));
        }
        polished |= res <= tol;
        if it == MAX_ITERATIONS {
            break;
        }
        // J = [ -perp(R s) | len perp(u) ]; solve J (dx, dy) = -f.
        let jx = -perp(rs);
        let jy = perp(uy) * len;
        let det = cross(jx, jy);
        if det == 0.0 || !det.is_finite() {
            break;
        }
        let mut dx = -cross(f, jy) / det;
        let mut dy = -cross(jx, f) / det;
        let big = dx.abs().max(dy.abs());
        if big > MAX_STEP {
            dx *= MAX_STEP / big;
            dy *= MAX_STEP / big;
        }
        x += dx;
        y += dy;
    }
    Err(Failure::NoConvergence {
        lp,
        residual: res,
        iterations: MAX_ITERATIONS,
    })
}

fn branch(lp: Loop, expression: &'static str, value: Real, positive: bool) -> Result<(), Failure> {
    if (value > 0.0) == positive && value != 0.0 {
        Ok(())
    } else {
        Err(Failure::WrongBranch {
            lp,
            expression,
            value,
            positive,
        })
    }
}

/// Solves the lift loop for the lift length `l1` (m): (boom rotation, lift axis, iterations).
pub fn solve_lift(m: &Machine, l1: Real, start: Start) -> Result<(Real, Real, usize), Failure> {
    let st = match start {
        Start::Nominal => (0.0, angle_of(m.o + m.boom_b - m.a)),
        Start::From(a) => (a.boom, a.lift_axis),
    };
    let (boom, axis, it) = close(Loop::Lift, m.o, m.boom_b, m.a, l1, st)?;
    let b = m.o + rotate(m.boom_b, boom);
    branch(
        Loop::Lift,
        "cross(A-O, B-O)",
        cross(m.a - m.o, b - m.o),
        true,
    )?;
    Ok((boom, axis, it))
}

/// Solves the tilt and link loops for a solved boom rotation and the tilt length `l2` (m).
pub fn solve_linkage(
    m: &Machine,
    boom: Real,
    l2: Real,
    start: Start,
) -> Result<(Real, Real, Real, Real, usize), Failure> {
    let e = m.o + rotate(m.boom_e, boom);
    let h = m.o + rotate(m.boom_h, boom);
    let st = match start {
        Start::Nominal => (boom, angle_of(e + rotate(m.bc_d, boom) - m.c)),
        Start::From(a) => (a.bellcrank, a.tilt_axis),
    };
    let (bellcrank, tilt_axis, it2) = close(Loop::Tilt, e, m.bc_d, m.c, l2, st)?;
    let d = e + rotate(m.bc_d, bellcrank);
    branch(Loop::Tilt, "cross(C-E, D-E)", cross(m.c - e, d - e), false)?;
    let f = e + rotate(m.bc_f, bellcrank);
    let st = match start {
        Start::Nominal => (0.0, angle_of(h + m.bkt_g - f)),
        Start::From(a) => (a.bucket, a.link),
    };
    let (bucket, link, it3) = close(Loop::Link, h, m.bkt_g, f, m.link_length, st)?;
    let g = h + rotate(m.bkt_g, bucket);
    branch(Loop::Link, "cross(F-H, G-H)", cross(f - h, g - h), false)?;
    Ok((bellcrank, tilt_axis, bucket, link, it2 + it3))
}

/// Solves all three loops for the cylinder lengths `l1`, `l2` (m).
pub fn solve(m: &Machine, l1: Real, l2: Real, start: Start) -> Result<Solved, Failure> {
    let (boom, lift_axis, it1) = solve_lift(m, l1, start)?;
    let (bellcrank, tilt_axis, bucket, link, it23) = solve_linkage(m, boom, l2, start)?;
    Ok(Solved {
        angles: Angles {
            boom,
            bellcrank,
            bucket,
            link,
            lift_axis,
            tilt_axis,
        },
        iterations: it1 + it23,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference machine solved at (0.3, 0.3) m from the nominal start.
    fn good(m: &Machine) -> Solved {
        solve(m, m.lift.length(0.3), m.tilt.length(0.3), Start::Nominal).unwrap()
    }

    #[test]
    fn a_start_on_the_mirror_branch_is_refused_by_the_branch_check() {
        // Start exactly on the other solution of the link loop (G mirrored across the
        // line H-F): Newton stays there, and the branch check must say so.
        let m = Machine::reference();
        let q = good(&m).angles;
        let h = m.o + rotate(m.boom_h, q.boom);
        let f = m.o + rotate(m.boom_e, q.boom) + rotate(m.bc_f, q.bellcrank);
        let g = h + rotate(m.bkt_g, q.bucket);
        let u = (f - h).normalize();
        let mirrored = h + u * 2.0 * u.dot(&(g - h)) - (g - h);
        let mut start = q;
        start.bucket = angle_of(mirrored - h) - angle_of(m.bkt_g);
        start.link = angle_of(mirrored - f);
        let err = solve(
            &m,
            m.lift.length(0.3),
            m.tilt.length(0.3),
            Start::From(start),
        )
        .unwrap_err();
        assert!(
            matches!(err, Failure::WrongBranch { lp: Loop::Link, .. }),
            "{err:?}"
        );
        assert!(
            err.to_string()
                .contains("wrong assembly branch of the link loop H-F-G: cross(F-H, G-H) = "),
            "{err}"
        );
    }

    #[test]
    fn a_hopeless_start_reports_the_loop_and_its_residual() {
        // Bucket and link turned 2.8 rad the wrong ways: the damped iteration wanders
        // and stops at the limit; the message names the loop and the residual.
        let m = Machine::reference();
        let mut start = good(&m).angles;
        start.bucket += 2.8;
        start.link -= 2.8;
        let err = solve(
            &m,
            m.lift.length(0.3),
            m.tilt.length(0.3),
            Start::From(start),
        )
        .unwrap_err();
        let Failure::NoConvergence {
            lp,
            residual,
            iterations,
        } = err
        else {
            panic!("{err:?}")
        };
        assert_eq!((lp, iterations), (Loop::Link, MAX_ITERATIONS));
        assert!(residual > 1e-6);
        let msg = err.to_string();
        assert!(
            msg.starts_with(
                "Newton iteration did not converge on the link loop H-F-G: loop-closure residual "
            ),
            "{msg}"
        );
        assert!(msg.ends_with(" m after 60 iterations"), "{msg}");
    }

    #[test]
    fn a_loop_that_cannot_close_is_named_before_iterating() {
        let m = Machine::reference();
        let err = solve(&m, 10.0, m.tilt.length(0.3), Start::Nominal).unwrap_err();
        assert_eq!(err, Failure::Open(Loop::Lift));
    }
}
