//! `sweep plot FIGURE INPUT... [--out DIR]`: the paper's figures drawn from
//! our Parquet results, each as `DIR/<figure>.png` and `DIR/<figure>.svg`.
//! This module owns everything between the Parquet files and the pictures:
//! [`data`] reads grid results folders (cases table and long-form
//! `histories/`), stability folders and `sweep simulate` history files into
//! runs; [`figures`] selects and pairs the runs each figure needs (a
//! proposed case with its conventional twin: equal on every parameter but
//! the formulation) and computes the plotted curves and the comparison
//! numbers (max |proposed − conventional| / max |conventional|) and each
//! figure's headline number; [`render`] draws a figure with plotters
//! (DejaVu Sans: embedded for the PNG, referenced by name in the SVG) and
//! writes both files atomically. Bad input is a [`PlotError`] naming what is
//! missing, never a panic.

pub mod data;
pub mod figures;
pub mod render;

use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a figure could not be made.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The figure name is not one we draw.
    #[error("unknown figure `{name}`; known figures: {}", figures::FIGURES.join(", "))]
    UnknownFigure {
        /// What was asked for.
        name: String,
    },
    /// No input was given.
    #[error("no input: give a grid results folder or a history file (.parquet)")]
    NoInput,
    /// An input path does not exist.
    #[error("{path}: no such file or folder")]
    NotFound {
        /// The path.
        path: String,
    },
    /// A folder without the parts of a cases (or stability) table.
    #[error(
        "{dir}: no cases table (no part-*.parquet files in its cases/ or stability/ subfolder)"
    )]
    NoCasesTable {
        /// The folder.
        dir: String,
    },
    /// A grid folder without histories.
    #[error(
        "{dir}: no history parts in its histories/ subfolder; run the grid with histories = true"
    )]
    NoHistories {
        /// The folder.
        dir: String,
    },
    /// A file that is not the Parquet we wrote.
    #[error("{path}: {message}")]
    Unreadable {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
    /// A column the figure needs is absent.
    #[error("{figure} needs column `{column}`, which {path} does not have")]
    MissingColumn {
        /// The figure.
        figure: String,
        /// The column.
        column: String,
        /// Where it was looked for.
        path: String,
    },
    /// The inputs hold no cases the figure can use.
    #[error("{figure} {message}")]
    NoMatch {
        /// The figure.
        figure: String,
        /// What it needs and what was found.
        message: String,
    },
    /// Drawing failed (a plotters error).
    #[error("{figure}: cannot draw: {message}")]
    Render {
        /// The figure.
        figure: String,
        /// The plotters message.
        message: String,
    },
    /// An output file could not be written.
    #[error("{path}: cannot write output: {message}")]
    Write {
        /// The output path.
        path: String,
        /// Why.
        message: String,
    },
}

impl PlotError {
    /// 1 when an output could not be written or drawn, 2 for refused input.
    pub fn exit_code(&self) -> i32 {
        match self {
            PlotError::Write { .. } | PlotError::Render { .. } => 1,
            _ => 2,
        }
    }
}

/// What `plot` made.
#[derive(Debug)]
pub struct Report {
    /// The files written (PNG first, then SVG).
    pub files: Vec<PathBuf>,
    /// The comparison table (fig8, fig10, fig11, fig16, fig17; empty otherwise), as
    /// printed by the CLI.
    pub text: String,
    /// The comparison rows.
    pub stats: Vec<figures::Stat>,
}

/// Draws `figure` from `inputs` into `out/<figure>.png` and `.svg`.
pub fn plot(figure: &str, inputs: &[PathBuf], out: &Path) -> Result<Report, PlotError> {
    if !figures::FIGURES.contains(&figure) {
        return Err(PlotError::UnknownFigure {
            name: figure.to_string(),
        });
    }
    let data = data::read_inputs(inputs, !matches!(figure, "table3" | "work-precision"))?;
    let fig = figures::build(figure, &data)?;
    let files = render::write(&fig, out)?;
    Ok(Report {
        files,
        text: figures::stats_text(&fig),
        stats: fig.stats.clone(),
    })
}
