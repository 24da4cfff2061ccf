//! Pressure-sensor maps (docs/model.md §10): a sensor's output range (V or mA) normalised
//! onto its pressure range, with an optional zero reading at atmospheric pressure
//! that corrects the offset (gauge pressure 0 at the zero reading).
//!
//! The spec file (TOML, schema 1) gives a `[default]` sensor and per-role overrides:
//! ```toml
//! schema = 1
//! [default]
//! output = [0.5, 4.5]       # sensor output range, in output_unit
//! output_unit = "V"         # V, mV or mA
//! pressure = [0.0, 400.0]   # the pressures at the two ends, in pressure_unit
//! pressure_unit = "bar"
//! margin = 0.05             # outputs up to this fraction of the span beyond the range still count as valid
//! accuracy = { value = 0.25, unit = "%FS", distribution = "rectangular" }
//! [sensors.p_lift_piston]
//! zero_reading = 0.512      # output at atmospheric pressure (optional)
//! ```
//! A map is `p [bar] = offset_bar + gain_bar_per_unit * x`, x in the output unit.
//!
//! `accuracy` (optional): the sensor's accuracy, `value` in `unit` (a pressure unit,
//! or `%FS` of the pressure span) with its `distribution`: `rectangular` (value =
//! the +- limit, u = value / sqrt 3) or `normal` (value = one standard uncertainty,
//! k = 1). The calibration file keeps the standard uncertainty (`accuracy_u_bar`);
//! the payload budget carries it as a systematic term (docs/model.md §17).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::bail;
use serde::{Deserialize, Serialize};

use crate::math::Real;
use crate::units::{Quantity, Unit};

/// The bundled default spec (a copy of `calibrations/pressure-spec-default.toml`).
pub const DEFAULT_SPEC_TOML: &str = include_str!("../../calibrations/pressure-spec-default.toml");
/// How the bundled default spec is named in messages.
pub const DEFAULT_SPEC_PATH: &str = "calibrations/pressure-spec-default.toml (built in)";
/// The pressure roles, in output order.
pub const ROLES: [&str; 4] = ["p_lift_piston", "p_lift_rod", "p_tilt_piston", "p_tilt_rod"];

/// One sensor's entry as the spec file writes it (every key optional in overrides).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSensorSpec {
    pub output: Option<[Real; 2]>,
    pub output_unit: Option<String>,
    pub pressure: Option<[Real; 2]>,
    pub pressure_unit: Option<String>,
    pub margin: Option<Real>,
    pub zero_reading: Option<Real>,
    pub accuracy: Option<RawAccuracy>,
}

/// A sensor's accuracy as the spec writes it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAccuracy {
    pub value: Real,
    /// A pressure unit, or `%FS` (of the pressure span).
    pub unit: String,
    /// `rectangular` (value = +- limit) or `normal` (value = standard uncertainty).
    pub distribution: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    schema: u32,
    default: RawSensorSpec,
    #[serde(default)]
    sensors: BTreeMap<String, RawSensorSpec>,
}

/// A validated sensor spec.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSpec {
    pub output: [Real; 2],
    pub output_unit: Unit,
    /// Pressures at the two ends of the output range (Pa).
    pub pressure_pa: [Real; 2],
    pub margin: Real,
    /// Output at atmospheric pressure (output unit).
    pub zero_reading: Option<Real>,
    /// Standard uncertainty (Pa, k = 1) from the spec's `accuracy`.
    pub accuracy_u_pa: Option<Real>,
}

/// A spec file: one validated spec per pressure role.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureSpec {
    /// Where it came from (for messages and the calibration file).
    pub source: String,
    pub sensors: BTreeMap<String, SensorSpec>,
}

impl PressureSpec {
    /// The bundled default.
    pub fn bundled() -> PressureSpec {
        PressureSpec::from_toml(DEFAULT_SPEC_TOML, DEFAULT_SPEC_PATH)
            .expect("the bundled pressure spec is valid")
    }

