//! The report's pages: `index.html` (summary of the checks, the steps) and one page
//! per step (`<step>.html`: its command, messages, figures and tables made from its
//! JSON). Templates are compiled in (`templates/`), CSS is inline, figures are the
//! PNG files the steps wrote, referenced by relative paths. Everything that comes
//! from the data is HTML-escaped.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value as Json;

use super::Report;
use super::checks::{Check, Verdict};
use super::run::{RunOutcome, RunStatus, StepOutcome};

const PAGE: &str = include_str!("templates/page.html");
const STYLE: &str = include_str!("templates/style.css");

/// Largest number of rows shown of one JSON array (the rest is in report.json).
const MAX_ROWS: usize = 200;

pub use crate::table::esc;

/// A relative path as a URL (each byte outside the unreserved set percent-encoded),
/// escaped for an attribute.
pub fn href(path: &str) -> String {
    let mut o = String::new();
    for b in path.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            o.push(b as char);
        } else {
            let _ = write!(o, "%{b:02X}");
        }
    }
    esc(&o)
}

/// A number for a table: six significant digits, exponent form when very large or small.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e7).contains(&a) {
        return format!("{v:.4e}");
    }
    let mag = a.log10().floor() as i32;
    let d = (5 - mag).clamp(0, 9) as usize;
    let s = format!("{v:.d$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn json_scalar(v: &Json) -> String {
    match v {
        Json::Null => "–".into(),
        Json::Bool(b) => b.to_string(),
        Json::Number(n) => {
            if n.is_f64() {
                num(n.as_f64().unwrap_or(f64::NAN))
            } else {
                n.to_string()
            }
        }
        Json::String(s) => s.clone(),
        Json::Array(a) => {
            if a.is_empty() {
                "none".into()
            } else if a.len() <= 12 {
                a.iter().map(json_scalar).collect::<Vec<_>>().join(", ")
            } else {
                format!("[{} values]", a.len())
            }
        }
        Json::Object(m) => m
            .iter()
            .map(|(k, v)| format!("{k}: {}", json_scalar(v)))
            .collect::<Vec<_>>()
            .join("; "),
    }
}

fn is_num(v: &Json) -> bool {
    v.is_number()
}

fn cell(v: &Json) -> String {
    if is_num(v) {
        format!("<td class=\"num\">{}</td>", esc(&json_scalar(v)))
    } else {
        format!("<td>{}</td>", esc(&json_scalar(v)))
    }
}

/// Collects the key/value rows (scalars, flattened objects) and the tables (arrays of
/// objects, matrices) of a JSON value.
fn collect<'a>(
    prefix: &str,
    v: &'a Json,
    rows: &mut Vec<(String, &'a Json)>,
    tables: &mut Vec<(String, &'a Vec<Json>)>,
) {
    match v {
        Json::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                collect(&key, x, rows, tables);
            }
        }
        Json::Array(a) if a.iter().any(|x| x.is_object() || x.is_array()) => {
            tables.push((prefix.to_string(), a));
        }
        _ => rows.push((prefix.to_string(), v)),
    }
}

fn table_of_array(name: &str, a: &[Json]) -> String {
    let mut s = format!("<h3>{}</h3>\n<div class=\"scroll\"><table>\n", esc(name));
    if a.iter().all(|x| x.is_array()) {
        // A matrix.
        for row in a.iter().take(MAX_ROWS) {
            s.push_str("<tr>");
            for x in row.as_array().into_iter().flatten() {
                s.push_str(&cell(x));
            }
            s.push_str("</tr>\n");
        }
    } else {
        let mut cols: Vec<&str> = Vec::new();
        for x in a {
            if let Json::Object(m) = x {
                for k in m.keys() {
                    if !cols.contains(&k.as_str()) {
                        cols.push(k);
                    }
                }
            }
        }
        s.push_str("<tr>");
        for c in &cols {
            let _ = write!(s, "<th>{}</th>", esc(c));
        }
        s.push_str("</tr>\n");
        for x in a.iter().take(MAX_ROWS) {
            s.push_str("<tr>");
            match x {
                Json::Object(m) => {
                    for c in &cols {
                        s.push_str(&cell(m.get(*c).unwrap_or(&Json::Null)));
                    }
                }
                other => {
                    let _ = write!(
                        s,
                        "<td colspan=\"{}\">{}</td>",
                        cols.len().max(1),
                        esc(&json_scalar(other))
                    );
                }
            }
            s.push_str("</tr>\n");
        }
    }
    s.push_str("</table></div>\n");
    if a.len() > MAX_ROWS {
        let _ = writeln!(
            s,
            "<p class=\"note\">{} more rows in report.json.</p>",
            a.len() - MAX_ROWS
        );
    }
    s
}

