//! The fleet summary as text (stdout), CSV tables and a self-contained HTML page
//! (the figure `fleet.png` beside it). Numbers in kg, t, % and days, each column
//! naming its unit.

use std::fmt::Write as _;

use super::summary::Summary;

fn o(v: Option<f64>, digits: usize) -> String {
    v.map(|v| format!("{v:.digits$}")).unwrap_or_default()
}

/// The tables as CSV files (name, text).
pub fn csv_files(s: &Summary) -> Vec<(&'static str, String)> {
    let mut days = String::from("machine_id,date,lifts,moved_t,logs,failed_logs\n");
    for d in &s.days {
        let _ = writeln!(
            days,
            "{},{},{},{:.3},{},{}",
            d.machine_id, d.date, d.lifts, d.tonnes, d.logs, d.failed_logs
        );
    }
    let mut drift = String::from(
        "machine_id,logs,first_date,last_date,mean_empty_kg,slope_kg_per_day,change_kg,change_u_kg,empty_lifts,warning\n",
    );
    for d in &s.drift {
        let _ = writeln!(
            drift,
            "{},{},{},{},{:.2},{},{},{},{},{}",
            d.machine_id,
            d.logs,
            d.first_date,
            d.last_date,
            d.mean_empty_kg,
            o(d.slope_kg_per_day, 3),
            o(d.change_kg, 2),
            o(d.change_u_kg, 2),
            d.empty_lifts,
            d.warning.is_some()
        );
    }
    let mut tickets = String::from(
        "machine_id,time,ticket_truck,net_kg,log_path,truck,weighed_kg,weighed_u_kg,error_kg,error_pct\n",
    );
    for t in &s.tickets {
        let _ = writeln!(
            tickets,
            "{},{},{},{},{},{},{},{},{},{}",
            t.machine_id,
            t.time,
            t.ticket_truck,
            t.net_kg,
            t.log_path.as_deref().unwrap_or(""),
            t.truck.map(|v| v.to_string()).unwrap_or_default(),
            o(t.weighed_kg, 1),
            o(t.weighed_u_kg, 1),
            o(t.error_kg, 1),
            o(t.error_pct, 3)
        );
    }
    let mut out = String::from("machine_id,log_path,lift,payload_kg,payload_u_kg,why\n");
    for x in &s.outliers {
        let _ = writeln!(
            out,
            "{},{},{},{:.1},{:.1},\"{}\"",
            x.machine_id, x.log_path, x.lift, x.payload_kg, x.payload_u_kg, x.why
        );
    }
    vec![
        ("fleet-days.csv", days),
        ("fleet-drift.csv", drift),
        ("fleet-tickets.csv", tickets),
        ("fleet-outliers.csv", out),
    ]
}

/// The readable summary.
pub fn text(s: &Summary) -> String {
    let mut t = format!(
        "fleet {}{}: {} logs ({} failed), {} lifts, {:.3} t moved\n\n{:<14} {:<10} {:>6} {:>10} {:>5}\n",
        s.dataset,
        if crate::log::synthetic::of_name(&s.dataset).is_synthetic() {
            " (SYNTHETIC)"
        } else {
            ""
        },
        s.logs,
        s.failed_logs,
        s.lifts,
        s.tonnes,
        "machine_id",
        "date",
        "lifts",
        "moved [t]",
        "logs"
    );
    for d in &s.days {
        let _ = writeln!(
            t,
            "{:<14} {:<10} {:>6} {:>10.3} {:>5}",
            d.machine_id, d.date, d.lifts, d.tonnes, d.logs
        );
    }
    let matched = s.tickets.iter().filter(|x| x.error_kg.is_some()).count();
    let _ = writeln!(
        t,
        "\nscale tickets: {} ({matched} matched to a truck); error weighed - scale: mean {} %, sd {} %",
        s.tickets.len(),
        o(s.ticket_error_mean_pct, 3),
        o(s.ticket_error_sd_pct, 3)
    );
    let _ = writeln!(
        t,
        "\nempty-bucket drift (each log's empty level, a line over time):"
    );
    for d in &s.drift {
        let _ = writeln!(
            t,
            "  {:<14} {} logs {}..{}: mean {:.1} kg, change {} kg +- {} kg{}",
            d.machine_id,
            d.logs,
            d.first_date,
            d.last_date,
            d.mean_empty_kg,
            o(d.change_kg, 1),
            o(d.change_u_kg, 1),
            d.warning
                .as_ref()
                .map(|w| format!("\n    WARNING: {w}"))
                .unwrap_or_default()
        );
    }
    let _ = writeln!(t, "\noutlier lifts: {}", s.outliers.len());
    for x in s.outliers.iter().take(20) {
        let _ = writeln!(
            t,
            "  {} {} lift {}: {}",
            x.machine_id, x.log_path, x.lift, x.why
        );
    }
    t
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The HTML page: the text summary, the figure and the tables.
pub fn html(s: &Summary, title: &str) -> String {
    let mut h = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>body{{font-family:sans-serif;max-width:1100px;margin:1em auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}}img{{max-width:100%}}</style></head><body>\n<h1>{t}</h1>\n<pre>{}</pre>\n<img src=\"fleet.png\" alt=\"tonnes per day, ticket errors, empty-bucket drift\">\n",
        esc(&text(s)),
        t = esc(title)
    );
    for (name, csv) in csv_files(s) {
        let _ = write!(h, "<h2>{name}</h2>\n<table>\n");
        for (i, line) in csv.lines().enumerate() {
            let cell = if i == 0 { "th" } else { "td" };
            h += "<tr>";
            for c in line.split(',') {
                let _ = write!(h, "<{cell}>{}</{cell}>", esc(c.trim_matches('"')));
            }
            h += "</tr>\n";
        }
        h += "</table>\n";
    }
    h + "</body></html>\n"
}
