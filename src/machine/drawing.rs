//! A machine from a drawing, and a drawing from a machine: the pin table of one
//! drawn pose (every pin and centre of gravity in the chassis frame) plus a spec of
//! what one pose cannot give, to and from a schema-1 machine file (docs/model.md §3).
//!
//! Frames: the pin table is in the chassis frame of the drawing (x forward, z up,
//! metres); the machine file moves the origin to O. Body frames (docs/model.md §3):
//! boom origin O with x along O->H; bellcrank origin E, rotated from the boom frame
//! by the bellcrank angle the spec says the drawing shows (0: parallel to the boom
//! frame, the bellcrank sensor's zero); bucket origin H, rotated from the chassis
//! frame by the bucket angle the drawing shows (`theta_bkt`, 0: floor plate level,
//! positive = rolled back). Angles in the spec are degrees, counter-clockwise
//! positive. The drawn extensions are the cylinder pin distances less the spec's
//! closed lengths. No file access here: text in, text out.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{
    Cylinder, Machine, RawBellcrank, RawBoom, RawBucket, RawChassis, RawLink, RawMachine,
    machine_file,
};
use crate::math::{Real, Vec2, angle_of, cross, deg, rad, rotate, v2};
use crate::model::kinematics::{self, Pose};

/// The commented spec template `init spec` writes (the reference machine's numbers).
pub const SPEC_TEMPLATE: &str = include_str!("../../assets/spec-template.toml");

/// The points of a pin table, in the order it is written.
pub const POINTS: [&str; 13] = [
    "O", "A", "C", "B", "E", "H", "D", "F", "G", "edge", "T", "S", "P",
];

/// An optional row: the front axle's centre (chassis), `chassis.front_axle`.
pub const AXLE: &str = "axle";

/// What each point is (for messages and the written table's comments).
pub fn describe(point: &str) -> &'static str {
    match point {
        "O" => "boom-chassis pin",
        "A" => "lift-cylinder base pin (chassis)",
        "C" => "tilt-cylinder base pin (chassis)",
        "B" => "lift-cylinder rod-end pin (boom)",
        "E" => "bellcrank pivot pin (boom)",
        "H" => "bucket hinge pin (boom)",
        "D" => "tilt-cylinder rod-end pin (bellcrank)",
        "F" => "link pin (bellcrank)",
        "G" => "link pin (bucket)",
        "edge" => "cutting-edge tip (bucket)",
        "T" => "boom centre of gravity",
        "S" => "bellcrank centre of gravity",
        "P" => "bucket centre of gravity",
        "axle" => "front axle centre (optional)",
        _ => "unknown",
    }
}

/// One drawn pose: every point of [`POINTS`] in the drawing's chassis frame (m).
#[derive(Debug, Clone, PartialEq)]
pub struct PinTable {
    pub points: BTreeMap<String, Vec2>,
}

impl PinTable {
    /// The point `name` (every point is present by construction).
    pub fn get(&self, name: &str) -> Vec2 {
        self.points[name]
    }

    /// The pin table of a solved pose (the bellcrank CoG is the pose's `k`).
    pub fn of_pose(p: &Pose) -> PinTable {
        let pts = [
            ("O", p.o),
            ("A", p.a),
            ("C", p.c),
            ("B", p.b),
            ("E", p.e),
            ("H", p.h),
            ("D", p.d),
            ("F", p.f),
            ("G", p.g),
            ("edge", p.edge),
            ("T", p.t),
            ("S", p.k),
            ("P", p.p),
        ];
        PinTable {
            points: pts.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        }
    }

