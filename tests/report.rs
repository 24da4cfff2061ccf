//! `loadercal report`: the demo campaign's report (pages, images, numbers from the
//! steps' own JSON, determinism, a render in headless Chromium when installed), exit
//! status 1 for a check that fails its tolerance, failed steps on their page.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value as Json;

use crate::util::{root, run_expect, tempdir};

/// Every file under `dir`, relative, with its bytes.
pub(crate) fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// The values of every `attr="..."` in `html`, percent-decoded.
fn attrs(html: &str, attr: &str) -> Vec<String> {
    let pat = format!("{attr}=\"");
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find(&pat) {
        let after = &rest[i + pat.len()..];
        let end = after.find('"').unwrap();
        let raw = after[..end].replace("&amp;", "&");
        let bytes = raw.as_bytes();
        let mut dec = Vec::new();
        let mut k = 0;
        while k < bytes.len() {
            if bytes[k] == b'%' && k + 2 < bytes.len() {
                let h = std::str::from_utf8(&bytes[k + 1..k + 3]).unwrap();
                dec.push(u8::from_str_radix(h, 16).unwrap());
                k += 3;
            } else {
                dec.push(bytes[k]);
                k += 1;
            }
        }
        out.push(String::from_utf8(dec).unwrap());
        rest = &after[end..];
    }
    out
}

fn read_json(p: &Path) -> Json {
    serde_json::from_slice(&std::fs::read(p).unwrap())
        .unwrap_or_else(|e| panic!("{}: not JSON: {e}", p.display()))
}

/// The largest number at `pointers` in `j`.
fn max_at(j: &Json, pointers: &[Json]) -> Option<f64> {
    let mut best: Option<f64> = None;
    for p in pointers {
        let v = j.pointer(p.as_str().unwrap())?.as_f64()?;
        best = Some(best.map_or(v, |b| b.max(v)));
    }
    best
}

