//! Fonts, colours and tick labels.

use plotters::style::{FontStyle, RGBColor, register_font};
use std::sync::Once;

static FONTS: Once = Once::new();

/// Registers the embedded DejaVu Sans as `sans-serif` (once per process).
pub(crate) fn ensure_fonts() {
    FONTS.call_once(|| {
        // The bytes are a valid TTF shipped by the `dejavu` crate; failure would be a build defect.
        let _ = register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// A colour-blind-friendly qualitative palette (Okabe–Ito, then Tableau).
pub(crate) const PALETTE: [RGBColor; 12] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

/// A tick label that stays short over any range: plain for ordinary magnitudes, scientific for
/// very small or large ones.
pub(crate) fn tick(v: f64, span: f64) -> String {
    // Zero, and rounding residue next to it (a tick at 2e-19 on a 1e-3 span), print as 0.
    if v == 0.0 || v.abs() < 1e-9 * span.abs() {
        return "0".into();
    }
    let mag = v.abs().max(span.abs());
    if !(1e-2..1e4).contains(&mag) {
        let s = format!("{v:.1e}");
        return s.replace("e-0", "e-");
    }
    let decimals = if span >= 10.0 {
        0
    } else {
        (1.0 - span.log10().floor()).clamp(0.0, 4.0) as usize
    };
    format!("{v:.decimals$}")
}