    /// Parses a pin table: CSV with a header naming `point`, `x [m]`, `z [m]`
    /// (`[mm]` also read), one row per point of [`POINTS`]; `#` lines are comments.
    /// `file` names the table in errors.
    pub fn from_csv(text: &str, file: &str) -> anyhow::Result<PinTable> {
        let mut rows = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let Some((hline, header)) = rows.next() else {
            anyhow::bail!("{file}: empty pin table; expected a header `point,x [m],z [m]`");
        };
        let cols: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
        let find = |axis: &str| -> anyhow::Result<(usize, Real)> {
            for (i, c) in cols.iter().enumerate() {
                let c = c.replace(' ', "");
                if c == format!("{axis}[m]") {
                    return Ok((i, 1.0));
                }
                if c == format!("{axis}[mm]") {
                    return Ok((i, 1e-3));
                }
            }
            anyhow::bail!(
                "{file}: line {}: no column `{axis} [m]` (or `{axis} [mm]`) in the header {header:?}",
                hline + 1
            )
        };
        let Some(ip) = cols.iter().position(|c| c == "point") else {
            anyhow::bail!(
                "{file}: line {}: no column `point` in the header {header:?}",
                hline + 1
            );
        };
        let (ix, sx) = find("x")?;
        let (iz, sz) = find("z")?;
        let mut points = BTreeMap::new();
        for (n, line) in rows {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let cell = |i: usize| cells.get(i).copied().unwrap_or("");
            let name = cell(ip);
            if !POINTS.contains(&name) && name != AXLE {
                anyhow::bail!(
                    "{file}: line {}: unknown point {name:?}; expected one of {} (or {AXLE})",
                    n + 1,
                    POINTS.join(", ")
                );
            }
            let num = |i: usize, axis: &str, scale: Real| -> anyhow::Result<Real> {
                match cell(i).parse::<Real>() {
                    Ok(v) if v.is_finite() => Ok(v * scale),
                    _ => anyhow::bail!(
                        "{file}: line {}: point {name}: {axis} = {:?} is not a finite number",
                        n + 1,
                        cell(i)
                    ),
                }
            };
            let p = v2(num(ix, "x", sx)?, num(iz, "z", sz)?);
            if points.insert(name.to_string(), p).is_some() {
                anyhow::bail!("{file}: line {}: point {name} given twice", n + 1);
            }
        }
        let missing: Vec<&str> = POINTS
            .iter()
            .copied()
            .filter(|p| !points.contains_key(*p))
            .collect();
        if !missing.is_empty() {
            anyhow::bail!(
                "{file}: missing point(s) {} ({})",
                missing.join(", "),
                missing
                    .iter()
                    .map(|p| describe(p))
                    .collect::<Vec<_>>()
                    .join("; ")
            );
        }
        Ok(PinTable { points })
    }

    /// The table as CSV (`point,x [m],z [m]`), numbers in the shortest form that
    /// reads back to the same f64; `comment` lines first, prefixed `# `.
    pub fn to_csv(&self, comment: &[String]) -> String {
        let mut s = String::new();
        for c in comment {
            s.push_str(&format!("# {c}\n"));
        }
        s.push_str("point,x [m],z [m]\n");
        for name in POINTS.iter().chain(&[AXLE]) {
            if let Some(p) = self.points.get(*name) {
                s.push_str(&format!("{name},{},{}\n", p.x, p.y));
            }
        }
        s
    }
}

