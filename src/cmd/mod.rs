//! One file per subcommand: resolve inputs into a plan, run it, write the results.
//! Commands hold no equations: they call `model`, `calibrate` and `analysis`.

// The Args doc comments are the commands' --help texts, which write units in
// brackets (`p [bar]`) and placeholders in angle brackets (`<log stem>`): rustdoc
// would read them as links and HTML, clap prints them as written.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

pub mod batch;
pub mod chassis;
pub mod compare_models;
pub mod convert;
pub mod estimate;
pub mod fit_dynamics;
pub mod fit_masses;
pub mod fit_sensors;
pub mod fleet;
pub mod forces;
pub mod init;
pub mod inspect;
pub mod payload;
pub mod payload_dynamics;
pub mod pile;
pub mod pose;
pub mod report;
pub mod scale_test;
pub mod sweep;
pub mod synth;
pub mod synth_dynamics;
pub mod validate;

use crate::cli::Global;
use crate::machine::Machine;

/// The machine `--machine` names, or the bundled reference machine.
pub fn load_machine(g: &Global) -> anyhow::Result<Machine> {
    Ok(Machine::load_or_reference(g.machine.as_deref())?)
}

use std::collections::BTreeMap;

use crate::math::{Vec2, deg};
use crate::model::{Estimate, Forces, ModelKind, Options, Pose, Reactions};
use crate::output::Format;

/// The link and cylinder masses: in by default in every command (docs/model.md §8);
/// `--no-minor-masses` gives the thesis's massless-link model for comparison.
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct MinorMassArgs {
    /// Leave out the link mass and the cylinders' case and rod masses: the thesis's
    /// massless-link model. Default: they are in (the real machine carries them).
    #[arg(long)]
    pub no_minor_masses: bool,
    /// The default, kept for older scripts: the link and cylinder masses are in.
    #[arg(long, conflicts_with = "no_minor_masses")]
    pub minor_masses: bool,
}

impl MinorMassArgs {
    /// Whether the model carries the link and cylinder masses.
    pub fn on(&self) -> bool {
        !self.no_minor_masses
    }
    pub fn options(&self) -> Options {
        Options {
            minor_masses: self.on(),
        }
    }
}

/// Which model to use and what it carries: shared by pose, forces and estimate.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelArgs {
    /// The model: `analytical` (closed-form triangles, body-by-body statics) or
    /// `numerical` (Newton constraint solver, virtual work).
    #[arg(long, value_enum, default_value_t = ModelKind::Analytical)]
    pub model: ModelKind,
    #[command(flatten)]
    pub masses: MinorMassArgs,
    /// Output format: a readable table with units, or JSON (SI units, angles in deg).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

impl ModelArgs {
    pub fn options(&self) -> Options {
        self.masses.options()
    }
}

/// A pose as printed (JSON keys carry their units).
#[derive(Debug, serde::Serialize)]
pub struct PoseOut {
    pub l1ex_m: f64,
    pub l2ex_m: f64,
    pub theta_boom_deg: f64,
    pub theta_bkt_deg: f64,
    pub bellcrank_rel_deg: f64,
    pub bucket_rel_deg: f64,
    /// Every point (x, z) in m, chassis frame.
    pub points: BTreeMap<&'static str, [f64; 2]>,
}

impl PoseOut {
    pub fn new(p: &Pose) -> PoseOut {
        PoseOut {
            l1ex_m: p.l1ex,
            l2ex_m: p.l2ex,
            theta_boom_deg: deg(p.theta_boom),
            theta_bkt_deg: deg(p.theta_bkt),
            bellcrank_rel_deg: deg(p.bellcrank_rel()),
            bucket_rel_deg: deg(p.bucket_rel()),
            points: p.points().iter().map(|(n, v)| (*n, [v.x, v.y])).collect(),
        }
    }

