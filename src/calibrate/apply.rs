//! Applying a calibration to a log: sensor outputs become angles (rad) and
//! pressures (Pa), then the cylinder extensions follow by inverse kinematics
//! (docs/model.md §5). Every command that reads a log goes through [`load_calibrated`]
//! (or [`calibrate_frame`] for a frame already in memory).
//!
//! - Angles: a channel already in deg/rad is taken as it is; one in V/mV/mA goes
//!   through the calibration's fit. Outputs outside the calibrated range (widened by
//!   the fit's tolerance) are flagged (count, first sample) and set to NaN unless
//!   extrapolation is allowed.
//! - Pressures: a channel in a pressure unit is taken as it is; one in V/mA goes
//!   through the calibration's linear map, with the same range rule.
//! - Extensions: taken from the log when it maps `l1ex`/`l2ex` in a length unit,
//!   else by inverse kinematics from the angles. A log with extensions but no angle
//!   channels gets its angles by forward kinematics.
//! - The calibration is `--calibration` or `calibration.toml` beside the log (the
//!   notes say which); a machine whose geometry hash differs from the calibration's
//!   gives a warning.

use std::path::{Path, PathBuf};

use anyhow::bail;

use super::file::{Calibration, geometry_hash};
use super::sensors::AngleSensor;
use crate::console::Note;
use crate::log::{Column, Frame, ReadOptions, Role};
use crate::machine::Machine;
use crate::math::{Real, rad};
use crate::units::{Quantity, Unit};

mod pose;

use pose::pose_channels;

/// The file a log's calibration is looked for beside it.
pub const BESIDE_LOG: &str = "calibration.toml";

/// How to apply a calibration.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ApplyOptions {
    /// Keep (extrapolate) outputs outside the calibrated range instead of NaN.
    pub allow_extrapolation: bool,
    /// How to read the log (sheet/group, CSV options).
    pub read: ReadOptions,
}

/// Samples of one channel outside its calibrated range.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RangeFlag {
    pub role: Role,
    pub count: usize,
    /// First such sample, counted from 0.
    pub first_sample: usize,
    /// Its output (input unit) and the valid range (input unit).
    pub first_value: Real,
    pub valid_min: Real,
    pub valid_max: Real,
    pub unit: String,
    /// Whether those samples were extrapolated (kept) rather than set to NaN.
    pub extrapolated: bool,
}

impl RangeFlag {
    /// A one-line note for stderr.
    pub fn note(&self, source: &str, time: &[Real]) -> Note {
        let t = time.get(self.first_sample).copied().unwrap_or(Real::NAN);
        Note::warning(format!(
            "{source}: {} of {} {} samples outside the calibrated range [{}, {}] {}, first at sample {} (t = {t:.3} s, {} {}): {}",
            self.count,
            time.len(),
            self.role,
            fmt_num(self.valid_min),
            fmt_num(self.valid_max),
            self.unit,
            self.first_sample + 1,
            fmt_num(self.first_value),
            self.unit,
            if self.extrapolated {
                "extrapolated (--allow-extrapolation)"
            } else {
                "set to blank (pass --allow-extrapolation to keep them)"
            }
        ))
    }
}

fn fmt_num(v: Real) -> String {
    format!("{}", (v * 1e6).round() / 1e6)
}

/// A log in physical units: per sample time, pose and pressures.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibrated {
    /// The log file.
    pub source: String,
    pub start_time: Option<String>,
    /// Seconds since the first sample.
    pub time: Vec<Real>,
    /// Boom angle theta_boom (rad).
    pub boom_angle: Vec<Real>,
    /// Bellcrank angle relative to the boom (rad).
    pub bellcrank_angle: Vec<Real>,
    /// Cylinder extensions (m).
    pub l1ex: Vec<Real>,
    pub l2ex: Vec<Real>,
    /// Pressures (Pa); None where the log has no such channel.
    pub p_lift_piston: Option<Vec<Real>>,
    pub p_lift_rod: Option<Vec<Real>>,
    pub p_tilt_piston: Option<Vec<Real>>,
    pub p_tilt_rod: Option<Vec<Real>>,
    /// Whether l1ex/l2ex came from the log (true) or from inverse kinematics (false).
    pub extensions_from_log: bool,
    /// The calibration applied, if one was needed.
    pub calibration: Option<PathBuf>,
    /// Channels with samples outside their calibrated range.
    pub flags: Vec<RangeFlag>,
    /// The mapped log as read (SI), for extra channels.
    pub frame: Frame,
}

