//! The report: a static HTML page of models — what each represents, its equations (MathML),
//! its modes beside the seed's printed values, frequency responses, a time history, mode
//! shapes and, for the knees, the passive flexion — with its SVG images beside it. No scripts, no network, no external fonts.
//!
//! [`ModelReport::new`] computes a model's part (the analysis step); [`page`] renders the
//! page (the presentation step, through maud templates).

mod model;
mod path;
mod render;

pub use model::{
    DampedTable, ExposureSummary, Figure, FrequencyRow, FrequencyTable, ModelReport, SeedValue,
    coordinate_units,
};
pub use path::{PathRow, PathSummary};
pub use render::page;

/// Why a model's part of the report could not be made.
#[derive(Debug, thiserror::Error)]
#[error("{id}: {message}")]
pub struct ReportError {
    /// The model.
    pub id: String,
    /// What failed.
    pub message: String,
}
