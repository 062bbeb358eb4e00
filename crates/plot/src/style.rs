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

/// A tick label that stays short over any range: plain for ordinary magnitudes, whole numbers
/// in groups of three digits from a thousand to millions ("25 000", not "2.5e4": issue 14),
/// scientific for very small or larger ones.
pub(crate) fn tick(v: f64, span: f64) -> String {
    // Zero, and rounding residue next to it (a tick at 2e-19 on a 1e-3 span), print as 0.
    if v == 0.0 || v.abs() < 1e-9 * span.abs() {
        return "0".into();
    }
    let mag = v.abs().max(span.abs());
    // From a thousand up, so one axis does not mix "9000" and "10 000".
    if (1e3..1e7).contains(&mag) && span.abs() >= 10.0 {
        return grouped(v.round());
    }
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

/// A whole number with its digits in groups of three, separated by spaces ("-25 000").
fn grouped(v: f64) -> String {
    let digits = format!("{:.0}", v.abs());
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    if v < 0.0 { format!("-{out}") } else { out }
}

#[cfg(test)]
mod tests {
    use super::tick;

    /// Issue 14: stiffness axes read "2.5e4" and "1.0e4"; they read as whole numbers.
    #[test]
    fn large_ticks_are_grouped_whole_numbers() {
        assert_eq!(tick(25_000.0, 30_000.0), "25 000");
        assert_eq!(tick(10_000.0, 9_500.0), "10 000");
        assert_eq!(tick(1_000.0, 12_000.0), "1 000");
        assert_eq!(tick(500.0, 12_000.0), "500");
        assert_eq!(tick(-1_250_000.0, 2e6), "-1 250 000");
        assert_eq!(tick(3200.0, 3200.0), "3 200");
        assert_eq!(tick(9000.0, 9500.0), "9 000", "as its neighbour 10 000");
        assert_eq!(tick(1.5, 2.0), "1.5");
        assert_eq!(tick(0.5, 1.0), "0.5");
        assert_eq!(tick(5e-4, 1e-3), "5.0e-4");
        assert_eq!(tick(2e8, 1e9), "2.0e8");
    }
}