    /// The pose as a text table.
    pub fn text(&self) -> String {
        let mut s = String::new();
        s += &format!("lift extension L1ex          {:>10.4} m\n", self.l1ex_m);
        s += &format!("tilt extension L2ex          {:>10.4} m\n", self.l2ex_m);
        s += &format!(
            "boom angle theta_boom        {:>10.3} deg\n",
            self.theta_boom_deg
        );
        s += &format!(
            "bucket angle theta_bkt       {:>10.3} deg (0 = flat, + = curl)\n",
            self.theta_bkt_deg
        );
        s += &format!(
            "bellcrank angle to the boom  {:>10.3} deg\n",
            self.bellcrank_rel_deg
        );
        s += &format!(
            "bucket angle to the boom     {:>10.3} deg\n",
            self.bucket_rel_deg
        );
        s += "point        x [m]      z [m]\n";
        for name in crate::model::kinematics::POINT_NAMES {
            let p = self.points[name];
            s += &format!("{name:<6} {:>10.4} {:>10.4}\n", p[0], p[1]);
        }
        s
    }
}

/// Reactions as printed: `{"O": [fx, fz], ...}` in N.
pub fn reactions_out(r: &Reactions) -> BTreeMap<&'static str, [f64; 2]> {
    r.named().iter().map(|(n, v)| (*n, [v.x, v.y])).collect()
}

/// The reactions as a text table.
pub fn reactions_text(r: &Reactions) -> String {
    let mut s = String::from(
        "pin  (chassis-side body on bucket-side body)   Fx [N]        Fz [N]       |F| [N]\n",
    );
    let what = [
        "chassis -> boom",
        "chassis -> lift cylinders",
        "lift cylinders -> boom",
        "chassis -> tilt cylinder",
        "tilt cylinder -> bellcrank",
        "boom -> bellcrank",
        "bellcrank -> link",
        "link -> bucket",
        "boom -> bucket",
    ];
    for ((name, v), w) in r.named().iter().zip(what) {
        s += &format!(
            "{name:<4} {w:<40} {:>12.1} {:>12.1} {:>12.1}\n",
            v.x,
            v.y,
            v.norm()
        );
    }
    s
}

/// Forces as printed.
#[derive(Debug, serde::Serialize)]
pub struct ForcesOut {
    pub model: ModelKind,
    pub minor_masses: bool,
    pub lift_total_n: f64,
    pub lift_per_cylinder_n: f64,
    pub tilt_n: f64,
    pub link_tension_n: f64,
    pub external_force_n: [f64; 2],
    pub reactions: BTreeMap<&'static str, [f64; 2]>,
    pub pressures_bar: BTreeMap<&'static str, f64>,
    pub pose: PoseOut,
}

impl ForcesOut {
    pub fn new(
        m: &Machine,
        kind: ModelKind,
        opts: Options,
        pose: &Pose,
        f: &Forces,
        ext: Vec2,
    ) -> ForcesOut {
        let mut pressures_bar = BTreeMap::new();
        pressures_bar.insert("lift_piston", f.lift_holding_pressure(m) / 1e5);
        pressures_bar.insert("tilt_piston", f.tilt_holding_pressure(m) / 1e5);
        ForcesOut {
            model: kind,
            minor_masses: opts.minor_masses,
            lift_total_n: f.lift_total,
            lift_per_cylinder_n: f.lift_per_cylinder(m),
            tilt_n: f.tilt,
            link_tension_n: f.link_tension,
            external_force_n: [ext.x, ext.y],
            reactions: reactions_out(&f.reactions),
            pressures_bar,
            pose: PoseOut::new(pose),
        }
    }
}

/// An estimate as printed.
#[derive(Debug, serde::Serialize)]
pub struct EstimateOut {
    pub model: ModelKind,
    pub minor_masses: bool,
    pub lift_total_n: f64,
    pub tilt_n: f64,
    pub fx_n: f64,
    pub fz_n: f64,
    pub payload_kg: f64,
    /// sin of the angle between O->H and H->P; the estimate is singular at 0.
    pub obs: f64,
    pub link_tension_n: f64,
    pub reactions: BTreeMap<&'static str, [f64; 2]>,
    pub pose: PoseOut,
}

impl EstimateOut {
    pub fn new(
        m: &Machine,
        kind: ModelKind,
        opts: Options,
        pose: &Pose,
        lift_total: f64,
        tilt: f64,
        e: &Estimate,
    ) -> EstimateOut {
        EstimateOut {
            model: kind,
            minor_masses: opts.minor_masses,
            lift_total_n: lift_total,
            tilt_n: tilt,
            fx_n: e.force.x,
            fz_n: e.force.y,
            payload_kg: e.payload_kg(m),
            obs: e.obs,
            link_tension_n: e.link_tension,
            reactions: reactions_out(&e.reactions),
            pose: PoseOut::new(pose),
        }
    }
}

