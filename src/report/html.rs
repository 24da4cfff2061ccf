//! The report's pages: `index.html` (summary of the checks, the steps) and one page
//! per step (`<step>.html`: its command, messages, figures and tables made from its
//! JSON). Templates are compiled in (`templates/`), CSS is inline, figures are the
//! PNG files the steps wrote, referenced by relative paths. Everything that comes
//! from the data is HTML-escaped.

use std::fmt::Write as _;
use std::path::Path;

use super::Report;
use super::checks::{Check, Verdict};
use super::run::{RunOutcome, RunStatus, StepOutcome};

const PAGE: &str = include_str!("templates/page.html");
const STYLE: &str = include_str!("templates/style.css");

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

/// The time-series check plots (`*time-series.png`) other runs drew of the logs a
/// run reads (a log named in its command line whose stem is another run's key),
/// first found in step order; none for a run that draws its own.
fn log_figures(rep: &Report, run: &RunOutcome) -> Vec<String> {
    let own = |f: &String| f.ends_with("time-series.png");
    if run.files.iter().any(own) {
        return Vec::new();
    }
    let mut out: Vec<String> = Vec::new();
    for a in &run.spec.args {
        let p = Path::new(a);
        if p.extension().is_none() {
            continue;
        }
        let Some(stem) = p.file_stem().map(|x| x.to_string_lossy()) else {
            continue;
        };
        let found = rep
            .steps
            .iter()
            .flat_map(|s| &s.runs)
            .filter(|o| o.spec.key == stem)
            .find_map(|o| o.files.iter().find(|f| own(f)));
        if let Some(f) = found
            && !out.contains(f)
        {
            out.push(f.clone());
        }
    }
    out
}

/// A run's command line as the pages print it: each path into the campaign's folder
/// (`campaign_dir`, relative to the report folder) as `$CAMPAIGN/...`, so the line
/// reads the same wherever the report was written.
pub fn shown_args(args: &[String], campaign_dir: &str) -> Vec<String> {
    let dir = campaign_dir.trim_end_matches('/');
    args.iter()
        .map(|a| {
            if dir.is_empty() || dir == "." {
                return a.clone();
            }
            match a.strip_prefix(dir) {
                Some("") => "$CAMPAIGN".to_string(),
                Some(rest) if rest.starts_with('/') => format!("$CAMPAIGN{rest}"),
                _ => a.clone(),
            }
        })
        .collect()
}

fn run_section(rep: &Report, step: &str, r: &RunOutcome) -> String {
    let mut b = String::new();
    let _ = writeln!(
        b,
        "<h2>{} {}</h2>",
        esc(&r.spec.label),
        status_badge(&r.status)
    );
    let cmd = std::iter::once("loadercal".to_string())
        .chain(shown_args(&r.spec.args, &rep.campaign_dir))
        .collect::<Vec<_>>()
        .join(" ");
    let _ = writeln!(
        b,
        "<p class=\"note\">Run in the report folder, <code>$CAMPAIGN</code> the campaign's folder: <code>{}</code></p>",
        esc(&cmd)
    );
    if let Some(n) = &r.spec.note {
        let _ = writeln!(b, "<p class=\"note\">{}</p>", esc(n));
    }
    b.push_str(&super::settings::html(&rep.commands, &r.spec.args));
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
    // The step's own figures first, the logs' check plots after them.
    let mut pngs: Vec<&String> = r.files.iter().filter(|f| f.ends_with(".png")).collect();
    pngs.sort_by_key(|f| f.ends_with("time-series.png"));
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
    let checks = log_figures(rep, r);
    if !checks.is_empty() {
        b.push_str("<p>The logs against time (time-series check plots, on the page of the step that drew them): ");
        let links: Vec<String> = checks
            .iter()
            .map(|f| format!("<a href=\"{}\">{}</a>", href(f), esc(f)))
            .collect();
        b.push_str(&links.join(" · "));
        b.push_str("</p>\n");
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
    // The dynamics runs show their own tables; the other steps' runs their
    // purpose-built tables with every number of the JSON folded below, or (a step
    // without them) the JSON's tables open.
    match super::steps::dynamics::own_tables(r.result.as_ref()) {
        Some(tables) => tables.iter().for_each(|t| b.push_str(&t.to_html())),
        None => match super::run_tables::tables(step, &r.json) {
            Some(tables) => {
                tables.iter().for_each(|t| b.push_str(&t.to_html()));
                b.push_str(
                    "<details class=\"all-numbers\"><summary>Every number of this run (its JSON as tables)</summary>\n",
                );
                b.push_str(&super::json_tables::json_tables(&r.json));
                b.push_str("</details>\n");
            }
            None if !r.json.is_null() => {
                b.push_str(&super::json_tables::json_tables(&r.json));
            }
            None => {}
        },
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
    for t in super::step_tables::tables(r, st) {
        b.push_str(&t.to_html());
    }
    for run in &st.runs {
        b.push_str(&run_section(r, st.step, run));
    }
    page(r, &st.page, st.title, &b)
}

/// Writes index.html, every step page and report.xlsx into `out`.
pub fn write_all(r: &Report, out: &Path) -> anyhow::Result<()> {
    crate::output::write_atomic(
        &out.join("index.html"),
        super::index::index_page(r).as_bytes(),
    )?;
    for st in &r.steps {
        crate::output::write_atomic(&out.join(&st.page), step_page(r, st).as_bytes())?;
    }
    super::xlsx::write(r, out)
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

    #[test]
    fn command_lines_name_campaign_files_from_the_campaigns_folder() {
        let args: Vec<String> = [
            "payload",
            "../../data/demo/cycles.csv",
            "../../data/demo-b/x.csv",
            "--calibration",
            "calibration.toml",
            "--out",
            "payload/cycles",
        ]
        .map(String::from)
        .to_vec();
        // The report at reports/demo, the campaign in data/demo: only paths into
        // data/demo change; a sibling folder whose name starts alike does not.
        assert_eq!(
            shown_args(&args, "../../data/demo"),
            [
                "payload",
                "$CAMPAIGN/cycles.csv",
                "../../data/demo-b/x.csv",
                "--calibration",
                "calibration.toml",
                "--out",
                "payload/cycles"
            ]
        );
        assert_eq!(shown_args(&args, "."), args);
    }
}