/// The demo report into `out`, with `SOURCE_DATE_EPOCH` = 1700000000.
fn demo_report(out: &Path) -> Json {
    let campaign = root().join("data/demo/campaign.toml");
    let o = crate::util::bin()
        .current_dir(root())
        .env("SOURCE_DATE_EPOCH", "1700000000")
        .args([
            "report",
            campaign.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        o.stderr.is_empty(),
        "--quiet prints nothing on stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    read_json(&out.join("report.json"))
}

/// Builds the demo report twice and checks pages, images, numbers and bytes.
#[test]
fn demo_report_pages_images_numbers_and_identical_reruns() {
    let t1 = tempdir();
    let t2 = tempdir();
    let out = t1.path().join("report");
    let inputs_before = (
        tree(&root().join("data/demo")),
        tree(&root().join("calibrations")),
    );
    let rep = demo_report(&out);
    // Never writes into an input folder or under calibrations/.
    let inputs_after = (
        tree(&root().join("data/demo")),
        tree(&root().join("calibrations")),
    );
    assert!(
        inputs_before == inputs_after,
        "data/demo or calibrations/ changed"
    );
    let steps = rep["steps"].as_array().unwrap();
    let ids: Vec<&str> = steps.iter().map(|s| s["step"].as_str().unwrap()).collect();
    // The demo campaign names every step.
    assert_eq!(
        ids,
        [
            "fit-sensors",
            "validate",
            "fit-masses",
            "validate-corrected",
            "scale-test",
            "dynamics",
            "payload",
            "compare-models",
            "pile",
            "chassis"
        ]
    );
    assert_eq!(rep["synthetic"], true);
    for s in steps {
        for r in s["runs"].as_array().unwrap() {
            assert_eq!(
                r["status"], "ok",
                "{} {}: {}",
                s["step"], r["key"], r["stderr"]
            );
        }
    }
    assert_eq!(rep["totals"]["checks_failed"], 0);
    // Nothing outside the report folder: the calibration and the corrected machine are
    // inside it.
    assert!(out.join("calibration.toml").is_file());
    assert!(out.join("corrected-machine.toml").is_file());

    // Every page exists, says SYNTHETIC, needs no network, holds no absolute path, and
    // every file it references exists.
    let mut pages = vec!["index.html".to_string()];
    pages.extend(
        steps
            .iter()
            .map(|s| s["page"].as_str().unwrap().to_string()),
    );
    let mut images = 0;
    for page in &pages {
        let html =
            std::fs::read_to_string(out.join(page)).unwrap_or_else(|e| panic!("{page}: {e}"));
        assert!(html.contains("SYNTHETIC DATA"), "{page} says SYNTHETIC");
        assert!(
            !html.contains(out.to_str().unwrap()),
            "{page}: absolute path"
        );
        let root = root();
        for before in [" ", ">", "\""] {
            let abs = format!("{before}{}", root.display());
            assert!(!html.contains(&abs), "{page}: absolute path {abs}");
        }
        for src in attrs(&html, "src") {
            assert!(!src.contains("://"), "{page}: network reference {src}");
            assert!(!src.starts_with('/'), "{page}: absolute path {src}");
            assert!(out.join(&src).is_file(), "{page}: image {src} is missing");
            if src.ends_with(".png") {
                images += 1;
            }
        }
        for h in attrs(&html, "href") {
            assert!(!h.contains("://"), "{page}: network reference {h}");
            assert!(!h.starts_with('/'), "{page}: absolute path {h}");
            assert!(out.join(&h).exists(), "{page}: link {h} is missing");
        }
    }
    // Issue 17: the validate figures say the machine's state in their file names
    // (the second pass runs on the machine fit-masses corrected).
    for (step, state) in [("validate", "nominal"), ("validate-corrected", "corrected")] {
        let s = steps.iter().find(|s| s["step"] == step).unwrap();
        let page = std::fs::read_to_string(out.join(s["page"].as_str().unwrap())).unwrap();
        let srcs = attrs(&page, "src");
        for test in ["lift", "tilt"] {
            let want = format!("{test}-forces-{state}.png");
            assert!(srcs.iter().any(|x| x.ends_with(&want)), "{step}: no {want}");
        }
    }
    // The scale test leads with its rows as a table with labelled columns and units.
    let scale = std::fs::read_to_string(out.join("scale-test.html")).unwrap();
    assert!(
        scale.contains("Scale test: each estimator against the truck scale")
            && scale.contains("% of reading"),
        "scale-test.html has no table of its rows"
    );
    // Each step wrote at least one figure, shown on its page.
    for s in steps {
        let page = std::fs::read_to_string(out.join(s["page"].as_str().unwrap())).unwrap();
        assert!(
            attrs(&page, "src").iter().any(|x| x.ends_with(".png")),
            "{} shows a figure",
            s["step"]
        );
    }
    assert!(images >= 8, "{images} figures");
    truth_table_check(&out);
    page_tables_check(&out);
    check_plots_and_settings_check(&out);

    // The summary's numbers are the steps' own: the stdout each step printed (kept
    // verbatim in json/), the JSON files the steps wrote themselves where they hold
    // the same key, and the number in index.html (full precision, in the JSON's
    // unit, in its title).
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    let checks = rep["checks"].as_array().unwrap();
    assert!(checks.len() >= 10, "{} checks", checks.len());
    let mut cross_checked = 0;
    for c in checks {
        let Some(v) = c["value"].as_f64() else {
            panic!("check without a value: {c}");
        };
        let pointers = c["pointers"].as_array().unwrap();
        let stdout = read_json(&out.join(c["json_file"].as_str().unwrap()));
        assert_eq!(max_at(&stdout, pointers), Some(v), "{c}");
        let unit = c["unit"].as_str().unwrap();
        let title = format!("{v} {unit}");
        assert!(
            index.contains(&format!("title=\"{}\"", title.trim_end())),
            "index shows {v}"
        );
        let step = steps.iter().find(|s| s["step"] == c["step"]).unwrap();
        let run = step["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["key"] == c["run"])
            .unwrap();
        for f in run["files"].as_array().unwrap() {
            let f = f.as_str().unwrap();
            if f.ends_with(".json")
                && let Some(w) = max_at(&read_json(&out.join(f)), pointers)
            {
                assert_eq!(w, v, "{f}: {c}");
                cross_checked += 1;
            }
        }
        if c["step"] == "fit-sensors" {
            // fit-sensors writes its numbers into the calibration file.
            let cal: toml::Value =
                toml::from_str(&std::fs::read_to_string(out.join("calibration.toml")).unwrap())
                    .unwrap();
            let p = pointers[0].as_str().unwrap();
            let angle = p.split('/').nth(2).unwrap();
            assert_eq!(cal[angle]["rms_residual_deg"].as_float(), Some(v), "{c}");
            cross_checked += 1;
        }
    }
    assert!(
        cross_checked >= 8,
        "{cross_checked} checks found in the steps' own files"
    );

    archive_check(&out, t1.path());
    xlsx_check(&out, &rep);

    // A second run elsewhere with the same SOURCE_DATE_EPOCH gives the same bytes,
    // manifest.json included.
    let out2 = t2.path().join("report");
    demo_report(&out2);
    let (a, b) = (tree(&out), tree(&out2));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "same files"
    );
    for (k, bytes) in &a {
        assert!(bytes == &b[k], "{k} differs between two runs");
    }

    render_check(&out.join("index.html"), t1.path());
    // At 1400 px: readable text and figures on the index (its headline figures) and
    // on a step page.
    if let Some(chromium) = crate::layout::chromium() {
        let m = crate::layout::measure(&chromium, &out.join("index.html"), t1.path());
        crate::layout::assert_readable(&m);
        assert_eq!(m["first_section"], "headline", "{m}");
        assert!(m["images"].as_array().unwrap().len() >= 2, "{m}");
        let m = crate::layout::measure(&chromium, &out.join("payload.html"), t1.path());
        crate::layout::assert_readable(&m);
    }
}

/// The PNG's width and height in device pixels.
fn png_size(p: &Path) -> (u32, u32) {
    let bytes = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let info = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    (info.info().width, info.info().height)
}

/// Issue 17, "time-series check plots of every log": each log the report reads has
/// its check plot, shown on (or linked from) the page of the step that reads it, at
/// 2x (2000 px wide, as every figure). The settings: a page says where the campaign
/// overrides a command's default (the demo's scale test and payload runs use the
/// numerical model, the commands' default is the analytical one), else that it uses
/// the defaults. Command lines name the campaign's files from its folder; counts
/// print as integers.
fn check_plots_and_settings_check(out: &Path) {
    let page = |p: &str| std::fs::read_to_string(out.join(p)).unwrap();
    let expect = [
        // fit-dynamics: the six calibration lifts of the table.
        (
            "dynamics.html",
            "dynamics/dyn-cal-0kg-3.2s-synthetic-log-time-series.png",
        ),
        (
            "dynamics.html",
            "dynamics/dyn-cal-0kg-5s-synthetic-log-time-series.png",
        ),
        (
            "dynamics.html",
            "dynamics/dyn-cal-0kg-7s-synthetic-log-time-series.png",
        ),
        (
            "dynamics.html",
            "dynamics/dyn-cal-3000kg-3.2s-synthetic-log-time-series.png",
        ),
        (
            "dynamics.html",
            "dynamics/dyn-cal-3000kg-5s-synthetic-log-time-series.png",
        ),
        (
            "dynamics.html",
            "dynamics/dyn-cal-3000kg-7s-synthetic-log-time-series.png",
        ),
        // payload --dynamics: the log weighed in motion.
        (
            "payload.html",
            "payload/dyn-loading-synthetic/log-time-series.png",
        ),
        (
            "payload.html",
            "payload/loading-cycles-synthetic/log-time-series.png",
        ),
        // scale-test: the four logs of the table.
        (
            "scale-test.html",
            "scale-test/scale-empty-synthetic-log-time-series.png",
        ),
        (
            "scale-test.html",
            "scale-test/scale-medium-low-synthetic-log-time-series.png",
        ),
        (
            "scale-test.html",
            "scale-test/scale-medium-high-synthetic-log-time-series.png",
        ),
        (
            "scale-test.html",
            "scale-test/scale-full-synthetic-log-time-series.png",
        ),
        // fit-sensors: the calibration session.
        (
            "fit-sensors.html",
            "fit-sensors/sensor-calibration-synthetic-log-time-series.png",
        ),
        // validate draws its own; fit-masses and chassis link the plots of their logs.
        (
            "validate.html",
            "validate/lift-synthetic/lift-log-time-series.png",
        ),
        (
            "fit-masses.html",
            "validate/lift-synthetic/lift-log-time-series.png",
        ),
        (
            "fit-masses.html",
            "validate/tilt-synthetic/tilt-log-time-series.png",
        ),
        (
            "chassis.html",
            "payload/loading-cycles-synthetic/log-time-series.png",
        ),
    ];
    for (p, png) in expect {
        let html = page(p);
        let shown = attrs(&html, "src").iter().any(|s| s == png)
            || attrs(&html, "href").iter().any(|s| s == png);
        assert!(shown, "{p} neither shows nor links {png}");
        assert_eq!(png_size(&out.join(png)).0, 2000, "{png} at 2x");
    }
    let scale = page("scale-test.html");
    assert!(
        scale.contains("<h3>Settings the campaign overrides</h3>")
            && scale.contains("<td>model</td><td>analytical</td><td>numerical</td>"),
        "scale-test.html: no settings table naming model = numerical"
    );
    for p in ["pile.html", "fit-sensors.html", "chassis.html"] {
        assert!(
            page(p).contains("Settings: the defaults"),
            "{p} does not say it runs on the defaults"
        );
    }
    // The validate command lines name the logs from the campaign's folder.
    let validate = page("validate.html");
    assert!(
        validate.contains("<code>loadercal validate $CAMPAIGN/lift-synthetic.xlsx "),
        "validate.html: the command line names the log from the campaign's folder"
    );
    assert!(!validate.contains("<code>loadercal validate ../"));
    // "truth lifts within 2 u": a count of lifts, an integer on the index.
    let index = page("index.html");
    let at = index
        .find("truth lifts within 2 u")
        .expect("the index has the lifts-within-2u check");
    let row = &index[at..at + index[at..].find("</tr>").unwrap()];
    assert!(row.contains(">12<"), "{row}");
    assert!(!row.contains("12.0"), "{row}");
}

/// The payload page lists each of the demo loading log's 8 cycles with its mass
/// against the truth synth wrote beside the log (four significant digits, as the
/// page's tables show a number without an uncertainty beside it), each weighed.
fn truth_table_check(out: &Path) {
    let page = std::fs::read_to_string(out.join("payload.html")).unwrap();
    let table = page
        .split("<h3>Cycles against the SYNTHETIC truth</h3>")
        .nth(1)
        .expect("the payload page has the truth table");
    let table = &table[..table.find("</table>").unwrap()];
    let truth: toml::Value = toml::from_str(
        &std::fs::read_to_string(root().join("data/demo/loading-cycles-synthetic.truth.toml"))
            .unwrap(),
    )
    .unwrap();
    let rows: Vec<&str> = table.split("<tr>").skip(2).collect();
    let cycles = truth["cycles"].as_array().unwrap();
    assert_eq!((rows.len(), cycles.len()), (8, 8), "{table}");
    for (row, c) in rows.iter().zip(cycles) {
        let m = c["mass_kg"].as_float().unwrap();
        // 4 significant digits: at most 4 digits before the point (1000-9999 kg).
        let d = (3 - m.log10().floor() as i32).max(0) as usize;
        let v = format!("{m:.d$}");
        let shown = format!("<td class=\"num\">{v}</td>");
        assert!(row.contains(&shown), "{shown} in {row}");
        assert!(row.contains("<td>weighed</td>"), "{row}");
    }
}

/// Step pages lead with purpose-built tables (labelled columns with units; kN
/// saying per cylinder), their numbers the step's JSON rounded: the chassis page's
/// peak |F| at O is the JSON's `pins[0].peak.magnitude_n` in kN to 10 N, the
/// validate page's RMS the JSON's `models.numerical.rms_n`; the chassis page links
/// the time-series check plot the payload step drew of the same log.
fn page_tables_check(out: &Path) {
    let chassis = std::fs::read_to_string(out.join("chassis.html")).unwrap();
    let j = read_json(&out.join("json/chassis--loading-cycles-synthetic.json"));
    let table = chassis
        .split("<h3>Pin loads: peaks and percentiles of |F|</h3>")
        .nth(1)
        .expect("the chassis page has the pin-load table");
    let table = &table[..table.find("</table>").unwrap()];
    assert!(
        table.contains("<th>peak |F| <span class=\"unit\">[kN]</span></th>"),
        "{table}"
    );
    let row = table.split("<tr>").nth(2).unwrap();
    assert!(row.starts_with(&format!(
        "<td>{}</td>",
        j["pins"][0]["pin"].as_str().unwrap()
    )));
    let peak = j["pins"][0]["peak"]["magnitude_n"].as_f64().unwrap() / 1e3;
    assert!(
        row.contains(&format!("<td class=\"num\">{peak:.2}</td>")),
        "{peak:.2} in {row}"
    );
    assert!(
        chassis.contains("href=\"payload/loading-cycles-synthetic/log-time-series.png\""),
        "the chassis page links the log's check plot"
    );
    assert!(
        out.join("payload/loading-cycles-synthetic/log-time-series.png")
            .is_file()
    );
    let validate = std::fs::read_to_string(out.join("validate.html")).unwrap();
    let j = read_json(&out.join("json/validate--lift-synthetic.json"));
    let rms = j["models"]["numerical"]["rms_n"].as_f64().unwrap() / 1e3;
    let t = validate
        .split("<h3>Measured against each model: lift force per cylinder (2 cylinders)</h3>")
        .nth(1)
        .expect("the validate page has the model table");
    let t = &t[..t.find("</table>").unwrap()];
    assert!(
        t.contains("RMS of measured - model <span class=\"unit\">[kN per cylinder]</span>"),
        "{t}"
    );
    let row = t
        .split("<tr>")
        .find(|r| r.starts_with("<td>numerical</td>"))
        .unwrap();
    assert!(
        row.contains(&format!("<td class=\"num\">{rms:.2}</td>")),
        "{rms:.2} in {row}"
    );
}

/// Splits `rel` (relative to `base`, a folder inside the report) and resolves `..`;
/// None when it climbs out of the report folder.
fn inside(base: &Path, rel: &str) -> Option<PathBuf> {
    let mut parts: Vec<String> = base
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    for p in rel.split('/') {
        match p {
            "" | "." => {}
            ".." => {
                parts.pop()?;
            }
            p => parts.push(p.to_string()),
        }
    }
    Some(parts.iter().collect())
}

/// Issue 17 item 4: the report folder moved elsewhere opens with every link inside
/// it; the manifest's hashes are those of the inputs (read where the campaign
/// names them) and of the copies; the TDMS log's start time is the one `inspect`
/// reads from it; the run date is SOURCE_DATE_EPOCH's.
fn archive_check(out: &Path, tmp: &Path) {
    let moved = tmp.join("elsewhere/archive");
    std::fs::create_dir_all(moved.parent().unwrap()).unwrap();
    let status = std::process::Command::new("cp")
        .arg("-r")
        .arg(out)
        .arg(&moved)
        .status()
        .unwrap();
    assert!(status.success());
    let mut links = 0;
    for (rel, _) in tree(&moved) {
        if !rel.ends_with(".html") {
            continue;
        }
        let html = std::fs::read_to_string(moved.join(&rel)).unwrap();
        let base = Path::new(&rel).parent().unwrap().to_path_buf();
        for h in attrs(&html, "href").into_iter().chain(attrs(&html, "src")) {
            let h = h.split('#').next().unwrap().to_string();
            let target = inside(&base, &h)
                .unwrap_or_else(|| panic!("{rel}: link {h} leaves the report folder"));
            assert!(
                moved.join(&target).exists(),
                "{rel}: link {h} is broken in the moved folder"
            );
            links += 1;
        }
    }
    assert!(links > 50, "{links} links checked");
    let m = read_json(&moved.join("manifest.json"));
    assert_eq!(
        m["run_date_utc"], "2023-11-14T22:13:20Z",
        "SOURCE_DATE_EPOCH"
    );
    assert_eq!(m["tool_version"], env!("CARGO_PKG_VERSION"));
    let inputs = m["inputs"].as_array().unwrap();
    let sha = |b: &[u8]| -> String {
        use sha2::Digest;
        sha2::Sha256::digest(b)
            .iter()
            .map(|x| format!("{x:02x}"))
            .collect()
    };
    let demo = root().join("data/demo");
    let mut logs = 0;
    for i in inputs {
        let path = i["path"].as_str().unwrap();
        let original = if path.ends_with("(built in)") {
            root().join("calibrations/reference-16t.toml")
        } else {
            out.join(path)
        };
        let bytes = std::fs::read(&original).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert_eq!(i["sha256"].as_str().unwrap(), sha(&bytes), "{path}");
        assert_eq!(i["size_bytes"].as_u64().unwrap(), bytes.len() as u64);
        if let Some(copy) = i["copy"].as_str() {
            assert_eq!(std::fs::read(moved.join(copy)).unwrap(), bytes, "{copy}");
        }
        if i["role"] == "log" {
            logs += 1;
            assert!(
                i["log_start_time"].is_string() != i["log_start_time_absent_because"].is_string(),
                "{i}"
            );
        }
    }
    // Every log of the demo, those the scale table names included, is in the manifest.
    for name in [
        "lift-synthetic.xlsx",
        "scale-full-synthetic.lvm",
        "push-synthetic.tdms",
        "loading-cycles-synthetic.csv",
    ] {
        let canon = demo.join(name).canonicalize().unwrap();
        assert!(
            inputs.iter().any(|i| out
                .join(i["path"].as_str().unwrap())
                .canonicalize()
                .is_ok_and(|p| p == canon)),
            "{name} is not in the manifest"
        );
    }
    assert!(logs >= 9, "{logs} logs");
    let o = run_expect(
        &root(),
        &[
            "inspect",
            "data/demo/push-synthetic.tdms",
            "--format",
            "json",
        ],
        0,
    );
    let tdms_start = crate::util::json(&o)["start_time"].clone();
    assert!(tdms_start.is_string());
    let push = inputs
        .iter()
        .find(|i| i["path"].as_str().unwrap().ends_with("push-synthetic.tdms"))
        .unwrap();
    assert_eq!(push["log_start_time"], tdms_start);
    for copy in ["inputs/campaign.toml", "inputs/reference-16t.toml"] {
        assert!(moved.join(copy).is_file(), "{copy}");
    }
    // The campaign link goes to the copy, and the run date is on no page.
    let index = std::fs::read_to_string(moved.join("index.html")).unwrap();
    assert!(index.contains("href=\"inputs/campaign.toml\""));
    for (rel, bytes) in tree(&moved) {
        if rel != "manifest.json" {
            let text = String::from_utf8_lossy(&bytes);
            assert!(!text.contains("2023-11-14"), "{rel} holds the run date");
        }
    }
}

/// report.xlsx holds the index's tables: its summary sheet's bucket row gives the
/// fitted mass as a number, the same as fit-masses' own JSON (`cog` rows); one
/// sheet per step.
fn xlsx_check(out: &Path, rep: &Json) {
    use calamine::{Data, Reader, Xlsx};
    let mut wb: Xlsx<_> = calamine::open_workbook(out.join("report.xlsx")).unwrap();
    let names = wb.sheet_names();
    assert_eq!(names[0], "summary");
    for s in rep["steps"].as_array().unwrap() {
        assert!(
            names.iter().any(|n| n == s["step"].as_str().unwrap()),
            "{names:?}"
        );
    }
    let sheet = wb.worksheet_range("summary").unwrap();
    let fit: Json = read_json(&out.join("json/fit-masses.json"));
    let mass = fit["cog"][0]["mass_kg"].as_f64().unwrap();
    let row = sheet
        .rows()
        .find(|r| r.first() == Some(&Data::String("bucket".into())))
        .expect("a bucket row");
    assert_eq!(row[2], Data::Float(mass), "{row:?}");
    assert!(
        matches!(&sheet.rows().next().unwrap()[0], Data::String(s) if s.starts_with("SYNTHETIC"))
    );
}

/// Renders `page` in headless Chromium (when installed) and checks the screenshot
/// shows figures: many non-white pixels and many distinct colours (text alone is a
/// few greys on white).
fn render_check(page: &Path, tmp: &Path) {
    let Some(chromium) = crate::layout::chromium() else {
        return;
    };
    let shot = tmp.join("screenshot.png");
    let profile = tmp.join("chromium-profile");
    let status = std::process::Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg("--window-size=1200,2000")
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium runs");
    assert!(
        shot.is_file(),
        "chromium wrote no screenshot: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let decoder = png::Decoder::new(std::fs::File::open(&shot).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(channels >= 3, "{:?}", info.color_type);
    let px = &buf[..info.buffer_size()];
    let mut colours = std::collections::BTreeSet::new();
    let mut non_white = 0usize;
    let n = px.len() / channels;
    for p in px.chunks(channels) {
        let (r, g, b) = (p[0], p[1], p[2]);
        colours.insert((r, g, b));
        if r < 235 || g < 235 || b < 235 {
            non_white += 1;
        }
    }
    assert_eq!((info.width, info.height), (1200, 2000));
    // The figures (coloured curves, antialiased) give thousands of colours; a page of
    // text on white has a few hundred at most.
    assert!(colours.len() > 1000, "{} distinct colours", colours.len());
    assert!(
        non_white * 20 > n,
        "{non_white} of {n} pixels are not white"
    );
}

fn write_campaign(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("field.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A tolerance nobody can meet (a noisy sensor fit with RMS 0 deg) fails its check:
/// exit status 1, the summary says FAIL.
#[test]
fn a_check_that_fails_its_tolerance_gives_exit_status_1() {
    let t = tempdir();
    let session = root().join("data/demo/sensor-calibration-synthetic.xlsx");
    let c = write_campaign(
        t.path(),
        &format!(
            "schema = 1\n[fit_sensors]\nsession = {:?}\n[tolerances]\nsensor_fit_rms_deg = 0.0\n",
            session.to_str().unwrap()
        ),
    );
    let o = run_expect(t.path(), &["report", c.to_str().unwrap(), "--quiet"], 1);
    // Default folder: reports/<file stem>/ in the working folder.
    let out = t.path().join("reports/field");
    let rep = read_json(&out.join("report.json"));
    assert_eq!(rep["campaign"], "field");
    assert_eq!(rep["totals"]["checks_failed"], 2, "boom and bellcrank fits");
    assert!(String::from_utf8_lossy(&o.stdout).contains("FAIL"));
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains("badge fail"));
    assert!(index.contains("SYNTHETIC DATA"), "file name says synthetic");

    // --format json: the totals and checks on stdout, nothing else.
    let o = run_expect(
        t.path(),
        &[
            "report",
            c.to_str().unwrap(),
            "--out",
            "r3",
            "--quiet",
            "--format",
            "json",
        ],
        1,
    );
    let j = crate::util::json(&o);
    assert_eq!(j["totals"]["checks_failed"], 2);
    assert_eq!(j["checks"][0]["verdict"], "fail");
    assert_eq!(j["checks"][0]["tolerance"], 0.0);
}

/// Issue 17: "when a campaign overrides a default the page says so": a campaign
/// that sets fit-sensors' tape error to 3 mm (the command's default is 2 mm) gets a
/// settings table on the fit-sensors page with that one key, its default and its
/// value; the pile step, which it leaves at the defaults, says so.
#[test]
fn a_campaign_that_overrides_a_default_says_so_on_the_page() {
    let t = tempdir();
    let session = root().join("data/demo/sensor-calibration-synthetic.xlsx");
    let c = write_campaign(
        t.path(),
        &format!(
            "schema = 1\n[fit_sensors]\nsession = {:?}\ntape_error_mm = 3.0\n[pile]\n",
            session.to_str().unwrap()
        ),
    );
    run_expect(
        t.path(),
        &["report", c.to_str().unwrap(), "--out", "r", "--quiet"],
        0,
    );
    let page = std::fs::read_to_string(t.path().join("r/fit-sensors.html")).unwrap();
    assert!(
        page.contains("<h3>Settings the campaign overrides</h3>"),
        "{page}"
    );
    assert!(
        page.contains("<td>tape_error_mm</td><td>2</td><td>3</td><td>mm</td>"),
        "{page}"
    );
    assert_eq!(page.matches("<td>tape_error_mm</td>").count(), 1);
    let pile = std::fs::read_to_string(t.path().join("r/pile.html")).unwrap();
    assert!(pile.contains("Settings: the defaults"), "{pile}");
    assert!(!pile.contains("Settings the campaign overrides"));
}

/// A step that fails gets its page with the error; the report still runs the others
/// and records them, and exits 2, saying so at the top of the summary and on
/// stderr; a check with a tolerance whose step failed is a FAIL, not "not run".
#[test]
fn a_failed_step_has_its_page_and_is_exit_2() {
    let t = tempdir();
    let c = write_campaign(
        t.path(),
        "schema = 1\nname = \"broken <site>\"\noperator = \"A. Tester\"\n[validate]\nlogs = [\"no-such-log.csv\"]\n[pile]\n[tolerances]\nvalidate_rms_n = { analytical = 1000.0 }\n",
    );
    let out = t.path().join("r");
    let o = run_expect(
        t.path(),
        &["report", c.to_str().unwrap(), "--out", "r", "--quiet"],
        2,
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.starts_with(
            "INCOMPLETE: 1 of 2 runs could not run (1 failed, 0 skipped: validate no-such-log.csv)"
        ),
        "{stdout}"
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("INCOMPLETE: 1 of 2 runs could not run"),
        "{stderr}"
    );
    let rep = read_json(&out.join("report.json"));
    assert_eq!(rep["totals"]["exit_status"], 2);
    assert_eq!(rep["totals"]["runs_ok"], 1, "pile ran and is recorded");
    assert_eq!(rep["steps"][1]["runs"][0]["status"], "ok");
    let tolerated: Vec<&Json> = rep["checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["tolerance"].is_number())
        .collect();
    assert_eq!(tolerated.len(), 1);
    assert_eq!(tolerated[0]["verdict"], "fail", "{}", tolerated[0]);
    assert_eq!(rep["totals"]["runs_failed"], 1);
    assert_eq!(rep["steps"][0]["runs"][0]["status"], "failed");
    assert_eq!(rep["steps"][0]["runs"][0]["exit_code"], 2);
    let page = std::fs::read_to_string(out.join("validate.html")).unwrap();
    assert!(page.contains("no-such-log.csv"), "the error names the log");
    assert!(page.contains("class=\"error\""));
    // The name is escaped wherever it appears.
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains("broken &lt;site&gt;") && !index.contains("<site>"));
    assert!(!index.contains("SYNTHETIC DATA"), "nothing says synthetic");
    assert!(index.contains("INCOMPLETE</span> 1 of 2 runs could not run"));
    assert!(index.contains("Operator: A. Tester"));

    let c = write_campaign(
        t.path(),
        "schema = 1\n[validate]\nlogs = [\"no-such-log.csv\"]\n",
    );
    let o = run_expect(
        t.path(),
        &["report", c.to_str().unwrap(), "--out", "r2", "--quiet"],
        2,
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("INCOMPLETE: 1 of 1 runs"));
    assert!(t.path().join("r2/validate.html").is_file());
}

/// Bad campaigns: one line naming the file and the key; a folder that is not a report
/// is never cleared.
#[test]
fn bad_campaigns_and_foreign_folders_are_refused() {
    let t = tempdir();
    let c = write_campaign(t.path(), "schema = 1\n[pile]\nparms = \"p.toml\"\n");
    let o = run_expect(t.path(), &["report", c.to_str().unwrap()], 2);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("field.toml") && e.contains("unknown field `parms`"),
        "{e}"
    );

    let c = write_campaign(t.path(), "schema = 1\n[pile]\n");
    std::fs::create_dir(t.path().join("mine")).unwrap();
    std::fs::write(t.path().join("mine/notes.txt"), "keep").unwrap();
    let o = run_expect(
        t.path(),
        &["report", c.to_str().unwrap(), "--out", "mine"],
        2,
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a loadercal report folder"));
    assert_eq!(
        std::fs::read_to_string(t.path().join("mine/notes.txt")).unwrap(),
        "keep"
    );
}

/// A log where the bucket dug (the push test: contact samples) run as continuous
/// loading cycles holds no loading cycle: its "loading cycles found" check fails
/// (exit 1), it is not information; a lift-cycle log without any contact has nothing
/// to weigh and stays information.
#[test]
fn zero_loading_cycles_in_a_log_that_digs_fails() {
    let t = tempdir();
    let demo = root().join("data/demo");
    let c = write_campaign(
        t.path(),
        &format!(
            "schema = 1\ncalibration = {:?}\n[payload]\ncycles = [{:?}, {:?}]\n",
            demo.join("calibration.toml").to_str().unwrap(),
            demo.join("push-synthetic.tdms").to_str().unwrap(),
            demo.join("lift-cycle-synthetic.csv").to_str().unwrap(),
        ),
    );
    run_expect(
        t.path(),
        &["report", c.to_str().unwrap(), "--out", "r", "--quiet"],
        1,
    );
    let rep = read_json(&t.path().join("r/report.json"));
    let checks = rep["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 2, "{checks:?}");
    assert_eq!(checks[0]["value"], 0.0);
    assert_eq!(checks[0]["verdict"], "fail", "{}", checks[0]);
    assert!(
        checks[0]["note"]
            .as_str()
            .unwrap()
            .contains("in contact at")
    );
    assert_eq!(checks[1]["value"], 0.0);
    assert_eq!(checks[1]["verdict"], "info", "{}", checks[1]);
}