/// The tables of one run's JSON.
fn json_tables(v: &Json) -> String {
    let mut rows = Vec::new();
    let mut tables = Vec::new();
    collect("", v, &mut rows, &mut tables);
    let mut s = String::new();
    if !rows.is_empty() {
        s.push_str("<h3>Results</h3>\n<div class=\"scroll\"><table>\n<tr><th>key</th><th>value</th></tr>\n");
        for (k, x) in &rows {
            let _ = writeln!(s, "<tr><td><code>{}</code></td>{}</tr>", esc(k), cell(x));
        }
        s.push_str("</table></div>\n");
    }
    for (k, a) in tables {
        s.push_str(&table_of_array(&k, a));
    }
    s
}

pub(super) fn status_badge(st: &RunStatus) -> &'static str {
    match st {
        RunStatus::Ok => "<span class=\"badge ok\">ok</span>",
        RunStatus::CheckFailed => {
            "<span class=\"badge check-failed\">ran; its own check failed (exit 1)</span>"
        }
        RunStatus::Failed => "<span class=\"badge failed\">failed</span>",
        RunStatus::Skipped => "<span class=\"badge skipped\">skipped</span>",
    }
}

pub(super) fn verdict_badge(v: Verdict) -> &'static str {
    match v {
        Verdict::Pass => "<span class=\"badge pass\">pass</span>",
        Verdict::Fail => "<span class=\"badge fail\">FAIL</span>",
        Verdict::Info => "<span class=\"badge info\">info</span>",
        Verdict::NotRun => "<span class=\"badge not-run\">not run</span>",
    }
}

fn nav(r: &Report, here: &str) -> String {
    let mut s = String::new();
    let link = |s: &mut String, page: &str, text: &str| {
        let class = if page == here { " class=\"here\"" } else { "" };
        let _ = write!(s, "<a href=\"{}\"{class}>{}</a>", href(page), esc(text));
    };
    link(&mut s, "index.html", "Summary");
    for st in &r.steps {
        link(&mut s, &st.page, st.step);
    }
    s
}

pub(super) fn page(r: &Report, here: &str, title: &str, body: &str) -> String {
    let banner = if r.synthetic {
        "<div class=\"synthetic\">SYNTHETIC DATA: the inputs of this campaign were generated, not measured. No number on this page is a measurement.</div>\n"
    } else {
        ""
    };
    let full_title = format!("{} · {}", title, r.title);
    // Replace the placeholders of the template in one pass, so text from the data
    // that looks like a placeholder stays as it is.
    let mut out = String::with_capacity(PAGE.len() + body.len() + STYLE.len());
    let mut rest = PAGE;
    while let Some(i) = rest.find("{{") {
        out.push_str(&rest[..i]);
        let after = &rest[i + 2..];
        let Some(j) = after.find("}}") else {
            out.push_str(&rest[i..]);
            rest = "";
            break;
        };
        match &after[..j] {
            "title" => out.push_str(&esc(&full_title)),
            "style" => out.push_str(STYLE),
            "banner" => out.push_str(banner),
            "nav" => out.push_str(&nav(r, here)),
            "heading" => out.push_str(&esc(title)),
            "body" => out.push_str(body),
            "version" => out.push_str(env!("CARGO_PKG_VERSION")),
            other => {
                out.push_str("{{");
                out.push_str(other);
                out.push_str("}}");
            }
        }
        rest = &after[j + 2..];
    }
    out.push_str(rest);
    out
}

