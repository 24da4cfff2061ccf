//! The report's layout in headless Chromium at 1400 px (issue 17, "Done when"): body
//! text at least 12 CSS px, figure text at least 11 px, the headline section first,
//! and the field checks failures first. The page is measured by a script added to a
//! copy of it (`<page>.measure.html` beside it, so its relative images load), whose
//! result Chromium's `--dump-dom` prints.
//!
//! Figure text: the PNG is drawn at `PNG_SCALE` device pixels per logical pixel with
//! its smallest text (tick labels) `TICK_PX` logical pixels high, so on the page that
//! text is TICK_PX * PNG_SCALE * shown width / PNG width CSS px.
//!
//! Without Chromium the checks are skipped, except under CI (`CI` set), where a
//! missing Chromium fails: `.ci/run` installs it.

use std::path::{Path, PathBuf};

use serde_json::Value as Json;

const MEASURE_JS: &str = r#"
window.addEventListener('load', () => {
  const out = {};
  let min = 1e9, at = '';
  const w = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  while (w.nextNode()) {
    const n = w.currentNode;
    if (!n.textContent.trim()) continue;
    const el = n.parentElement;
    const r = el.getBoundingClientRect();
    if (r.width === 0 && r.height === 0) continue;
    const fs = parseFloat(getComputedStyle(el).fontSize);
    if (fs < min) { min = fs; at = el.tagName + ': ' + n.textContent.trim().slice(0, 60); }
  }
  out.min_text_px = min;
  out.min_text_at = at;
  out.viewport_px = window.innerWidth;
  out.images = [...document.images].map(i => ({src: i.getAttribute('src'),
    natural_px: i.naturalWidth, shown_px: i.getBoundingClientRect().width}));
  out.sections = [...document.querySelectorAll('main section[id]')].map(s => s.id);
  const h2 = document.querySelector('main h2');
  out.first_section = (h2 && h2.closest('section')) ? h2.closest('section').id : '';
  out.field_rows = [...document.querySelectorAll('#field-checks > .scroll tr[class]')]
    .map(t => t.className);
  const pre = document.createElement('pre');
  pre.id = 'measured';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
"#;

/// Chromium, or None (skip) outside CI; under CI a missing Chromium is a failure.
pub fn chromium() -> Option<PathBuf> {
    let found = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists());
    if found.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but Chromium is missing (.ci/run installs the Debian package `chromium`)"
        );
        eprintln!("note: Chromium is absent; the layout check is skipped");
    }
    found
}

/// Renders `page` at 1400 px and returns what the script measured.
pub fn measure(chromium: &Path, page: &Path, tmp: &Path) -> Json {
    let html = std::fs::read_to_string(page).unwrap();
    let html = html.replace("</body>", &format!("<script>{MEASURE_JS}</script></body>"));
    let copy = page.with_extension("measure.html");
    std::fs::write(&copy, html).unwrap();
    let o = std::process::Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--window-size=1400,1000",
            "--virtual-time-budget=10000",
            "--dump-dom",
        ])
        .arg(format!(
            "--user-data-dir={}",
            tmp.join("chromium-layout").display()
        ))
        .arg(format!("file://{}", copy.display()))
        .output()
        .expect("chromium runs");
    std::fs::remove_file(&copy).unwrap();
    let dom = String::from_utf8_lossy(&o.stdout);
    let start = dom
        .find("<pre id=\"measured\">")
        .unwrap_or_else(|| panic!("no measurement: {}", String::from_utf8_lossy(&o.stderr)))
        + "<pre id=\"measured\">".len();
    let end = start + dom[start..].find("</pre>").unwrap();
    let text = dom[start..end]
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

/// Body text >= 12 CSS px and every figure's smallest text >= 11 px at 1400 px; the
/// headline section first. Returns the measurement.
pub fn assert_readable(m: &Json) {
    assert_eq!(m["viewport_px"], 1400, "{m}");
    let min = m["min_text_px"].as_f64().unwrap();
    assert!(
        min >= 12.0,
        "smallest text {min} px at {}",
        m["min_text_at"]
    );
    let scale = loadercal::plot::PNG_SCALE as f64;
    for i in m["images"].as_array().unwrap() {
        let (natural, shown) = (
            i["natural_px"].as_f64().unwrap(),
            i["shown_px"].as_f64().unwrap(),
        );
        assert!(natural > 0.0, "{i}: the image did not load");
        let text_px = loadercal::plot::TICK_PX * scale * shown / natural;
        assert!(
            text_px >= 11.0,
            "{i}: figure text {text_px:.1} px on the page"
        );
    }
}

/// The index of a campaign whose checks pass and fail: the headline section comes
/// first, and a check that fails a tightened tolerance (the nominal machine's
/// validate RMS, about 3.2 kN per cylinder on the demo lift sweep, against 1 kN)
/// is listed before the fit-sensors checks that pass, although its step runs later.
#[test]
fn index_at_1400_px_is_readable_headline_first_failures_first() {
    let Some(chromium) = chromium() else { return };
    let t = crate::util::tempdir();
    let demo = crate::util::root().join("data/demo");
    let campaign = t.path().join("field.toml");
    std::fs::write(
        &campaign,
        format!(
            "schema = 1\nsynthetic = true\n[fit_sensors]\nsession = {:?}\n[validate]\nlogs = [{:?}]\n[tolerances]\nsensor_fit_rms_deg = 0.5\nvalidate_rms_n = {{ analytical = 1000.0 }}\n",
            demo.join("sensor-calibration-synthetic.xlsx").to_str().unwrap(),
            demo.join("lift-synthetic.xlsx").to_str().unwrap(),
        ),
    )
    .unwrap();
    crate::util::run_expect(
        t.path(),
        &[
            "report",
            campaign.to_str().unwrap(),
            "--out",
            "r",
            "--quiet",
        ],
        1,
    );
    let m = measure(&chromium, &t.path().join("r/index.html"), t.path());
    assert_readable(&m);
    assert_eq!(m["first_section"], "headline", "{m}");
    assert_eq!(m["sections"][0], "headline", "{m}");
    let rows: Vec<&str> = m["field_rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    assert_eq!(rows, ["fail", "pass", "pass"], "{m}");
}