    /// The spec file `path` names, else the bundled default.
    pub fn load_or_bundled(path: Option<&Path>) -> anyhow::Result<PressureSpec> {
        path.map_or_else(|| Ok(PressureSpec::bundled()), PressureSpec::load)
    }

    pub fn load(path: &Path) -> anyhow::Result<PressureSpec> {
        let text = crate::input::read_text(path, "the pressure spec")?;
        PressureSpec::from_toml(&text, &path.display().to_string())
    }

    /// Parses and validates a spec; `source` names it in errors.
    pub fn from_toml(text: &str, source: &str) -> anyhow::Result<PressureSpec> {
        let raw: RawSpec = crate::input::parse_toml(text, source)?;
        if raw.schema != 1 {
            bail!(
                "{source}: schema = {}: expected 1 (the only schema this version reads)",
                raw.schema
            );
        }
        for key in raw.sensors.keys() {
            if !ROLES.contains(&key.as_str()) {
                bail!(
                    "{source}: [sensors.{key}]: unknown pressure role (expected one of {})",
                    ROLES.join(", ")
                );
            }
        }
        let mut sensors = BTreeMap::new();
        for role in ROLES {
            let over = raw.sensors.get(role).cloned().unwrap_or_default();
            let table = if raw.sensors.contains_key(role) {
                format!("sensors.{role}")
            } else {
                "default".into()
            };
            sensors.insert(
                role.to_string(),
                resolve(&raw.default, &over, source, &table)?,
            );
        }
        Ok(PressureSpec {
            source: source.to_string(),
            sensors,
        })
    }
}

fn resolve(
    d: &RawSensorSpec,
    o: &RawSensorSpec,
    source: &str,
    table: &str,
) -> anyhow::Result<SensorSpec> {
    let missing =
        |k: &str| anyhow::anyhow!("{source}: [{table}]: missing `{k}` (and no default for it)");
    let output = o.output.or(d.output).ok_or_else(|| missing("output"))?;
    let ounit_s = o
        .output_unit
        .clone()
        .or(d.output_unit.clone())
        .ok_or_else(|| missing("output_unit"))?;
    let pressure = o
        .pressure
        .or(d.pressure)
        .ok_or_else(|| missing("pressure"))?;
    let punit_s = o
        .pressure_unit
        .clone()
        .or(d.pressure_unit.clone())
        .ok_or_else(|| missing("pressure_unit"))?;
    let margin = o.margin.or(d.margin).unwrap_or(0.0);
    // A zero reading belongs to one sensor: only a per-sensor table gives it.
    let zero_reading = o.zero_reading;
    if d.zero_reading.is_some() {
        bail!(
            "{source}: [default]: `zero_reading` belongs to one sensor; give it under [sensors.<role>]"
        );
    }
    let output_unit: Unit = ounit_s
        .parse()
        .map_err(|e| anyhow::anyhow!("{source}: [{table}] output_unit: {e}"))?;
    if !matches!(
        output_unit.quantity(),
        Quantity::Voltage | Quantity::Current
    ) {
        bail!(
            "{source}: [{table}] output_unit = \"{ounit_s}\": expected a voltage or current (V, mV, mA)"
        );
    }
    let punit: Unit = punit_s
        .parse()
        .map_err(|e| anyhow::anyhow!("{source}: [{table}] pressure_unit: {e}"))?;
    if punit.quantity() != Quantity::Pressure {
        bail!(
            "{source}: [{table}] pressure_unit = \"{punit_s}\": expected a pressure unit (bar, mbar, psi, MPa, kPa, Pa)"
        );
    }
    if !(output.iter().all(|v| v.is_finite()) && output[1] != output[0]) {
        bail!("{source}: [{table}] output = {output:?}: expected two different finite outputs");
    }
    if !(pressure.iter().all(|v| v.is_finite()) && pressure[1] != pressure[0]) {
        bail!(
            "{source}: [{table}] pressure = {pressure:?}: expected two different finite pressures"
        );
    }
    if !(margin.is_finite() && (0.0..=1.0).contains(&margin)) {
        bail!(
            "{source}: [{table}] margin = {margin}: expected a fraction of the output span in [0, 1]"
        );
    }
    if let Some(z) = zero_reading
        && !z.is_finite()
    {
        bail!("{source}: [{table}] zero_reading = {z}: expected a finite output");
    }
    let pressure_pa = [pressure[0] * punit.to_si(), pressure[1] * punit.to_si()];
    let accuracy_u_pa = match o.accuracy.as_ref().or(d.accuracy.as_ref()) {
        Some(a) => Some(accuracy_u(a, pressure_pa, source, table)?),
        None => None,
    };
    Ok(SensorSpec {
        output,
        output_unit,
        pressure_pa,
        margin,
        zero_reading,
        accuracy_u_pa,
    })
}

