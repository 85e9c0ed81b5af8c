//! Minimal SVG line charts (pressure, compression, shear, rotation share vs the thorax-pelvis angle).
//!
//! Kept rather than `plotters`: the figures are a few polylines, markers, round ticks and a legend written as
//! plain SVG text, with no raster backend or font handling to carry.

use std::fmt::Write as _;

/// One named series of (x, y) points.
pub(crate) struct Series {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

const COLOURS: [&str; 7] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf"];

/// A round tick step (1, 2 or 5 × 10^k) giving about `n` intervals over `span`.
pub(crate) fn tick_step(span: f64, n: usize) -> f64 {
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

/// Decimals that print every multiple of `step` exactly (0 for steps ≥ 1).
fn decimals(step: f64) -> usize {
    (-step.log10().floor()).max(0.0) as usize
}

/// An SVG line chart with axes, tick labels and a legend.
pub(crate) fn line_chart(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    line_chart_with(title, x_label, y_label, series, &[])
}

/// [`line_chart`] with `markers`: series drawn as points only (measured values, e.g. in vivo data). The axes
/// span round ticks (1, 2 or 5 × 10^k) around every point.
pub(crate) fn line_chart_with(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    markers: &[Series],
) -> String {
    let (w, h, l, r, t, b) = (640.0, 400.0, 70.0, 190.0, 40.0, 50.0);
    let pts = series.iter().chain(markers).flat_map(|s| s.points.iter()).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in pts {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    if y1 - y0 < 1e-12 {
        y1 = y0 + 1.0;
    }
    let (dx, dy) = (tick_step(x1 - x0, 6), tick_step(y1 - y0, 5));
    // A point on a tick (up to rounding) keeps that tick as the axis end.
    (x0, x1) = ((x0 / dx + 1e-9).floor() * dx, (x1 / dx - 1e-9).ceil() * dx);
    (y0, y1) = ((y0 / dy + 1e-9).floor() * dy, (y1 / dy - 1e-9).ceil() * dy);
    let sx = |x: f64| l + (x - x0) / (x1 - x0) * (w - l - r);
    let sy = |y: f64| h - b - (y - y0) / (y1 - y0) * (h - t - b);
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(o, r#"<text x="{}" y="20" text-anchor="middle" font-size="14">{}</text>"#, w / 2.0, esc(title));
    let _ = writeln!(
        o,
        r#"<rect x="{l}" y="{t}" width="{}" height="{}" fill="none" stroke="black"/>"#,
        w - l - r,
        h - t - b
    );
    let (px, py) = (decimals(dx), decimals(dy));
    for i in 0..=((x1 - x0) / dx).round() as usize {
        let fx = x0 + dx * i as f64;
        let _ = writeln!(o, r#"<text x="{:.1}" y="{}" text-anchor="middle">{fx:.px$}</text>"#, sx(fx), h - b + 16.0);
    }
    for i in 0..=((y1 - y0) / dy).round() as usize {
        let fy = y0 + dy * i as f64;
        let _ = writeln!(o, r#"<text x="{}" y="{:.1}" text-anchor="end">{fy:.py$}</text>"#, l - 4.0, sy(fy) + 4.0);
    }
    let _ =
        writeln!(o, r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#, (l + w - r) / 2.0, h - 10.0, esc(x_label));
    let _ = writeln!(
        o,
        r#"<text x="14" y="{}" transform="rotate(-90 14 {})" text-anchor="middle">{}</text>"#,
        h / 2.0,
        h / 2.0,
        esc(y_label)
    );
    for (k, s) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let path: Vec<String> = s
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .map(|p| format!("{:.2},{:.2}", sx(p.0), sy(p.1)))
            .collect();
        let _ = writeln!(o, r#"<polyline fill="none" stroke="{c}" stroke-width="1.5" points="{}"/>"#, path.join(" "));
        let ly = t + 14.0 + 16.0 * k as f64;
        let _ = writeln!(
            o,
            r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{c}" stroke-width="2"/>"#,
            w - r + 8.0,
            w - r + 28.0
        );
        let _ = writeln!(o, r#"<text x="{}" y="{}">{}</text>"#, w - r + 32.0, ly + 4.0, esc(&s.label));
    }
    for (k, s) in markers.iter().enumerate() {
        let c = COLOURS[(series.len() + k) % COLOURS.len()];
        for p in s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
            let _ = writeln!(o, r#"<circle cx="{:.2}" cy="{:.2}" r="4" fill="{c}"/>"#, sx(p.0), sy(p.1));
        }
        let ly = t + 14.0 + 16.0 * (series.len() + k) as f64;
        let _ = writeln!(o, r#"<circle cx="{}" cy="{ly}" r="4" fill="{c}"/>"#, w - r + 18.0);
        let _ = writeln!(o, r#"<text x="{}" y="{}">{}</text>"#, w - r + 32.0, ly + 4.0, esc(&s.label));
    }
    o.push_str("</svg>\n");
    o
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

#[cfg(test)]
mod tick_tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_points() {
        assert_eq!(tick_step(30.0, 6), 5.0);
        assert_eq!(tick_step(0.44, 5), 0.1);
        assert_eq!(tick_step(1.0, 5), 0.2);
        let svg = line_chart_with(
            "p",
            "angle",
            "MPa",
            &[Series { label: "FE".into(), points: vec![(0.0, 1.047), (-30.0, 1.49)] }],
            &[Series { label: "in vivo".into(), points: vec![(0.0, 0.5), (-30.0, 1.1)] }],
        );
        // y from 0.4 to 1.6 in 0.2 (the in vivo 0.5 is inside), x from −30 to 0 in 5.
        for label in [">0.4<", ">1.6<", ">-30<", ">-5<", ">0<"] {
            assert!(svg.contains(label), "{label} missing: {svg}");
        }
        // Points on a tick end the axis there.
        for label in [">-35<", ">5<", ">0.2<", ">1.8<"] {
            assert!(!svg.contains(label), "{label} present: {svg}");
        }
        assert_eq!(svg.matches("<circle").count(), 3, "two points and the legend's marker");
    }
}
