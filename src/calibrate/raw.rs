//! A sensor curve as a polynomial in the raw output itself (V or mA), for a DAQ's
//! scaling: the fit is `angle = sum_k c_k u^k` with `u = (x - centre) / scale`
//! (docs/model.md §10), which expands binomially into `angle = sum_j d_j x^j` with
//! `d_j = sum_{k >= j} c_k scale^-k C(k, j) (-centre)^(k - j)` (deg / unit^j).

use super::file::AngleCalibration;

impl AngleCalibration {
    /// The coefficients d_j of `angle [deg] = sum_j d_j x^j`, x the output in
    /// `input_unit` (same degree as the fit).
    pub fn raw_coefficients_deg(&self) -> Vec<f64> {
        let n = self.coefficients_deg.len();
        let mut d = vec![0.0; n];
        for (k, c) in self.coefficients_deg.iter().enumerate() {
            let ck = c / self.scale.powi(k as i32);
            let mut binom = 1.0; // C(k, j), j from 0
            for (j, dj) in d.iter_mut().enumerate().take(k + 1) {
                *dj += ck * binom * (-self.centre).powi((k - j) as i32);
                binom = binom * (k - j) as f64 / (j + 1) as f64;
            }
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_raw_polynomial_gives_the_same_angle() {
        // A cubic on u = (x - 2.615269) / 0.7861313 (the demo's boom sensor's
        // normalisation), evaluated both ways at outputs over 0.5..4.5 V.
        let cal: AngleCalibration = toml::from_str(
            r#"angle = "boom"
input_unit = "V"
degree = 3
degree_chosen_by = "given"
centre = 2.615269
scale = 0.7861313
coefficients_deg = [4.1, 21.7, -0.83, 0.052]
covariance_deg2 = []
valid_min = 0.5
valid_max = 4.5
tolerance = 0.01
poses = 0
samples = 0
r_squared = 1.0
residual_std_deg = 0.0
rms_residual_deg = 0.0
max_residual_deg = 0.0
loo_rms_deg = []
tape_angle_rms_deg = 0.0
output_noise = 0.0
points = []
"#,
        )
        .unwrap();
        let d = cal.raw_coefficients_deg();
        assert_eq!(d.len(), 4);
        for x in [0.5, 1.3, 2.615269, 3.7, 4.5] {
            let u: f64 = (x - cal.centre) / cal.scale;
            let fit: f64 = cal
                .coefficients_deg
                .iter()
                .enumerate()
                .map(|(k, c)| c * u.powi(k as i32))
                .sum();
            let raw: f64 = d
                .iter()
                .enumerate()
                .map(|(j, c)| c * x.powi(j as i32))
                .sum();
            assert!((fit - raw).abs() < 1e-10, "x = {x}: {fit} vs {raw}");
        }
        // Degree 1 by hand: c0 + c1 (x - a) / b = (c0 - c1 a / b) + (c1 / b) x.
        let mut lin = cal.clone();
        lin.coefficients_deg = vec![2.0, 4.0];
        let d = lin.raw_coefficients_deg();
        assert!((d[1] - 4.0 / 0.7861313).abs() < 1e-12);
        assert!((d[0] - (2.0 - 4.0 * 2.615269 / 0.7861313)).abs() < 1e-12);
    }
}