/// The standard uncertainty (Pa, k = 1) of an `accuracy` entry.
fn accuracy_u(a: &RawAccuracy, span: [Real; 2], source: &str, table: &str) -> anyhow::Result<Real> {
    if !(a.value.is_finite() && a.value >= 0.0) {
        bail!(
            "{source}: [{table}] accuracy.value = {}: expected a non-negative number",
            a.value
        );
    }
    let unit = a.unit.replace(' ', "");
    let limit = if unit.eq_ignore_ascii_case("%FS") {
        a.value / 100.0 * (span[1] - span[0]).abs()
    } else {
        let u: Unit = a
            .unit
            .parse()
            .map_err(|e| anyhow::anyhow!("{source}: [{table}] accuracy.unit: {e}"))?;
        if u.quantity() != Quantity::Pressure {
            bail!(
                "{source}: [{table}] accuracy.unit = \"{}\": expected %FS or a pressure unit (bar, psi, kPa, ...)",
                a.unit
            );
        }
        a.value * u.to_si()
    };
    match a.distribution.as_str() {
        "rectangular" => Ok(limit / 3f64.sqrt()),
        "normal" => Ok(limit),
        other => bail!(
            "{source}: [{table}] accuracy.distribution = \"{other}\": expected \"rectangular\" (value = +- limit) or \"normal\" (value = standard uncertainty)"
        ),
    }
}

/// A linear pressure map as the calibration file stores it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureMap {
    /// The sensor output's unit (V, mV, mA).
    pub input_unit: String,
    /// p \[bar\] = offset_bar + gain_bar_per_unit * x.
    pub gain_bar_per_unit: Real,
    pub offset_bar: Real,
    /// The spec's output range (input unit) and pressure range (bar).
    pub output_range: [Real; 2],
    pub pressure_range_bar: [Real; 2],
    /// Outputs within [valid_min, valid_max] (input unit) are valid: the output range
    /// widened by the spec's margin.
    pub valid_min: Real,
    pub valid_max: Real,
    /// The zero reading at atmospheric pressure, if one was given (input unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zero_reading: Option<Real>,
    /// How far the zero reading moved the map (bar; 0 without one).
    pub offset_correction_bar: Real,
    /// The sensor's standard uncertainty (bar, k = 1) from the spec's `accuracy`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accuracy_u_bar: Option<Real>,
}

impl PressureMap {
    /// Builds the map of one spec; a zero reading shifts it so that p(zero) = 0.
    pub fn from_spec(spec: &SensorSpec) -> PressureMap {
        let bar = Unit::Bar.to_si();
        let [o0, o1] = spec.output;
        let [p0, p1] = [spec.pressure_pa[0] / bar, spec.pressure_pa[1] / bar];
        let gain = (p1 - p0) / (o1 - o0);
        let nominal = p0 - gain * o0;
        let offset = match spec.zero_reading {
            Some(z) => -gain * z,
            None => nominal,
        };
        let span = (o1 - o0).abs();
        PressureMap {
            input_unit: spec.output_unit.label().to_string(),
            gain_bar_per_unit: gain,
            offset_bar: offset,
            output_range: spec.output,
            pressure_range_bar: [p0, p1],
            valid_min: o0.min(o1) - spec.margin * span,
            valid_max: o0.max(o1) + spec.margin * span,
            zero_reading: spec.zero_reading,
            offset_correction_bar: offset - nominal,
            accuracy_u_bar: spec.accuracy_u_pa.map(|u| u / bar),
        }
    }

