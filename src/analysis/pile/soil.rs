//! The soil's forces on the bucket (docs/model.md §15): F1 penetration at the tip
//! (Bekker, and the empirical formula per unit K), F4 friction on the floor while
//! the material slides, F5 the passive earth pressure ahead of the bucket with
//! Coulomb's K_p. Magnitudes in N, depths in m, angles in rad.

use super::{Params, PassiveAngles, PileError};
use crate::math::{Real, deg};

impl Params {
    /// The tip's cross-section S = width x edge thickness (m^2).
    pub fn tip_area(&self) -> Real {
        self.width * self.edge_thickness
    }

    /// Bekker penetration force F1 = (k_c / b + k_phi) H^n S, b = half the edge thickness.
    pub fn f1_bekker(&self, h: Real) -> Real {
        if h <= 0.0 {
            return 0.0;
        }
        (self.k_c / (0.5 * self.edge_thickness) + self.k_phi) * h.powf(self.n) * self.tip_area()
    }

    /// Empirical penetration force per unit K: cos(kappa) rho H S g.
    pub fn f1_empirical_per_k(&self, h: Real, kappa: Real) -> Real {
        kappa.cos() * self.density * h * self.tip_area() * self.gravity
    }

    /// Passive force ahead of the bucket F5 = 0.5 K_p rho g H^2 width.
    pub fn f5(&self, h: Real) -> Real {
        0.5 * self.k_p * self.density * self.gravity * h * h * self.width
    }

    /// Floor friction while sliding F4 = mu F3 cos(zeta) + mu F5 cos(phi - zeta).
    pub fn f4(&self, f3: Real, f5: Real, zeta: Real) -> Real {
        self.bucket_friction * (f3 * zeta.cos() + f5 * (self.friction_angle - zeta).cos())
    }
}

/// The error with the parameter file named (K_p is computed before a file is known).
impl PileError {
    pub(super) fn in_file(self, file: &str) -> PileError {
        let f = file.to_string();
        match self {
            PileError::NegativeRadicand { at, .. } => PileError::NegativeRadicand { file: f, at },
            PileError::NoPassiveState { at, .. } => PileError::NoPassiveState { file: f, at },
            PileError::BackfillSlope { i_deg, phi_deg, .. } => PileError::BackfillSlope {
                file: f,
                i_deg,
                phi_deg,
            },
            other => other,
        }
    }
}

/// Coulomb's passive earth-pressure coefficient for a wall at `beta_w` to the
/// horizontal (pi/2 = vertical), wall friction `delta` and backfill slope `i`
/// (all rad), friction angle `phi`:
///
/// K_p = sin^2(beta_w - phi) / ( sin^2(beta_w) sin(beta_w + delta)
///        [1 - sqrt( sin(phi + delta) sin(phi + i) / (sin(beta_w + delta) sin(beta_w + i)) )]^2 )
///
/// With beta_w = 90 deg, delta = 0, i = 0 it is Rankine's tan^2(45 deg + phi/2).
/// Errors: `BackfillSlope` for i >= phi, `NegativeRadicand`, `NoPassiveState` (radicand >= 1).
pub fn coulomb_passive(phi: Real, delta: Real, beta_w: Real, i: Real) -> Result<Real, PileError> {
    if i >= phi {
        return Err(PileError::BackfillSlope {
            file: String::new(),
            i_deg: deg(i),
            phi_deg: deg(phi),
        });
    }
    let radicand =
        (phi + delta).sin() * (phi + i).sin() / ((beta_w + delta).sin() * (beta_w + i).sin());
    let at = PassiveAngles {
        radicand,
        phi_deg: deg(phi),
        delta_deg: deg(delta),
        beta_w_deg: deg(beta_w),
        i_deg: deg(i),
    };
    if !radicand.is_finite() || radicand < 0.0 {
        return Err(PileError::NegativeRadicand {
            file: String::new(),
            at,
        });
    }
    if radicand >= 1.0 {
        return Err(PileError::NoPassiveState {
            file: String::new(),
            at,
        });
    }
    let bracket = 1.0 - radicand.sqrt();
    let s = beta_w.sin();
    Ok((beta_w - phi).sin().powi(2) / (s * s * (beta_w + delta).sin() * bracket * bracket))
}
