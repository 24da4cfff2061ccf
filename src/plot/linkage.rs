//! The linkage check figure: a drawn pose (pins and centres of gravity) over the
//! model's pose at the same cylinder extensions, side view, equal axes.
//!
//! Frame: the drawing's chassis frame, x forward, z up, metres. Bodies are drawn
//! as pin-to-pin segments (chassis O-A, O-C; boom O-B-E-H; cylinders A-B, C-D;
//! bellcrank D-E-F; link F-G; bucket H-G-edge-H); the drawn pins are markers.

use super::{LineChart, Panel, RGBColor, Series};
use crate::machine::drawing::{POINTS, PinTable};

/// The segments drawn, as polylines of point names.
const BODIES: [&[&str]; 7] = [
    &["A", "O", "C"],
    &["O", "B", "H", "E", "O"],
    &["A", "B"],
    &["C", "D"],
    &["D", "E", "F", "D"],
    &["F", "G"],
    &["H", "G", "edge", "H"],
];

fn polylines(t: &PinTable) -> Vec<(f64, f64)> {
    let mut pts = Vec::new();
    for body in BODIES {
        for n in body {
            let p = t.get(n);
            pts.push((p.x, p.y));
        }
        pts.push((f64::NAN, f64::NAN));
    }
    pts
}

/// The figure's title: the drawn pose's extensions (m).
pub fn title(l1ex: f64, l2ex: f64) -> String {
    format!("Linkage check: drawing vs model at L1ex {l1ex:.3} m, L2ex {l2ex:.3} m")
}

/// The figure: `model` as lines, `drawn` as markers (pins) and crosses (CoGs).
pub fn chart(title: &str, drawn: &PinTable, model: &PinTable) -> LineChart {
    let pin = |n: &&str| !matches!(*n, "T" | "S" | "P");
    let at = |t: &PinTable, keep: &dyn Fn(&&str) -> bool| -> Vec<(f64, f64)> {
        POINTS
            .iter()
            .filter(|n| keep(n))
            .map(|n| {
                let p = t.get(n);
                (p.x, p.y)
            })
            .collect()
    };
    let names = |keep: &dyn Fn(&&str) -> bool| -> Vec<String> {
        POINTS
            .iter()
            .filter(|n| keep(n))
            .map(|n| n.to_string())
            .collect()
    };
    let (blue, red, green) = (
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
    );
    // The model first, the drawing on top: where they agree the drawn markers
    // cover the model's vertices; a deviation shows blue beside red or green.
    let series = vec![
        Series::line("model pose at the drawn extensions", polylines(model)).with_color(blue),
        Series::points("model centres of gravity", at(model, &|n| !pin(n))).with_color(blue),
        Series::points("drawn pins", at(drawn, &pin))
            .with_color(red)
            .with_labels(names(&pin)),
        Series::points("drawn centres of gravity T, S, P", at(drawn, &|n| !pin(n)))
            .with_color(green)
            .with_labels(names(&|n| !pin(n))),
    ];
    let mut panel = Panel::new("x (forward) [m]", "z (up) [m]", series);
    panel.equal_aspect = true;
    LineChart::stacked(title, vec![panel])
}