machine_file! {
    /// What one drawn pose cannot give (SPEC.toml, schema 1): masses, cylinders,
    /// stops, and the angles the drawing's bellcrank and bucket stand at.
    pub struct Spec {
        pub boom: SpecBody,
        pub bellcrank: SpecBellcrank,
        pub bucket: SpecBucket,
        pub link: SpecLink,
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecBody {
    /// kg
    pub mass: Real,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecBellcrank {
    /// kg
    pub mass: Real,
    /// The bellcrank angle relative to the boom in the drawing (deg); 0 makes the
    /// drawn pose the bellcrank sensor's zero.
    #[serde(default)]
    pub drawn_angle_deg: Real,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecBucket {
    /// kg, empty bucket with cutting edge
    pub mass: Real,
    /// m
    pub width: Real,
    /// The bucket's rotation from its flat pose (floor plate level) in the drawing
    /// (deg, positive = rolled back); 0 when the drawing shows it flat.
    pub drawn_angle_deg: Real,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecLink {
    /// kg
    pub mass: Real,
    /// CoG as a fraction of the way from F to G
    pub cog_fraction: Real,
}

impl Spec {
    /// Parses SPEC.toml; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> anyhow::Result<Spec> {
        let spec: Spec = toml::from_str(text)
            .map_err(|e| anyhow::anyhow!("{file}: {}", e.to_string().trim_end()))?;
        if spec.schema != 1 {
            anyhow::bail!("{file}: schema = {}: expected 1", spec.schema);
        }
        for (key, v) in [
            ("bellcrank.drawn_angle_deg", spec.bellcrank.drawn_angle_deg),
            ("bucket.drawn_angle_deg", spec.bucket.drawn_angle_deg),
        ] {
            if !(v.is_finite() && v.abs() <= 180.0) {
                anyhow::bail!("{file}: key `{key}` = {v}: expected an angle within +-180 deg");
            }
        }
        Ok(spec)
    }

    /// The spec of machine `m` drawn at `pose` (what `init machine --to-drawing`
    /// writes beside the pin table, so that the pair rebuilds the machine).
    pub fn of_machine(m: &Machine, pose: &Pose) -> Spec {
        let r = &m.raw;
        Spec {
            schema: 1,
            name: r.name.clone(),
            gravity: r.gravity,
            pitch_deg: r.pitch_deg,
            boom: SpecBody { mass: r.boom.mass },
            bellcrank: SpecBellcrank {
                mass: r.bellcrank.mass,
                drawn_angle_deg: deg(pose.bellcrank_rel()),
            },
            bucket: SpecBucket {
                mass: r.bucket.mass,
                width: r.bucket.width,
                drawn_angle_deg: deg(pose.theta_bkt),
            },
            link: SpecLink {
                mass: r.link.mass,
                cog_fraction: r.link.cog_fraction,
            },
            lift_cylinder: r.lift_cylinder,
            tilt_cylinder: r.tilt_cylinder,
            stops: r.stops.clone(),
            sensors: r.sensors.clone(),
        }
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a spec serialises")
    }
}

/// A machine built from a drawing, with the drawn pose's extensions (m) and the
/// largest distance between a drawn point and the model's pose at those
/// extensions (m: round-off when the drawing and the model agree).
#[derive(Debug, Clone)]
pub struct FromDrawing {
    pub machine: Machine,
    pub l1ex: Real,
    pub l2ex: Real,
    /// The model's pose at the drawn extensions, in the drawing's frame.
    pub model: PinTable,
    /// (point, distance in m) of the largest deviation.
    pub worst: (String, Real),
}

/// Rounds a body-frame coordinate to 1e-10 m (0.1 nm: clean numbers in the file,
/// far inside the 1e-9 m the round trip promises).
fn tidy(v: Vec2) -> [Real; 2] {
    let r = |x: Real| {
        let y = (x * 1e10).round() / 1e10;
        if y == 0.0 { 0.0 } else { y }
    };
    [r(v.x), r(v.y)]
}

/// Builds the machine of a drawing: body-frame points from the drawn pose, the
/// spec's masses, cylinders and stops; checks the assembly branches the model
/// solves, the strokes and the stops at the drawn pose. `file` names the pin
/// table in errors.
pub fn machine_from_drawing(
    pins: &PinTable,
    spec: &Spec,
    file: &str,
) -> anyhow::Result<FromDrawing> {
    let o = pins.get("O");
    let p = |n: &str| pins.get(n) - o;
    check_branches(pins, file)?;
    let (h, e) = (p("H"), p("E"));
    if h.norm() == 0.0 {
        anyhow::bail!("{file}: point H coincides with O; the boom frame runs along O->H");
    }
    let theta_boom = angle_of(h);
    let boom = |q: Vec2| tidy(rotate(q, -theta_boom));
    let phi = theta_boom + rad(spec.bellcrank.drawn_angle_deg);
    let bellcrank = |n: &str| tidy(rotate(p(n) - e, -phi));
    let theta_bkt = rad(spec.bucket.drawn_angle_deg);
    let bucket = |n: &str| tidy(rotate(p(n) - h, -theta_bkt));
    let drawn_ex = |a: &str, b: &str, cyl: &Cylinder, key: &str| -> anyhow::Result<Real> {
        let len = (pins.get(b) - pins.get(a)).norm();
        let ex = len - cyl.closed_length;
        if !(-1e-9..=cyl.stroke + 1e-9).contains(&ex) {
            anyhow::bail!(
                "{file}: {a}-{b} is {len:.4} m in the drawing: extension {ex:.4} m with \
                 {key}.closed_length {} m, outside the stroke [0, {}] m",
                cyl.closed_length,
                cyl.stroke
            );
        }
        Ok(ex.clamp(0.0, cyl.stroke))
    };
    let l1ex = drawn_ex("A", "B", &spec.lift_cylinder, "lift_cylinder")?;
    let l2ex = drawn_ex("C", "D", &spec.tilt_cylinder, "tilt_cylinder")?;
    let raw = RawMachine {
        schema: 1,
        name: spec.name.clone(),
        gravity: spec.gravity,
        pitch_deg: spec.pitch_deg,
        chassis: RawChassis {
            O: [0.0, 0.0],
            A: tidy(p("A")),
            C: tidy(p("C")),
            front_axle: pins.points.get(AXLE).map(|&v| tidy(v - o)),
            // Not in a pin table: machine-file keys only (docs/model.md §20).
            rear_axle: None,
            wheel_radius: None,
        },
        boom: RawBoom {
            mass: spec.boom.mass,
            B: boom(p("B")),
            E: boom(e),
            H: boom(h),
            cog: boom(p("T")),
        },
        bellcrank: RawBellcrank {
            mass: spec.bellcrank.mass,
            D: bellcrank("D"),
            F: bellcrank("F"),
            cog: bellcrank("S"),
        },
        bucket: RawBucket {
            mass: spec.bucket.mass,
            G: bucket("G"),
            edge: bucket("edge"),
            cog: bucket("P"),
            width: spec.bucket.width,
        },
        link: RawLink {
            length: (p("G") - p("F")).norm(),
            mass: spec.link.mass,
            cog_fraction: spec.link.cog_fraction,
        },
        lift_cylinder: spec.lift_cylinder,
        tilt_cylinder: spec.tilt_cylinder,
        stops: spec.stops.clone(),
        sensors: spec.sensors.clone(),
    };
    let machine = Machine::from_raw(raw, "the machine built from the drawing")?;
    let pose = kinematics::forward(&machine, l1ex, l2ex).map_err(|e| {
        anyhow::anyhow!("{file}: the drawn pose (L1ex {l1ex:.4} m, L2ex {l2ex:.4} m): {e}")
    })?;
    let mut model = PinTable::of_pose(&pose);
    for v in model.points.values_mut() {
        *v += o;
    }
    let worst = POINTS
        .iter()
        .map(|n| (n.to_string(), (model.get(n) - pins.get(n)).norm()))
        .fold((String::new(), -1.0), |a, b| if b.1 > a.1 { b } else { a });
    Ok(FromDrawing {
        machine,
        l1ex,
        l2ex,
        model,
        worst,
    })
}

/// The model solves each triangle on one branch (docs/model.md §4): B counter-
/// clockwise of O->A, D clockwise of E->C, G clockwise of H->F. A drawing on the
/// other branch is refused, naming the point.
fn check_branches(pins: &PinTable, file: &str) -> anyhow::Result<()> {
    let g = |n: &str| pins.get(n);
    let checks = [
        (
            "B",
            "O",
            "A",
            cross(g("A") - g("O"), g("B") - g("O")) > 0.0,
            "counter-clockwise",
        ),
        (
            "D",
            "E",
            "C",
            cross(g("C") - g("E"), g("D") - g("E")) < 0.0,
            "clockwise",
        ),
        (
            "G",
            "H",
            "F",
            cross(g("F") - g("H"), g("G") - g("H")) < 0.0,
            "clockwise",
        ),
    ];
    for (pt, from, to, ok, side) in checks {
        if !ok {
            anyhow::bail!(
                "{file}: point {pt} is not {side} of the ray {from}->{to}: the model assembles \
                 the linkage on that side only (check the point's coordinates and the signs: x \
                 forward, z up)"
            );
        }
    }
    Ok(())
}

/// The pin table of machine `m` at extensions (`l1ex`, `l2ex`) (m), chassis frame.
pub fn drawing_of(m: &Machine, l1ex: Real, l2ex: Real) -> anyhow::Result<(PinTable, Pose)> {
    let pose = kinematics::forward(m, l1ex, l2ex)?;
    let mut pins = PinTable::of_pose(&pose);
    if let Some(axle) = m.front_axle {
        pins.points.insert(AXLE.to_string(), axle);
    }
    Ok((pins, pose))
}

impl FromDrawing {
    /// The machine file's text: a comment naming the drawing `pins_file`, the spec
    /// `spec_file` and the drawn pose, then the machine (TOML, schema 1).
    pub fn file_text(&self, pins_file: &str, spec_file: &str) -> anyhow::Result<String> {
        let header = format!(
            "# Machine file (schema 1) made by `loadercal init machine` from the drawing {pins_file} and\n\
             # the spec {spec_file}. Drawn pose: L1ex = {:.4} m, L2ex = {:.4} m. Frames: x forward, z up,\n\
             # origin at O; each point in its own body's frame (docs/model.md §3). Units: m, kg, deg.\n",
            self.l1ex, self.l2ex
        );
        use anyhow::Context as _;
        let body = toml::to_string(&self.machine.raw).context("cannot serialise the machine")?;
        Ok(format!("{header}{body}"))
    }

    /// What `init machine --from-drawing` prints: the machine, the file written
    /// (`out`), the drawn pose, the largest distance drawing - model, the figure.
    pub fn summary(&self, name: &str, out: &str, figure: &str) -> String {
        format!(
            "machine: {name}\nwrote: {out}\ndrawn pose: L1ex {:.4} m, L2ex {:.4} m\n\
             largest distance drawing - model: {:.1e} m (point {})\nlinkage check figure: {figure}\n",
            self.l1ex, self.l2ex, self.worst.1, self.worst.0,
        )
    }
}

/// The comment lines of machine `name`'s pin table at (`l1ex`, `l2ex`) (m).
pub fn pin_table_comment(name: &str, l1ex: Real, l2ex: Real) -> Vec<String> {
    vec![
        format!("pin table of {name} at L1ex = {l1ex} m, L2ex = {l2ex} m"),
        "chassis frame: x forward, z up, origin O; T, S, P: boom, bellcrank, bucket CoG".into(),
    ]
}

/// The spec file of machine `m` drawn at `pose` (extensions `l1ex`, `l2ex` in m), with
/// a comment line saying so.
pub fn spec_text(m: &Machine, pose: &Pose, l1ex: Real, l2ex: Real) -> String {
    format!(
        "# spec of {} drawn at L1ex = {l1ex} m, L2ex = {l2ex} m (loadercal init machine --to-drawing)\n{}",
        m.name,
        Spec::of_machine(m, pose).to_toml()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spec_template_parses() {
        Spec::from_toml_str(SPEC_TEMPLATE, "spec-template.toml").unwrap();
    }

    fn assert_same(a: &RawMachine, b: &RawMachine, tol: Real) {
        let pts = |r: &RawMachine| {
            vec![
                r.chassis.O,
                r.chassis.A,
                r.chassis.C,
                r.boom.B,
                r.boom.E,
                r.boom.H,
                r.boom.cog,
                r.bellcrank.D,
                r.bellcrank.F,
                r.bellcrank.cog,
                r.bucket.G,
                r.bucket.edge,
                r.bucket.cog,
            ]
        };
        for (i, (p, q)) in pts(a).iter().zip(pts(b)).enumerate() {
            let d = (p[0] - q[0]).hypot(p[1] - q[1]);
            assert!(d <= tol, "point {i}: {p:?} vs {q:?} ({d:e} m)");
        }
        assert!((a.link.length - b.link.length).abs() <= tol);
        assert_eq!(a.boom.mass, b.boom.mass);
        assert_eq!(a.bucket.mass, b.bucket.mass);
        assert_eq!(a.lift_cylinder.closed_length, b.lift_cylinder.closed_length);
        assert_eq!(a.stops.bucket_dump_deg, b.stops.bucket_dump_deg);
    }

    #[test]
    fn a_machine_round_trips_through_a_drawing_at_any_pose() {
        // Export the reference machine's pin table at a few poses (with the spec
        // that completes it), import it again: the same machine to 1e-9 m.
        let m = Machine::reference();
        for (l1, l2) in [(0.0176, 0.4546), (0.4, 0.2), (0.8, 0.6), (0.05, 0.01)] {
            let (pins, pose) = drawing_of(&m, l1, l2).unwrap();
            let csv = pins.to_csv(&["test".into()]);
            let back = PinTable::from_csv(&csv, "pins.csv").unwrap();
            assert_eq!(back, pins, "the CSV numbers read back bit for bit");
            let spec =
                Spec::from_toml_str(&Spec::of_machine(&m, &pose).to_toml(), "s.toml").unwrap();
            let got = machine_from_drawing(&back, &spec, "pins.csv").unwrap();
            assert_same(&got.machine.raw, &m.raw, 1e-9);
            assert!((got.l1ex - l1).abs() < 1e-9 && (got.l2ex - l2).abs() < 1e-9);
            assert!(got.worst.1 < 1e-9, "model vs drawing {:?}", got.worst);
        }
    }

    #[test]
    fn a_drawing_in_mm_with_its_origin_elsewhere_gives_the_same_machine() {
        // The same drawing in mm, its origin 2 m behind and 1.7616 m below O.
        let m = Machine::reference();
        let (pins, pose) = drawing_of(&m, 0.3, 0.3).unwrap();
        let mut csv = String::from("x [mm], z [mm], point\n");
        for n in POINTS {
            let p = pins.get(n);
            csv.push_str(&format!(
                "{},{},{n}\n",
                (p.x + 2.0) * 1e3,
                (p.y + 1.7616) * 1e3
            ));
        }
        let back = PinTable::from_csv(&csv, "mm.csv").unwrap();
        let spec = Spec::of_machine(&m, &pose);
        let got = machine_from_drawing(&back, &spec, "mm.csv").unwrap();
        assert_same(&got.machine.raw, &m.raw, 1e-9);
    }

    #[test]
    fn the_optional_front_axle_row_round_trips() {
        let mut raw = Machine::reference().raw;
        raw.chassis.front_axle = Some([1.25, -1.4]);
        let m = Machine::from_raw(raw, "m.toml").unwrap();
        let (pins, pose) = drawing_of(&m, 0.2, 0.3).unwrap();
        let back = PinTable::from_csv(&pins.to_csv(&[]), "p.csv").unwrap();
        let got = machine_from_drawing(&back, &Spec::of_machine(&m, &pose), "p.csv").unwrap();
        assert_eq!(got.machine.raw.chassis.front_axle, Some([1.25, -1.4]));
    }

    #[test]
    fn bad_tables_are_named() {
        let m = Machine::reference();
        let (pins, pose) = drawing_of(&m, 0.3, 0.3).unwrap();
        let csv = pins.to_csv(&[]);
        let err = PinTable::from_csv(&csv.replace("\nF,", "\nQ,"), "p.csv").unwrap_err();
        assert!(err.to_string().contains("p.csv: line") && err.to_string().contains("\"Q\""));
        let no_f: String = csv
            .lines()
            .filter(|l| !l.starts_with("F,"))
            .map(|l| format!("{l}\n"))
            .collect();
        let err = PinTable::from_csv(&no_f, "p.csv").unwrap_err().to_string();
        assert!(err.contains("missing point(s) F"), "{err}");
        // G mirrored through the line H-F: the other assembly branch.
        let mut flipped = pins.clone();
        let (h, f, g) = (pins.get("H"), pins.get("F"), pins.get("G"));
        let u = (f - h).normalize();
        let along = h + u * (g - h).dot(&u);
        flipped.points.insert("G".into(), along * 2.0 - g);
        let spec = Spec::of_machine(&m, &pose);
        let err = machine_from_drawing(&flipped, &spec, "p.csv")
            .unwrap_err()
            .to_string();
        assert!(err.contains("point G is not clockwise"), "{err}");
        // A closed length longer than the drawn A-B distance.
        let mut short = spec.clone();
        short.lift_cylinder.closed_length = 3.0;
        let err = machine_from_drawing(&pins, &short, "p.csv")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("A-B") && err.contains("closed_length 3"),
            "{err}"
        );
    }
}
