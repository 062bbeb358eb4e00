//! # impadm-plot — figures as PNG and SVG
//!
//! Line plots in one or more stacked panels sharing the time axis, drawn with `plotters` and an
//! embedded DejaVu Sans font, so no system font or package is needed.

#![cfg_attr(test, allow(clippy::float_cmp))] // exact comparisons in tests are deliberate

mod heatmap;
mod line;
mod style;

pub use heatmap::{Heatmap, contour_segments, save_heatmap};
pub use line::{Figure, Panel, Series, save_figure};

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed (file not writable, font problem, …).
    #[error("plot {path}: {message}")]
    Draw {
        /// The file being written.
        path: String,
        /// The backend's message.
        message: String,
    },
    /// The figure has nothing to draw or bad data.
    #[error("plot {path}: {message}")]
    Data {
        /// The file being written.
        path: String,
        /// What is wrong.
        message: String,
    },
}
