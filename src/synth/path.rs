//! A commanded path of two coordinates over time (the synthetic logs' (L1ex, L2ex),
//! m): holds and moves. Each move follows its path's speed profile: half-cosine
//! for the quasi-static campaign and loading logs, minimum-jerk (continuous
//! acceleration) for the dynamic campaigns, whose inertial forces follow it.

use crate::math::Real;

/// How a move goes from its start to its end, as a function of tau in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Profile {
    /// s(tau) = (1 - cos(pi tau)) / 2: zero speed at both ends.
    HalfCosine,
    /// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5: zero speed and acceleration at both ends.
    MinimumJerk,
}

impl Profile {
    /// The fraction done s and its time derivative ds/dt (1/s) at tau, for a move of
    /// `dur` seconds.
    fn at(self, tau: Real, dur: Real) -> (Real, Real) {
        use std::f64::consts::PI;
        match self {
            Profile::HalfCosine => (
                0.5 * (1.0 - (PI * tau).cos()),
                0.5 * PI * (PI * tau).sin() / dur,
            ),
            Profile::MinimumJerk => (
                tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau),
                30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / dur,
            ),
        }
    }
}

/// One move of both coordinates from `from` to `to` over `dur` seconds from `t0`.
#[derive(Debug, Clone, Copy)]
struct Move {
    t0: Real,
    dur: Real,
    from: [Real; 2],
    to: [Real; 2],
}

/// A commanded path: a start, then holds and moves in time order.
#[derive(Debug, Clone)]
pub struct Path {
    profile: Profile,
    start: [Real; 2],
    moves: Vec<Move>,
    /// The path's end time (s).
    pub now: Real,
    /// Where the path is at its end.
    pub at: [Real; 2],
}

impl Path {
    /// A path whose moves have the half-cosine profile.
    pub fn new(start: [Real; 2]) -> Path {
        Path::with_profile(start, Profile::HalfCosine)
    }
    /// A path whose moves have the minimum-jerk profile.
    pub fn minimum_jerk(start: [Real; 2]) -> Path {
        Path::with_profile(start, Profile::MinimumJerk)
    }
    fn with_profile(start: [Real; 2], profile: Profile) -> Path {
        Path {
            profile,
            start,
            moves: Vec::new(),
            now: 0.0,
            at: start,
        }
    }
    /// Stays where it is for `s` seconds.
    pub fn hold(&mut self, s: Real) {
        self.now += s;
    }
    /// Moves to `to` at mean speed `speed` (m/s) along the larger of the two changes.
    pub fn go(&mut self, to: [Real; 2], speed: Real) {
        let d = (to[0] - self.at[0]).abs().max((to[1] - self.at[1]).abs());
        if d > 0.0 {
            self.go_in(to, d / speed);
        }
    }
    /// Moves to `to` in `dur` seconds; returns the move's (start, end) time (s).
    pub fn go_in(&mut self, to: [Real; 2], dur: Real) -> (Real, Real) {
        self.moves.push(Move {
            t0: self.now,
            dur,
            from: self.at,
            to,
        });
        let t0 = self.now;
        self.now += dur;
        self.at = to;
        (t0, self.now)
    }
    /// The still periods (start, end) in s between the moves, up to the path's end.
    pub fn holds(&self) -> Vec<(Real, Real)> {
        let mut out = Vec::new();
        let mut from = 0.0;
        for mv in &self.moves {
            if mv.t0 > from {
                out.push((from, mv.t0));
            }
            from = mv.t0 + mv.dur;
        }
        if self.now > from {
            out.push((from, self.now));
        }
        out
    }
    /// Position and rate (per s) at time `t`.
    pub fn eval(&self, t: Real) -> ([Real; 2], [Real; 2]) {
        let mut pos = self.start;
        for mv in &self.moves {
            if t < mv.t0 {
                break;
            }
            if t < mv.t0 + mv.dur {
                let (s, ds) = self.profile.at((t - mv.t0) / mv.dur, mv.dur);
                let mut p = [0.0; 2];
                let mut v = [0.0; 2];
                for k in 0..2 {
                    let d = mv.to[k] - mv.from[k];
                    p[k] = mv.from[k] + d * s;
                    v[k] = d * ds;
                }
                return (p, v);
            }
            pos = mv.to;
        }
        (pos, [0.0, 0.0])
    }
}