impl Calibrated {
    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The calibrated log as a frame (SI values): `boom_angle`, `bellcrank_angle`
    /// (rad, shown in deg), `l1ex`, `l2ex` (m), the pressures (Pa, shown in bar) and the
    /// log's extra channels; for writers that take a frame (convert).
    pub fn to_frame(&self) -> Frame {
        let mut columns = std::collections::BTreeMap::new();
        let name = |r: &Role, fallback: &str| {
            self.frame
                .get(r)
                .map(|c| c.column.clone())
                .unwrap_or_else(|| fallback.to_string())
        };
        let mut put = |r: Role, values: &[Real], unit: Unit, fallback: &str| {
            let column = name(&r, fallback);
            columns.insert(
                r,
                Column {
                    values: values.to_vec(),
                    unit,
                    column,
                },
            );
        };
        put(
            Role::BoomAngle,
            &self.boom_angle,
            Unit::Deg,
            "boom angle (calibrated)",
        );
        put(
            Role::BellcrankAngle,
            &self.bellcrank_angle,
            Unit::Deg,
            "bellcrank angle (calibrated)",
        );
        let ik = if self.extensions_from_log {
            "l1ex"
        } else {
            "l1ex (inverse kinematics)"
        };
        put(Role::L1ex, &self.l1ex, Unit::M, ik);
        let ik = if self.extensions_from_log {
            "l2ex"
        } else {
            "l2ex (inverse kinematics)"
        };
        put(Role::L2ex, &self.l2ex, Unit::M, ik);
        for (r, v) in [
            (Role::PLiftPiston, &self.p_lift_piston),
            (Role::PLiftRod, &self.p_lift_rod),
            (Role::PTiltPiston, &self.p_tilt_piston),
            (Role::PTiltRod, &self.p_tilt_rod),
        ] {
            if let Some(v) = v {
                let fallback = r.as_str().to_string();
                put(r, v, Unit::Bar, &fallback);
            }
        }
        for (r, c) in &self.frame.columns {
            if matches!(r, Role::Extra(_)) {
                columns.insert(r.clone(), c.clone());
            }
        }
        Frame {
            source: self.source.clone(),
            time: self.time.clone(),
            start_time: self.start_time.clone(),
            columns,
            labels: self.frame.labels.clone(),
            map_used: self.frame.map_used.clone(),
            synthetic: self.frame.synthetic,
        }
    }

    /// The four pressures (Pa) in the order lift piston, lift rod, tilt piston, tilt
    /// rod; an error names the missing ones.
    pub fn pressures(&self) -> anyhow::Result<[&[Real]; 4]> {
        let all = [
            ("p_lift_piston", &self.p_lift_piston),
            ("p_lift_rod", &self.p_lift_rod),
            ("p_tilt_piston", &self.p_tilt_piston),
            ("p_tilt_rod", &self.p_tilt_rod),
        ];
        let missing: Vec<&str> = all
            .iter()
            .filter(|(_, v)| v.is_none())
            .map(|(n, _)| *n)
            .collect();
        if !missing.is_empty() {
            bail!(
                "{}: no channel for {} (map: {}); this command needs all four pressures",
                self.source,
                missing.join(", "),
                self.frame.map_used
            );
        }
        // A pressure blank in every sample leaves nothing to estimate (issue 18).
        if let Some((n, _)) = all
            .iter()
            .find(|(_, v)| v.as_ref().is_some_and(|v| v.iter().all(|x| x.is_nan())))
        {
            bail!(
                "{}: {n} is blank in every sample (an empty or non-numeric column, or every reading outside the calibrated range; map: {})",
                self.source,
                self.frame.map_used
            );
        }
        Ok(all.map(|(_, v)| v.as_deref().unwrap_or_default()))
    }
}