/// |obs| below which an estimate is flagged as ill-conditioned.
pub const OBS_WARN: f64 = 0.05;

/// How a log is read: channel map, calibration, sheet. Shared by every command
/// that reads field logs.
#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// Channel map (TOML). Default: `<log stem>.map.toml`, then `channels.toml`
    /// beside the log, then header names matching role names.
    #[arg(long, value_name = "MAP")]
    pub map: Option<std::path::PathBuf>,
    /// Sensor calibration (from `loadercal fit-sensors`). Default: `calibration.toml`
    /// beside the log, when the log holds sensor outputs (V, mA).
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<std::path::PathBuf>,
    /// Only this sheet (spreadsheets) or group (TDMS). Default: every one.
    #[arg(long, value_name = "NAME")]
    pub sheet: Option<String>,
    /// Keep sensor outputs outside the calibrated range (extrapolate) instead of
    /// treating them as blanks.
    #[arg(long)]
    pub allow_extrapolation: bool,
}

impl LogArgs {
    /// Reads `log` through the map and calibration; notes go to stderr unless quiet.
    pub fn load(
        &self,
        log: &std::path::Path,
        m: &Machine,
        g: &Global,
    ) -> anyhow::Result<crate::calibrate::Calibrated> {
        let opts = crate::calibrate::ApplyOptions {
            allow_extrapolation: self.allow_extrapolation,
            read: crate::log::ReadOptions {
                sheet: self.sheet.clone(),
                ..Default::default()
            },
        };
        let (cal, notes) = crate::calibrate::load_calibrated(
            log,
            self.map.as_deref(),
            self.calibration.as_deref(),
            m,
            &opts,
        )?;
        print_notes(&notes, g.quiet);
        Ok(cal)
    }
}

/// Prints a reader's or calibration's notes on stderr; `quiet` drops the
/// informational ones, never the warnings.
pub fn print_notes(notes: &[String], quiet: bool) {
    let notes: Vec<crate::console::Note> = notes
        .iter()
        .map(|n| crate::console::Note::from_text(n))
        .collect();
    crate::console::print_notes(&notes, quiet);
}

/// What counts as a steady-state (still) window. Shared by validate, fit-masses,
/// scale-test and payload.
#[derive(Debug, Clone, clap::Args)]
pub struct SteadyArgs {
    /// Largest extension rate, in m/s, that counts as still (both extensions).
    #[arg(value_parser = crate::limits::finite, long, value_name = "M/S", default_value_t = 0.005)]
    pub max_extension_rate: f64,
    /// Largest pressure rate, in bar/s, that counts as still (all four pressures).
    #[arg(value_parser = crate::limits::finite, long, value_name = "BAR/S", default_value_t = 5.0)]
    pub max_pressure_rate: f64,
    /// Length, in s, of the sliding window over which each rate is fitted as a
    /// least-squares slope (1 s = 21 samples at 20 Hz).
    #[arg(value_parser = crate::limits::finite, long, value_name = "S", default_value_t = 1.0)]
    pub fit_window: f64,
    /// Shortest still period, in s (last minus first time stamp), that counts as a window.
    #[arg(value_parser = crate::limits::finite, long, value_name = "S", default_value_t = 2.0)]
    pub min_duration: f64,
    /// Windows whose mean L1ex is below this, in m, are listed but left out (the
    /// bucket may rest on the ground).
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "M",
        default_value_t = 0.05,
        allow_negative_numbers = true
    )]
    pub min_l1ex: f64,
}

impl SteadyArgs {
    pub fn steady(&self) -> crate::analysis::steady::Options {
        crate::analysis::steady::Options {
            fit_window: self.fit_window,
            min_duration: self.min_duration,
        }
    }
    /// Pressure rate limit in Pa/s.
    pub fn max_pressure_rate_pa(&self) -> f64 {
        self.max_pressure_rate * 1e5
    }
}