    /// The pressure (Pa) at output `x` (input unit).
    pub fn pressure_pa(&self, x: Real) -> Real {
        (self.offset_bar + self.gain_bar_per_unit * x) * Unit::Bar.to_si()
    }

    /// A note when the zero reading lies far from where the spec puts atmospheric
    /// pressure (more than 5 % of the output span away).
    pub fn zero_warning(&self, role: &str) -> Option<String> {
        let z = self.zero_reading?;
        let span = (self.output_range[1] - self.output_range[0]).abs();
        let expected = -(self.offset_bar - self.offset_correction_bar) / self.gain_bar_per_unit;
        ((z - expected).abs() > 0.05 * span).then(|| {
            format!(
                "{role}: the zero reading {z} {u} lies {:.3} {u} from the spec's atmospheric output {expected:.3} {u} (offset correction {:.2} bar); check the sensor",
                (z - expected).abs(),
                self.offset_correction_bar,
                u = self.input_unit
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn half_a_volt_to_four_and_a_half_maps_onto_zero_to_400_bar() {
        // 0.5-4.5 V over 0-400 bar: 100 bar per volt; 2.5 V is mid-range, 200 bar.
        let spec = PressureSpec::bundled();
        let m = PressureMap::from_spec(&spec.sensors["p_lift_piston"]);
        assert_relative_eq!(m.gain_bar_per_unit, 100.0, epsilon = 1e-12);
        assert_relative_eq!(m.pressure_pa(2.5), 200e5, epsilon = 1e-6);
        assert_relative_eq!(m.pressure_pa(0.5), 0.0, epsilon = 1e-6);
    }

    #[test]
    fn a_zero_reading_shifts_the_offset_and_four_to_twenty_ma_works() {
        let text = "schema = 1\n[default]\noutput = [4.0, 20.0]\noutput_unit = \"mA\"\npressure = [0.0, 400.0]\npressure_unit = \"bar\"\n[sensors.p_tilt_rod]\nzero_reading = 4.08\n";
        let spec = PressureSpec::from_toml(text, "spec.toml").unwrap();
        let m = PressureMap::from_spec(&spec.sensors["p_tilt_rod"]);
        // 25 bar/mA; 4.08 mA reads 0 bar, so the offset moves by -0.08 * 25 = -2 bar.
        assert_relative_eq!(m.gain_bar_per_unit, 25.0, epsilon = 1e-12);
        assert_relative_eq!(m.pressure_pa(4.08), 0.0, epsilon = 1e-6);
        assert_relative_eq!(m.offset_correction_bar, -2.0, epsilon = 1e-9);
        assert!(m.zero_warning("p_tilt_rod").is_none());
        let other = PressureMap::from_spec(&spec.sensors["p_lift_rod"]);
        assert_eq!(other.offset_correction_bar, 0.0);
    }

    #[test]
    fn bad_specs_name_the_table_and_key() {
        let e = PressureSpec::from_toml("schema = 1\n[default]\noutput = [0.5, 4.5]\noutput_unit = \"bar\"\npressure = [0.0, 400.0]\npressure_unit = \"bar\"\n", "s.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.toml") && e.contains("output_unit"), "{e}");
        let e = PressureSpec::from_toml("schema = 1\n[default]\noutput = [0.5, 4.5]\noutput_unit = \"V\"\npressure = [0.0, 400.0]\npressure_unit = \"bar\"\n[sensors.p_lift_pistn]\n", "s.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p_lift_pistn"), "{e}");
    }
}
