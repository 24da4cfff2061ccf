//! The machine description (schema 1): the implement's geometry, masses, cylinders
//! and stops, read from TOML into raw serde types (unknown keys rejected) and then
//! converted into a [`Machine`] that is valid by construction.
//!
//! Every point is given in its own body's frame (metres); masses in kg; angles in
//! the file are degrees and are converted to radians here. See `docs/model.md` §3.

pub mod drawing;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::math::{Real, Vec2, rad, v2};

/// The reference machine bundled into the binary (a copy of
/// `calibrations/reference-16t.toml`), used when no `--machine` is given.
pub const REFERENCE_TOML: &str = include_str!("../calibrations/reference-16t.toml");
/// The name the bundled reference machine is reported under.
pub const REFERENCE_PATH: &str = "calibrations/reference-16t.toml (built in)";

/// A key of a parameter file (a machine, the pile's parameters) with a bad value:
/// the file, the key, the value as written and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: key `{key}` = {value}: {expected}")]
pub struct BadKey {
    pub file: String,
    pub key: String,
    pub value: String,
    pub expected: String,
}

/// An error in a machine file: the file, the key and the value.
#[derive(Debug, thiserror::Error)]
pub enum MachineError {
    /// A TOML syntax or type error; `message` names the file, line and column.
    #[error("{message}")]
    Parse { file: String, message: String },
    #[error(transparent)]
    Invalid(#[from] BadKey),
    /// The file could not be read (the message names it).
    #[error("{message}")]
    Io { file: String, message: String },
}

// ---------------------------------------------------------------------------
// Raw file types (serde)

/// Declares a file type (serde, unknown keys rejected) with the keys that a machine
/// file ([`RawMachine`]) and a drawing's spec ([`drawing::Spec`]) share, around the
/// body tables given, which differ (every point in the one, none in the other).
/// Written once here because serde's `flatten` does not work with
/// `deny_unknown_fields`; the keys keep their order in both files.
macro_rules! machine_file {
    ($(#[$meta:meta])* pub struct $name:ident { $($(#[$fmeta:meta])* pub $field:ident: $ty:ty,)* }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, ::serde::Serialize, ::serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// File schema: 1.
            pub schema: u32,
            pub name: String,
            /// m/s^2
            pub gravity: $crate::math::Real,
            /// Chassis pitch (deg, + = nose up); level without it.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub pitch_deg: Option<$crate::math::Real>,
            $($(#[$fmeta])* pub $field: $ty,)*
            pub lift_cylinder: $crate::machine::Cylinder,
            pub tilt_cylinder: $crate::machine::Cylinder,
            pub stops: $crate::machine::RawStops,
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub sensors: Option<$crate::machine::RawSensors>,
        }
    };
}
pub(crate) use machine_file;

machine_file! {
    /// A machine file as written (schema 1): every point in its body's frame.
    pub struct RawMachine {
        pub chassis: RawChassis,
        pub boom: RawBoom,
        pub bellcrank: RawBellcrank,
        pub bucket: RawBucket,
        pub link: RawLink,
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct RawChassis {
    pub O: [Real; 2],
    pub A: [Real; 2],
    pub C: [Real; 2],
    /// Optional: the front axle's centre (m, chassis frame), for the front-frame
    /// moment about it (`loadercal chassis`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front_axle: Option<[Real; 2]>,
    /// Optional: the rear axle's centre (m, chassis frame, articulation straight);
    /// with the front axle, the implement's axle load transfer (docs/model.md §20).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rear_axle: Option<[Real; 2]>,
    /// Optional: the tyres' static loaded radius (m): the ground contacts lie this far
    /// below the axle centres (without it, at the axles' height; docs/model.md §20).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_radius: Option<Real>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct RawBoom {
    pub mass: Real,
    pub B: [Real; 2],
    pub E: [Real; 2],
    pub H: [Real; 2],
    pub cog: [Real; 2],
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct RawBellcrank {
    pub mass: Real,
    pub D: [Real; 2],
    pub F: [Real; 2],
    pub cog: [Real; 2],
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct RawBucket {
    pub mass: Real,
    pub G: [Real; 2],
    pub edge: [Real; 2],
    pub cog: [Real; 2],
    pub width: Real,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLink {
    pub length: Real,
    pub mass: Real,
    pub cog_fraction: Real,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStops {
    pub bucket_dump_deg: Real,
    pub bucket_rollback_deg: Real,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSensors {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boom_angle: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bellcrank_angle: Option<String>,
}

// ---------------------------------------------------------------------------
// Domain types

/// A rigid body: mass (kg) and centre of gravity in the body frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mass {
    pub mass: Real,
    pub cog: Vec2,
}

/// A hydraulic cylinder (or `count` identical ones side by side). The file's
/// `[lift_cylinder]`/`[tilt_cylinder]` table is this type itself (lengths in m,
/// masses in kg); [`Machine::from_raw`] checks it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cylinder {
    pub count: u32,
    pub closed_length: Real,
    pub stroke: Real,
    /// Piston diameter (m).
    pub bore: Real,
    /// Rod diameter (m).
    pub rod: Real,
    /// Per cylinder (kg).
    pub case_mass: Real,
    /// Per cylinder (kg).
    pub rod_mass: Real,
    /// CoG of the case from the base pin towards the rod end (m).
    pub case_cog: Real,
    /// CoG of the rod from the rod-end pin towards the base (m).
    pub rod_cog: Real,
}

impl Cylinder {
    /// Piston area (m^2).
    pub fn piston_area(&self) -> Real {
        std::f64::consts::PI * self.bore * self.bore / 4.0
    }
    /// Annulus (rod-side) area (m^2).
    pub fn annulus_area(&self) -> Real {
        self.piston_area() - std::f64::consts::PI * self.rod * self.rod / 4.0
    }
    /// The force of one cylinder (N, positive = push) from its pressures (Pa).
    pub fn force_from_pressures(&self, p_piston: Real, p_rod: Real) -> Real {
        p_piston * self.piston_area() - p_rod * self.annulus_area()
    }
    /// Pin-to-pin length (m) at extension `ex` (m).
    pub fn length(&self, ex: Real) -> Real {
        self.closed_length + ex
    }
}

/// The validated machine. Points are in their body's frame.
#[derive(Debug, Clone)]
pub struct Machine {
    pub name: String,
    pub gravity: Real,
    /// Chassis nose-up pitch (rad); gravity in the chassis frame is g(-sin, -cos).
    pub pitch: Real,
    pub o: Vec2,
    pub a: Vec2,
    pub c: Vec2,
    /// The front axle's centre (chassis frame), if the file gives it.
    pub front_axle: Option<Vec2>,
    /// The rear axle's centre (chassis frame, articulation straight), if given.
    pub rear_axle: Option<Vec2>,
    /// The tyres' static loaded radius (m), if given.
    pub wheel_radius: Option<Real>,
    /// Boom frame: origin O, x along O->H.
    pub boom_b: Vec2,
    pub boom_e: Vec2,
    pub boom_h: Vec2,
    pub boom: Mass,
    /// Bellcrank frame: origin E.
    pub bc_d: Vec2,
    pub bc_f: Vec2,
    pub bellcrank: Mass,
    /// Bucket frame: origin H, parallel to the chassis in the flat pose.
    pub bkt_g: Vec2,
    pub bkt_edge: Vec2,
    pub bucket: Mass,
    pub bucket_width: Real,
    pub link_length: Real,
    pub link_mass: Real,
    pub link_cog_fraction: Real,
    pub lift: Cylinder,
    pub tilt: Cylinder,
    /// Minimum bucket angle relative to the boom (rad).
    pub dump_stop: Real,
    /// Maximum bucket angle relative to the boom (rad).
    pub rollback_stop: Real,
    /// The file as read, kept so a corrected copy can be written in the same schema.
    pub raw: RawMachine,
}

impl Machine {
    /// The bundled reference machine.
    pub fn reference() -> Machine {
        Machine::from_toml_str(REFERENCE_TOML, REFERENCE_PATH)
            .expect("the bundled reference machine is valid")
    }

    /// Reads and validates a machine file.
    pub fn load(path: &Path) -> Result<Machine, MachineError> {
        let file = path.display().to_string();
        let text =
            crate::input::read_text(path, "the machine file").map_err(|e| MachineError::Io {
                file: file.clone(),
                message: e.to_string(),
            })?;
        Machine::from_toml_str(&text, &file)
    }

    /// Loads `path`, or the bundled reference machine when `None`.
    pub fn load_or_reference(path: Option<&Path>) -> Result<Machine, MachineError> {
        match path {
            Some(p) => Machine::load(p),
            None => Ok(Machine::reference()),
        }
    }

    /// Parses and validates machine TOML; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Machine, MachineError> {
        // Numbers at the door: NaN, inf and 1e308 name their key.
        let tree: toml::Value = toml::from_str(text).map_err(|e| MachineError::Parse {
            file: file.to_string(),
            message: crate::input::toml_error(text, file, &e),
        })?;
        if let Some((key, x)) = crate::limits::bad_number(&tree, "") {
            return Err(MachineError::Invalid(BadKey {
                file: file.to_string(),
                key,
                value: format!("{x:e}"),
                expected: format!(
                    "expected a finite number of magnitude at most {:e}",
                    crate::limits::MAX_MAGNITUDE
                ),
            }));
        }
        let points = ["chassis", "boom", "bellcrank", "bucket", "link"];
        if let Some((key, n)) = crate::limits::bad_point(&tree, &points) {
            return Err(MachineError::Invalid(BadKey {
                file: file.to_string(),
                key,
                value: format!("an array of {n} numbers"),
                expected: "expected a point [x, z] of two numbers (m)".into(),
            }));
        }
        let raw: RawMachine = toml::from_str(text).map_err(|e| MachineError::Parse {
            file: file.to_string(),
            message: crate::input::toml_error(text, file, &e),
        })?;
        Machine::from_raw(raw, file)
    }

    /// Validates a raw machine: every key in range (the first bad one is named),
    /// then the linkage must assemble somewhere in the cylinders' strokes.
    pub fn from_raw(raw: RawMachine, file: &str) -> Result<Machine, MachineError> {
        let bad = |key: &str, value: String, expected: &str| {
            MachineError::Invalid(BadKey {
                file: file.to_string(),
                key: key.to_string(),
                value,
                expected: expected.to_string(),
            })
        };
        check_header(&raw, &bad)?;
        check_points(&raw, &bad)?;
        check_axles(&raw.chassis, &bad)?;
        check_bodies(&raw, &bad)?;
        let lift = cylinder(&raw.lift_cylinder, "lift_cylinder", &bad)?;
        let tilt = cylinder(&raw.tilt_cylinder, "tilt_cylinder", &bad)?;
        check_frames(&raw, &bad)?;
        check_stops(&raw.stops, &bad)?;
        let machine = Machine::assemble(raw, lift, tilt);
        check_assembly(&machine, &bad)?;
        Ok(machine)
    }

    /// The domain machine of a checked raw one (points as vectors, angles in rad).
    fn assemble(raw: RawMachine, lift: Cylinder, tilt: Cylinder) -> Machine {
        let p = |a: [Real; 2]| v2(a[0], a[1]);
        let body = |mass: Real, cog: [Real; 2]| Mass { mass, cog: p(cog) };
        Machine {
            name: raw.name.clone(),
            gravity: raw.gravity,
            pitch: rad(raw.pitch_deg.unwrap_or(0.0)),
            o: p(raw.chassis.O),
            a: p(raw.chassis.A),
            c: p(raw.chassis.C),
            front_axle: raw.chassis.front_axle.map(p),
            rear_axle: raw.chassis.rear_axle.map(p),
            wheel_radius: raw.chassis.wheel_radius,
            boom_b: p(raw.boom.B),
            boom_e: p(raw.boom.E),
            boom_h: p(raw.boom.H),
            boom: body(raw.boom.mass, raw.boom.cog),
            bc_d: p(raw.bellcrank.D),
            bc_f: p(raw.bellcrank.F),
            bellcrank: body(raw.bellcrank.mass, raw.bellcrank.cog),
            bkt_g: p(raw.bucket.G),
            bkt_edge: p(raw.bucket.edge),
            bucket: body(raw.bucket.mass, raw.bucket.cog),
            bucket_width: raw.bucket.width,
            link_length: raw.link.length,
            link_mass: raw.link.mass,
            link_cog_fraction: raw.link.cog_fraction,
            lift,
            tilt,
            dump_stop: rad(raw.stops.bucket_dump_deg),
            rollback_stop: rad(raw.stops.bucket_rollback_deg),
            raw,
        }
    }

    /// The total lift force (all lift cylinders) and the total tilt force (N, + = push)
    /// from the four pressures (Pa) `[lift piston, lift rod, tilt piston, tilt rod]`,
    /// each that of one cylinder (the cylinders of a pair work at the same pressures).
    pub fn cylinder_forces(&self, p: [Real; 4]) -> [Real; 2] {
        [
            self.lift.force_from_pressures(p[0], p[1]) * self.lift.count as Real,
            self.tilt.force_from_pressures(p[2], p[3]) * self.tilt.count as Real,
        ]
    }

    /// Gravity in the chassis frame (m/s^2): g (-sin pitch, -cos pitch).
    pub fn gravity_vector(&self) -> Vec2 {
        v2(-self.pitch.sin(), -self.pitch.cos()) * self.gravity
    }

    /// Serialises the machine in schema 1 (as read, with masses and CoGs as now).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(&self.raw).expect("a machine serialises")
    }
}

/// Builds the error of one key: (key, value as written, what was expected).
type Blame<'a> = dyn Fn(&str, String, &str) -> MachineError + 'a;

/// The schema, gravity (m/s^2) and chassis pitch (deg).
fn check_header(raw: &RawMachine, bad: &Blame) -> Result<(), MachineError> {
    if raw.schema != 1 {
        return Err(bad(
            "schema",
            raw.schema.to_string(),
            "expected 1 (the only schema this version reads)",
        ));
    }
    if !(raw.gravity.is_finite() && raw.gravity > 0.0) {
        return Err(bad(
            "gravity",
            raw.gravity.to_string(),
            "expected a positive acceleration in m/s^2",
        ));
    }
    let pitch_deg = raw.pitch_deg.unwrap_or(0.0);
    if !(pitch_deg.is_finite() && pitch_deg.abs() < 45.0) {
        return Err(bad(
            "pitch_deg",
            pitch_deg.to_string(),
            "expected a chassis pitch within +-45 deg",
        ));
    }
    Ok(())
}

/// Every pin and CoG finite (m).
fn check_points(raw: &RawMachine, bad: &Blame) -> Result<(), MachineError> {
    let points: [(&str, [Real; 2]); 13] = [
        ("chassis.O", raw.chassis.O),
        ("chassis.A", raw.chassis.A),
        ("chassis.C", raw.chassis.C),
        ("boom.B", raw.boom.B),
        ("boom.E", raw.boom.E),
        ("boom.H", raw.boom.H),
        ("boom.cog", raw.boom.cog),
        ("bellcrank.D", raw.bellcrank.D),
        ("bellcrank.F", raw.bellcrank.F),
        ("bellcrank.cog", raw.bellcrank.cog),
        ("bucket.G", raw.bucket.G),
        ("bucket.edge", raw.bucket.edge),
        ("bucket.cog", raw.bucket.cog),
    ];
    for (key, p) in points {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(bad(
                key,
                format!("{p:?}"),
                "expected two finite coordinates in m",
            ));
        }
    }
    Ok(())
}

/// Each body's frame axis pin away from its origin (H from O, D from E, G from H).
fn check_frames(raw: &RawMachine, bad: &Blame) -> Result<(), MachineError> {
    for (key, p, expected) in [
        ("boom.H", raw.boom.H, "expected H away from O"),
        ("bellcrank.D", raw.bellcrank.D, "expected D away from E"),
        ("bucket.G", raw.bucket.G, "expected G away from H"),
    ] {
        if norm(p) == 0.0 {
            return Err(bad(key, format!("{p:?}"), expected));
        }
    }
    Ok(())
}

/// The optional axle centres (m, within 50 m of O, the rear one behind) and tyre
/// radius (m).
fn check_axles(chassis: &RawChassis, bad: &Blame) -> Result<(), MachineError> {
    for (key, axle, what) in [
        ("chassis.front_axle", chassis.front_axle, "front"),
        ("chassis.rear_axle", chassis.rear_axle, "rear"),
    ] {
        if let Some(x) = axle
            && !(x[0].is_finite() && x[1].is_finite() && x[0].hypot(x[1]) <= 50.0)
        {
            return Err(bad(
                key,
                format!("{x:?}"),
                &format!(
                    "expected [x, z] in m, the {what} axle's centre in the chassis frame (origin O), within 50 m of O"
                ),
            ));
        }
    }
    if let (Some(f), Some(r)) = (chassis.front_axle, chassis.rear_axle)
        && f[0] - r[0] <= 0.1
    {
        return Err(bad(
            "chassis.rear_axle",
            format!("{r:?}"),
            &format!(
                "expected the rear axle behind the front axle {f:?} (x smaller by more than 0.1 m)"
            ),
        ));
    }
    if let Some(r) = chassis.wheel_radius
        && !(r.is_finite() && r > 0.0 && r <= 5.0)
    {
        return Err(bad(
            "chassis.wheel_radius",
            format!("{r}"),
            "expected the tyres' static loaded radius in m, in (0, 5]",
        ));
    }
    Ok(())
}

/// Body masses (kg) and the bucket width and link length (m) positive; the link's
/// mass >= 0 and its CoG fraction in [0, 1].
fn check_bodies(raw: &RawMachine, bad: &Blame) -> Result<(), MachineError> {
    let positive = [
        ("boom.mass", raw.boom.mass),
        ("bellcrank.mass", raw.bellcrank.mass),
        ("bucket.mass", raw.bucket.mass),
        ("bucket.width", raw.bucket.width),
        ("link.length", raw.link.length),
    ];
    for (key, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(key, v.to_string(), "expected a positive number"));
        }
    }
    if !(raw.link.mass.is_finite() && raw.link.mass >= 0.0) {
        return Err(bad(
            "link.mass",
            raw.link.mass.to_string(),
            "expected a mass >= 0 kg",
        ));
    }
    if !(0.0..=1.0).contains(&raw.link.cog_fraction) {
        return Err(bad(
            "link.cog_fraction",
            raw.link.cog_fraction.to_string(),
            "expected a fraction of the way from F to G in [0, 1]",
        ));
    }
    Ok(())
}

/// The bucket's stops (deg): -180 < dump < rollback <= 180.
fn check_stops(stops: &RawStops, bad: &Blame) -> Result<(), MachineError> {
    if !(stops.bucket_dump_deg.is_finite()
        && stops.bucket_rollback_deg.is_finite()
        && stops.bucket_dump_deg < stops.bucket_rollback_deg
        && stops.bucket_dump_deg > -180.0
        && stops.bucket_rollback_deg <= 180.0)
    {
        return Err(bad(
            "stops",
            format!(
                "bucket_dump_deg = {}, bucket_rollback_deg = {}",
                stops.bucket_dump_deg, stops.bucket_rollback_deg
            ),
            "expected -180 < bucket_dump_deg < bucket_rollback_deg <= 180",
        ));
    }
    Ok(())
}

/// The linkage closes somewhere in the strokes; the key blamed is the one of the
/// triangle that never closes.
fn check_assembly(machine: &Machine, bad: &Blame) -> Result<(), MachineError> {
    let (key, value, expected) = match crate::model::kinematics::assembly_failure(machine) {
        None => return Ok(()),
        Some("O-A-B") => (
            "lift_cylinder.closed_length",
            machine.raw.lift_cylinder.closed_length,
            "the lift cylinder cannot close the O-A-B triangle anywhere in its stroke (check lift_cylinder.closed_length and stroke, chassis.A, boom.B)",
        ),
        Some("C-E-D") => (
            "tilt_cylinder.closed_length",
            machine.raw.tilt_cylinder.closed_length,
            "the tilt cylinder cannot close the C-E-D triangle anywhere in its stroke (check tilt_cylinder.closed_length and stroke, chassis.C, boom.E, bellcrank.D)",
        ),
        Some(_) => (
            "link.length",
            machine.link_length,
            "the link cannot close the H-F-G triangle anywhere in the stroke range (check link.length, bucket.G and bellcrank.F)",
        ),
    };
    Err(bad(key, value.to_string(), expected))
}

fn norm(p: [Real; 2]) -> Real {
    p[0].hypot(p[1])
}

fn cylinder(raw: &Cylinder, table: &str, bad: &Blame) -> Result<Cylinder, MachineError> {
    let key = |k: &str| format!("{table}.{k}");
    if raw.count == 0 {
        return Err(bad(
            &key("count"),
            "0".into(),
            "expected at least one cylinder",
        ));
    }
    for (k, v) in [
        ("closed_length", raw.closed_length),
        ("stroke", raw.stroke),
        ("bore", raw.bore),
        ("rod", raw.rod),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(
                &key(k),
                v.to_string(),
                "expected a positive length in m",
            ));
        }
    }
    if raw.rod >= raw.bore {
        return Err(bad(
            &key("rod"),
            raw.rod.to_string(),
            &format!(
                "expected a rod diameter smaller than the bore {} m",
                raw.bore
            ),
        ));
    }
    for (k, v) in [
        ("case_mass", raw.case_mass),
        ("rod_mass", raw.rod_mass),
        ("case_cog", raw.case_cog),
        ("rod_cog", raw.rod_cog),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(&key(k), v.to_string(), "expected a number >= 0"));
        }
    }
    Ok(*raw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_machine_loads() {
        let m = Machine::reference();
        assert_eq!(m.lift.count, 2);
        // The file says stroke 0.828 m for the lift cylinder.
        assert_eq!(m.lift.stroke, 0.828);
    }

    #[test]
    fn unknown_key_is_named() {
        let text = REFERENCE_TOML.replace("[bellcrank]", "[bellcrank]\nbellcrank_pivto = 1.0");
        let err = Machine::from_toml_str(&text, "m.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("m.toml") && err.contains("bellcrank_pivto"),
            "{err}"
        );
    }

    #[test]
    fn negative_mass_names_key_and_value() {
        let text = REFERENCE_TOML.replace("mass = 1420.0", "mass = -5.0");
        let err = Machine::from_toml_str(&text, "m.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("boom.mass") && err.contains("-5"), "{err}");
    }

    #[test]
    fn stops_out_of_order_are_refused() {
        let text = REFERENCE_TOML.replace("bucket_dump_deg = -84.64", "bucket_dump_deg = 80.0");
        let err = Machine::from_toml_str(&text, "m.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("stops"), "{err}");
    }

    #[test]
    fn a_link_that_never_closes_is_refused() {
        let text = REFERENCE_TOML.replace("length = 1.3868", "length = 9.0");
        let err = Machine::from_toml_str(&text, "m.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("link.length") && err.contains('9'), "{err}");
    }
}