fn run_section(r: &RunOutcome) -> String {
    let mut b = String::new();
    let _ = writeln!(
        b,
        "<h2>{} {}</h2>",
        esc(&r.spec.label),
        status_badge(&r.status)
    );
    let cmd = std::iter::once("loadercal".to_string())
        .chain(r.spec.args.iter().cloned())
        .collect::<Vec<_>>()
        .join(" ");
    let _ = writeln!(
        b,
        "<p class=\"note\">Run in the report folder: <code>{}</code></p>",
        esc(&cmd)
    );
    if let Some(n) = &r.spec.note {
        let _ = writeln!(b, "<p class=\"note\">{}</p>", esc(n));
    }
    if let Some(why) = &r.skipped_because {
        let _ = writeln!(b, "<pre class=\"error\">skipped: {}</pre>", esc(why));
    }
    if !r.stderr.trim().is_empty() {
        let class = if r.status == RunStatus::Failed {
            " class=\"error\""
        } else {
            ""
        };
        let _ = writeln!(
            b,
            "<h3>Messages</h3>\n<pre{class}>{}</pre>",
            esc(r.stderr.trim_end())
        );
    }
    let pngs: Vec<&String> = r.files.iter().filter(|f| f.ends_with(".png")).collect();
    if !pngs.is_empty() {
        b.push_str("<h3>Figures</h3>\n");
        for p in pngs {
            let svg = format!("{}.svg", p.trim_end_matches(".png"));
            let svg_link = if r.files.contains(&svg) {
                format!(" · <a href=\"{}\">SVG</a>", href(&svg))
            } else {
                String::new()
            };
            let _ = writeln!(
                b,
                "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}{svg_link}</figcaption></figure>",
                href(p),
                esc(p),
                esc(p)
            );
        }
    }
    let data: Vec<&String> = r
        .files
        .iter()
        .filter(|f| !f.ends_with(".png") && !f.ends_with(".svg"))
        .chain(r.json_file.iter())
        .collect();
    if !data.is_empty() {
        b.push_str("<h3>Files</h3>\n<p>");
        let links: Vec<String> = data
            .iter()
            .map(|f| format!("<a href=\"{}\">{}</a>", href(f), esc(f)))
            .collect();
        b.push_str(&links.join(" · "));
        b.push_str("</p>\n");
    }
    if !r.json.is_null() {
        b.push_str(&json_tables(&r.json));
    }
    b
}

fn step_page(r: &Report, st: &StepOutcome) -> String {
    let mut b = String::new();
    let mine: Vec<&Check> = r.checks.iter().filter(|c| c.step == st.step).collect();
    if !mine.is_empty() {
        let mine = super::index::failing_first(mine.into_iter());
        b.push_str("<h2>Checks</h2>\n");
        b.push_str(&super::index::checks_table(r, &mine, "").to_html());
    }
    for run in &st.runs {
        b.push_str(&run_section(run));
    }
    page(r, &st.page, st.title, &b)
}

/// Writes index.html and every step page into `out`.
pub fn write_all(r: &Report, out: &Path) -> anyhow::Result<()> {
    crate::output::write_atomic(
        &out.join("index.html"),
        super::index::index_page(r).as_bytes(),
    )?;
    for st in &r.steps {
        crate::output::write_atomic(&out.join(&st.page), step_page(r, st).as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_from_the_data_is_escaped() {
        assert_eq!(
            esc("<b>\"a\" & 'b'</b>"),
            "&lt;b&gt;&quot;a&quot; &amp; &#39;b&#39;&lt;/b&gt;"
        );
        assert_eq!(href("a b/c#.png"), "a%20b/c%23.png");
    }

    #[test]
    fn numbers_keep_six_significant_digits() {
        assert_eq!(num(697.6255439814961), "697.626");
        assert_eq!(num(0.1450631643), "0.145063");
        assert_eq!(num(42445.304030109975), "42445.3");
        assert_eq!(num(2.0), "2");
        assert_eq!(num(5.82e-11), "5.8200e-11");
    }
}