/// Reads a log through its channel map and applies its calibration (see the module
/// doc). `calibration` None: `calibration.toml` beside the log, if there is one.
/// Returns the notes for stderr (map used, calibration used, warnings, range flags).
pub fn load_calibrated(
    log: &Path,
    map: Option<&Path>,
    calibration: Option<&Path>,
    machine: &Machine,
    opts: &ApplyOptions,
) -> anyhow::Result<(Calibrated, Vec<Note>)> {
    let (frame, mut notes) = crate::log::load_frame(log, map, &opts.read)?;
    let (out, more) = calibrate_loaded(frame, log, calibration, machine, opts)?;
    notes.extend(more);
    Ok((out, notes))
}

/// The calibration that applies to a log: `given`, else `calibration.toml` beside
/// the log if there is one.
pub fn find_calibration(log: &Path, given: Option<&Path>) -> Option<PathBuf> {
    match given {
        Some(p) => Some(p.to_path_buf()),
        None => {
            let beside = log.parent().unwrap_or(Path::new("")).join(BESIDE_LOG);
            beside.is_file().then_some(beside)
        }
    }
}

/// [`load_calibrated`] for a log already read through its map (`log` is its path,
/// where `calibration.toml` is looked for).
pub fn calibrate_loaded(
    frame: Frame,
    log: &Path,
    calibration: Option<&Path>,
    machine: &Machine,
    opts: &ApplyOptions,
) -> anyhow::Result<(Calibrated, Vec<Note>)> {
    let mut notes = Vec::new();
    let cal_path = find_calibration(log, calibration);
    let needs = needs_calibration(&frame);
    let cal = match (&cal_path, needs.is_empty()) {
        (Some(p), false) => {
            let c = Calibration::load(p)?;
            notes.push(Note::info(if calibration.is_some() {
                format!("using the calibration {}", p.display())
            } else {
                format!(
                    "using the calibration {} (found beside the log; --calibration overrides)",
                    p.display()
                )
            }));
            Some((c, p.clone()))
        }
        (Some(p), true) => {
            if calibration.is_some() {
                notes.push(Note::info(format!(
                    "the calibration {} is not needed: {} maps angles and pressures in physical units",
                    p.display(),
                    frame.source
                )));
            }
            None
        }
        (None, _) => None,
    };
    let (out, more) = calibrate_frame(
        frame,
        cal.as_ref().map(|(c, p)| (c, p.as_path())),
        machine,
        opts,
    )?;
    notes.extend(more);
    Ok((out, notes))
}

/// The roles of a frame that are sensor outputs (V, A) and so need a calibration:
/// the angle and pressure sensors (every fixed role but time and the hand-measured
/// extensions), in [`Role::FIXED`] order.
pub fn needs_calibration(frame: &Frame) -> Vec<Role> {
    Role::FIXED
        .into_iter()
        .filter(|r| !matches!(r, Role::Time | Role::L1ex | Role::L2ex))
        .filter(|r| frame.get(r).is_some_and(|c| is_output(c.unit)))
        .collect()
}

fn is_output(u: Unit) -> bool {
    matches!(u.quantity(), Quantity::Voltage | Quantity::Current)
}

