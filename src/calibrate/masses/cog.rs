//! Each body's fitted mass and centre of gravity in metres (docs/model.md §12), from
//! the fitted masses and first moments: c = (m c) / m in the body's own frame (m, x
//! along the body's reference axis, z normal to it, as in the machine file's `cog`).
//! A body whose mass is held (the boom: only its first moments show in the cylinder
//! forces) divides by its nominal mass, which then carries no uncertainty.
//!
//! Uncertainty (first order, k = 1): for c = M / m with the fit's standard errors
//! s_M, s_m and correlation r, var c = (s_M / m)^2 + (M s_m / m^2)^2
//! - 2 r (s_M / m)(M s_m / m^2).

use serde::Serialize;

/// One body's mass and CoG, nominal and fitted (kg, m; `_u` = standard uncertainty).
#[derive(Debug, Clone, Serialize)]
pub struct CogOut {
    pub body: String,
    pub nominal_mass_kg: f64,
    pub mass_kg: f64,
    /// Absent when the mass was held at nominal.
    pub mass_u_kg: Option<f64>,
    pub nominal_cog_m: [f64; 2],
    pub cog_m: [f64; 2],
    pub cog_u_m: [f64; 2],
}

/// A fitted parameter by name: (value, std error, index into the correlations).
struct Fitted {
    value: f64,
    se: f64,
    idx: usize,
}

fn find(names: &[&str], values: &[(f64, f64)], name: &str) -> Option<Fitted> {
    let idx = names.iter().position(|n| *n == name)?;
    Some(Fitted {
        value: values[idx].0,
        se: values[idx].1,
        idx,
    })
}

/// The bodies with a fitted first moment. `names`, `values` ((fitted, std error))
/// and `corr` are the fit's parameters in order; `nominal(body)` gives a body's
/// nominal (mass kg, CoG m).
pub fn cogs(
    names: &[&str],
    values: &[(f64, f64)],
    corr: &[Vec<f64>],
    nominal: impl Fn(&str) -> Option<(f64, [f64; 2])>,
) -> Vec<CogOut> {
    let mut out = Vec::new();
    for body in ["boom", "bellcrank", "bucket"] {
        let mx = find(names, values, &format!("{body}.first_moment_x"));
        let mz = find(names, values, &format!("{body}.first_moment_z"));
        if mx.is_none() && mz.is_none() {
            continue;
        }
        let Some((m0, c0)) = nominal(body) else {
            continue;
        };
        let mass = find(names, values, &format!("{body}.mass"));
        let m = mass.as_ref().map_or(m0, |f| f.value);
        let mut cog = c0;
        let mut cog_u = [0.0; 2];
        for (k, moment) in [mx, mz].into_iter().enumerate() {
            let Some(mo) = moment else { continue };
            cog[k] = mo.value / m;
            let a = mo.se / m;
            let (b, r) = match &mass {
                Some(f) => (
                    mo.value * f.se / (m * m),
                    corr.get(mo.idx)
                        .and_then(|row| row.get(f.idx))
                        .copied()
                        .unwrap_or(0.0),
                ),
                None => (0.0, 0.0),
            };
            cog_u[k] = (a * a + b * b - 2.0 * r * a * b).max(0.0).sqrt();
        }
        out.push(CogOut {
            body: body.to_string(),
            nominal_mass_kg: m0,
            mass_kg: m,
            mass_u_kg: mass.map(|f| f.se),
            nominal_cog_m: c0,
            cog_m: cog,
            cog_u_m: cog_u,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cog_is_the_first_moment_over_the_mass_with_its_propagated_uncertainty() {
        // The demo's bucket fit: m = 1179.806 kg (se 0.823), M_x = 511.658 kg m (se
        // 0.969), correlation -0.177. c_x = 511.658 / 1179.806 = 0.433680 m;
        // a = 0.969 / 1179.806 = 8.213e-4, b = 511.658 * 0.823 / 1179.806^2 = 3.025e-4,
        // u = sqrt(a^2 + b^2 + 2 * 0.177 a b) = 9.24e-4 m.
        let names = ["bucket.mass", "bucket.first_moment_x"];
        let values = [(1179.806, 0.823), (511.658, 0.969)];
        let corr = vec![vec![1.0, -0.177], vec![-0.177, 1.0]];
        let c = cogs(&names, &values, &corr, |b| {
            (b == "bucket").then_some((1300.0, [0.5, 0.28]))
        });
        assert_eq!(c.len(), 1);
        assert!((c[0].cog_m[0] - 0.433680).abs() < 1e-6, "{:?}", c[0]);
        assert!((c[0].cog_u_m[0] - 9.24e-4).abs() < 1e-6, "{:?}", c[0]);
        // z not fitted: the nominal CoG, no uncertainty.
        assert_eq!((c[0].cog_m[1], c[0].cog_u_m[1]), (0.28, 0.0));
        assert_eq!(c[0].mass_u_kg, Some(0.823));
    }

    #[test]
    fn a_held_mass_divides_by_the_nominal_mass() {
        // The boom: M_z = 600 kg m (se 6) over the nominal 2000 kg: 0.3 +- 0.003 m.
        let c = cogs(
            &["boom.first_moment_z"],
            &[(600.0, 6.0)],
            &[vec![1.0]],
            |_| Some((2000.0, [1.0, 0.2])),
        );
        assert_eq!(c[0].mass_u_kg, None);
        assert!((c[0].cog_m[1] - 0.3).abs() < 1e-12);
        assert!((c[0].cog_u_m[1] - 0.003).abs() < 1e-12);
    }
}
