//! The outputs of a pile simulation ([`Run`]): the JSON summary (its struct), the
//! summary for a person (text) and the per-sample series (pile-simulation.csv).
//! `loadercal pile` writes them; nothing here reads or writes a file.

use std::fmt::Write as _;

use serde::Serialize;

use super::{Params, Run, Span, Summary};

/// The JSON summary: the model's numbers and the files written.
#[derive(Serialize)]
pub struct JsonOut<'a> {
    #[serde(flatten)]
    pub summary: &'a Summary,
    pub files: Vec<String>,
}

/// The per-sample series as CSV (headers with units).
pub fn series_csv(r: &Run) -> String {
    let mut s = String::from(
        "t [s],x [m],z [m],tilt [rad],surface z [m],H [m],kappa [rad],xdot [m/s],sliding,F1 Bekker [N],\
         F1 empirical [N],area [m^2],M [kg],F3 [N],F4 [N],F5 [N],phase\n",
    );
    for k in 0..r.t.len() {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.t[k],
            r.x[k],
            r.z[k],
            r.tilt[k],
            r.surface[k],
            r.h[k],
            r.kappa[k],
            r.xdot[k],
            u8::from(r.sliding[k]),
            r.f1_bekker[k],
            r.f1_empirical[k],
            r.area[k],
            r.mass[k],
            r.f3[k],
            r.f4[k],
            r.f5[k],
            r.phase[k].label()
        );
    }
    s
}

/// The summary for a person: the phases, every force's peak, the payload check.
pub fn text_summary(p: &Params, s: &Summary) -> String {
    let kn = |v: f64| v / 1e3;
    let span = |name: &str, sp: &Option<Span>| match sp {
        Some(sp) => format!("{name} {:.3} .. {:.3} s", sp.start_s, sp.end_s),
        None => format!("{name} (none)"),
    };
    let mut t = String::new();
    let _ = writeln!(t, "parameters: {}", s.params);
    let _ = writeln!(
        t,
        "trajectory: {} ({} samples, {:.3} s)",
        s.trajectory, s.samples, s.duration_s
    );
    let _ = writeln!(
        t,
        "in the pile:        {:.3} .. {:.3} s",
        s.entry_t_s, s.exit_t_s
    );
    let _ = writeln!(
        t,
        "phases:             {}, {}, {}",
        span("crowding", &s.phases.crowding),
        span("filling", &s.phases.filling),
        span("rollback", &s.phases.rollback)
    );
    let _ = writeln!(
        t,
        "sinkage depth H:    max {:.4} m at t = {:.3} s",
        s.h_max_m, s.h_max_t_s
    );
    let _ = writeln!(
        t,
        "F1 Bekker:          peak {:.2} kN at t = {:.3} s",
        kn(s.f1_bekker_peak_n),
        s.f1_bekker_peak_t_s
    );
    let _ = writeln!(
        t,
        "F1 empirical:       K = {:.4} (tuned to Bekker's peak); peak {:.2} kN at t = {:.3} s",
        s.f1_empirical_k,
        kn(s.f1_empirical_peak_n),
        s.f1_empirical_peak_t_s
    );
    let _ = writeln!(
        t,
        "F3 = M g at the end: {:.2} kN (M = {:.1} kg)",
        kn(s.f3_final_n),
        s.mass_final_kg
    );
    let _ = writeln!(
        t,
        "F4 (sliding):       peak {:.2} kN at t = {:.3} s",
        kn(s.f4_peak_n),
        s.f4_peak_t_s
    );
    let _ = writeln!(
        t,
        "F5 (passive):       peak {:.2} kN at t = {:.3} s (K_p = {:.4})",
        kn(s.f5_peak_n),
        s.f5_peak_t_s,
        s.k_p
    );
    let _ = writeln!(
        t,
        "payload check:      area {:.6} m^2 x width {} m x rho {} kg/m^3 x g {} m/s^2 = {:.2} kN (volume {:.4} m^3)",
        s.area_m2,
        p.width,
        p.density,
        p.gravity,
        kn(s.payload_check_n),
        s.volume_m3
    );
    let _ = writeln!(
        t,
        "                    F3 at the end {:.2} kN: relative difference {:.3e} (tolerance {}): {}",
        kn(s.f3_final_n),
        s.payload_check_rel_diff,
        s.payload_check_rel_tolerance,
        if s.payload_check_ok { "ok" } else { "FAILED" }
    );
    t
}