/// Applies `cal` (with the path it came from, for messages) to a mapped log.
pub fn calibrate_frame(
    frame: Frame,
    cal: Option<(&Calibration, &Path)>,
    machine: &Machine,
    opts: &ApplyOptions,
) -> anyhow::Result<(Calibrated, Vec<Note>)> {
    let mut notes = check_calibration(&frame, cal, machine)?;
    let src = frame.source.clone();
    let mut flags = Vec::new();
    let mut angles: [Option<Vec<Real>>; 2] = [None, None];
    for (k, sensor) in AngleSensor::ALL.into_iter().enumerate() {
        angles[k] = angle_channel(&frame, sensor, cal, opts, &mut flags)?;
    }
    let [boom, bellcrank] = angles;
    let pose = pose_channels(&frame, machine, boom, bellcrank, &mut notes)?;
    let mut pressures: [Option<Vec<Real>>; 4] = [None, None, None, None];
    let roles = [
        Role::PLiftPiston,
        Role::PLiftRod,
        Role::PTiltPiston,
        Role::PTiltRod,
    ];
    for (k, role) in roles.iter().enumerate() {
        pressures[k] = pressure_channel(&frame, role, cal, opts, &mut flags)?;
    }
    for f in &flags {
        notes.push(f.note(&src, &frame.time));
    }
    let [p_lift_piston, p_lift_rod, p_tilt_piston, p_tilt_rod] = pressures;
    Ok((
        Calibrated {
            source: src,
            start_time: frame.start_time.clone(),
            time: frame.time.clone(),
            boom_angle: pose.boom,
            bellcrank_angle: pose.bellcrank,
            l1ex: pose.l1ex,
            l2ex: pose.l2ex,
            p_lift_piston,
            p_lift_rod,
            p_tilt_piston,
            p_tilt_rod,
            extensions_from_log: pose.extensions_from_log,
            calibration: cal.map(|(_, p)| p.to_path_buf()),
            flags,
            frame,
        },
        notes,
    ))
}

/// Refuses sensor outputs without a calibration; warns when the calibration was
/// fitted for another machine's geometry.
fn check_calibration(
    frame: &Frame,
    cal: Option<(&Calibration, &Path)>,
    machine: &Machine,
) -> anyhow::Result<Vec<Note>> {
    let mut notes = Vec::new();
    let needs = needs_calibration(frame);
    let src = &frame.source;
    if !needs.is_empty() && cal.is_none() {
        let list: Vec<String> = needs
            .iter()
            .map(|r| {
                format!(
                    "{r} ({})",
                    frame.get(r).map(|c| c.unit.label()).unwrap_or("?")
                )
            })
            .collect();
        bail!(
            "{src}: {} {} sensor outputs and need a calibration: pass --calibration FILE or put {BESIDE_LOG} beside the log (make one with `loadercal fit-sensors`)",
            list.join(", "),
            if list.len() == 1 { "is a" } else { "are" }
        );
    }
    if let Some((c, p)) = cal {
        let hash = geometry_hash(machine);
        if c.machine.geometry_sha256 != hash {
            notes.push(Note::warning(format!(
                "the calibration {} was fitted for the machine \"{}\" (geometry {}), not for \"{}\" (geometry {}): its angles may not match this machine's kinematics",
                p.display(),
                c.machine.name,
                &c.machine.geometry_sha256[..c.machine.geometry_sha256.len().min(12)],
                machine.name,
                &hash[..12]
            )));
        }
    }
    Ok(notes)
}

/// One angle sensor's channel in rad: as logged when it is an angle, else through
/// its fitted curve (outside the valid range: flagged, and blank unless
/// extrapolation is allowed); `None` when the log has no such channel.
fn angle_channel(
    frame: &Frame,
    sensor: AngleSensor,
    cal: Option<(&Calibration, &Path)>,
    opts: &ApplyOptions,
    flags: &mut Vec<RangeFlag>,
) -> anyhow::Result<Option<Vec<Real>>> {
    let src = &frame.source;
    let role = role_of(sensor);
    let Some(col) = frame.get(&role) else {
        return Ok(None);
    };
    Ok(Some(match col.unit.quantity() {
        Quantity::Angle => col.values.clone(),
        Quantity::Voltage | Quantity::Current => {
            let (c, p) = cal.expect("checked above");
            let Some(fit) = c.angle(sensor) else {
                bail!(
                    "{src}: {role} is a sensor output ({}), but the calibration {} has no [{role}] fit",
                    col.unit,
                    p.display()
                );
            };
            let unit = fit
                .unit()
                .map_err(|e| anyhow::anyhow!("{}: [{role}] {e}", p.display()))?;
            let x = to_input(col, unit, &role, src, p)?;
            let flag = new_flag(
                &role,
                fit.valid_min - fit.tolerance,
                fit.valid_max + fit.tolerance,
                unit,
                opts,
            );
            let convert = |xi| rad(fit.angle_deg(xi));
            through(&x, |xi| fit.in_range(xi), convert, flag, opts, flags)
        }
        q => bail!(
            "{src}: {role} is in {} ({q:?}): expected an angle or a sensor output",
            col.unit
        ),
    }))
}

/// One pressure channel in Pa: as logged when it is a pressure, else through its
/// map (outside the valid range: flagged, and blank unless extrapolation is
/// allowed); `None` when the log has no such channel.
fn pressure_channel(
    frame: &Frame,
    role: &Role,
    cal: Option<(&Calibration, &Path)>,
    opts: &ApplyOptions,
    flags: &mut Vec<RangeFlag>,
) -> anyhow::Result<Option<Vec<Real>>> {
    let src = &frame.source;
    let Some(col) = frame.get(role) else {
        return Ok(None);
    };
    Ok(Some(match col.unit.quantity() {
        Quantity::Pressure => col.values.clone(),
        Quantity::Voltage | Quantity::Current => {
            let (c, p) = cal.expect("checked above");
            let Some(map) = c.pressure.get(role.as_str()) else {
                bail!(
                    "{src}: {role} is a sensor output ({}), but the calibration {} has no [pressure.{role}] map",
                    col.unit,
                    p.display()
                );
            };
            let unit: Unit = map
                .input_unit
                .parse()
                .map_err(|e| anyhow::anyhow!("{}: [pressure.{role}] {e}", p.display()))?;
            let x = to_input(col, unit, role, src, p)?;
            let flag = new_flag(role, map.valid_min, map.valid_max, unit, opts);
            let in_range = |xi| xi >= map.valid_min && xi <= map.valid_max;
            through(&x, in_range, |xi| map.pressure_pa(xi), flag, opts, flags)
        }
        q => bail!(
            "{src}: {role} is in {} ({q:?}): expected a pressure or a sensor output",
            col.unit
        ),
    }))
}

/// A sensor output through its fit: a finite sample outside the valid range is
/// flagged, and blank unless extrapolation is allowed; the flag is kept if it hit.
fn through(
    x: &[Real],
    in_range: impl Fn(Real) -> bool,
    convert: impl Fn(Real) -> Real,
    mut flag: RangeFlag,
    opts: &ApplyOptions,
    flags: &mut Vec<RangeFlag>,
) -> Vec<Real> {
    let mut out = Vec::with_capacity(x.len());
    for (i, &xi) in x.iter().enumerate() {
        if xi.is_finite() && !in_range(xi) {
            flag.hit(i, xi);
            if !opts.allow_extrapolation {
                out.push(Real::NAN);
                continue;
            }
        }
        out.push(convert(xi));
    }
    if flag.count > 0 {
        flags.push(flag);
    }
    out
}

/// The role of an angle sensor.
pub fn role_of(sensor: AngleSensor) -> Role {
    match sensor {
        AngleSensor::BoomAngle => Role::BoomAngle,
        AngleSensor::BellcrankAngle => Role::BellcrankAngle,
    }
}

/// A column's SI values in the calibration's input unit (same quantity required).
fn to_input(
    col: &Column,
    unit: Unit,
    role: &Role,
    src: &str,
    cal: &Path,
) -> anyhow::Result<Vec<Real>> {
    if col.unit.quantity() != unit.quantity() {
        bail!(
            "{src}: {role} is logged in {} but the calibration {} maps outputs in {unit}",
            col.unit,
            cal.display()
        );
    }
    let f = unit.to_si();
    Ok(col.values.iter().map(|v| v / f).collect())
}

fn new_flag(role: &Role, lo: Real, hi: Real, unit: Unit, opts: &ApplyOptions) -> RangeFlag {
    RangeFlag {
        role: role.clone(),
        count: 0,
        first_sample: 0,
        first_value: Real::NAN,
        valid_min: lo,
        valid_max: hi,
        unit: unit.label().to_string(),
        extrapolated: opts.allow_extrapolation,
    }
}

impl RangeFlag {
    fn hit(&mut self, i: usize, x: Real) {
        if self.count == 0 {
            self.first_sample = i;
            self.first_value = x;
        }
        self.count += 1;
    }
}
