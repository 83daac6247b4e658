//! The `biovib` command line, as a library: [`main_with`] gives any catalog of models every
//! command, the report, parameter files and plots.
//!
//! ```no_run
//! // A crate's `main.rs` with its own models beside the seed's:
//! fn main() -> std::process::ExitCode {
//!     let catalog = biovib::models::catalog(); // add your own ModelInfo entries here
//!     biovib::cli::main_with(catalog)
//! }
//! ```
//!
//! Each command is an [`Args`](clap::Args) struct with a `run` that writes its output to a
//! writer as it goes. Usage errors exit with code 2 and one line on stderr, failures of the
//! computation with code 1; a closed standard output (`biovib list | head`) is not an error.

pub mod files;

mod args;
mod equations;
mod eval;
mod exposure;
mod frf;
mod linearize;
mod list;
mod modes;
mod new;
mod params;
mod population;
mod progress;
mod report;
mod simulate;
mod sweep;
mod weighting;

use std::ffi::OsString;
use std::io::{self, Write};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::DynModel;
use crate::catalog::{Catalog, ModelInfo};

pub use args::ModelArgs;

/// A failure of the command, with its exit code.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad arguments (exit code 2).
    #[error("{0}")]
    Usage(String),
    /// The computation failed (exit code 1).
    #[error("{0}")]
    Failed(String),
    /// Standard output was closed by its reader: stop quietly (exit code 0).
    #[error("the output was closed")]
    Closed,
}

impl CliError {
    /// Process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_) => 2,
            CliError::Failed(_) => 1,
            CliError::Closed => 0,
        }
    }
}

impl From<io::Error> for CliError {
    fn from(e: io::Error) -> CliError {
        if e.kind() == io::ErrorKind::BrokenPipe {
            CliError::Closed
        } else {
            CliError::Failed(format!("cannot write the output: {e}"))
        }
    }
}

/// A usage error.
pub(crate) fn usage(msg: impl Into<String>) -> CliError {
    CliError::Usage(msg.into())
}

#[derive(Parser, Debug)]
#[command(
    name = "biovib",
    version,
    about = "Biomechanical vibration models: equations of motion derived from energies, and their analysis",
    disable_help_subcommand = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Write the HTML report of models (equations, modes beside the seed's tables,
    /// frequency responses, time histories, mode shapes).
    Report(report::ReportArgs),
    /// List the models.
    List(list::ListArgs),
    /// Print a model's energies and derived equations of motion.
    Equations(equations::EquationsArgs),
    /// Evaluate the mass matrix, forcing and accelerations at a state.
    Eval(eval::EvalArgs),
    /// Natural frequencies, mode shapes and damping about the static equilibrium.
    Modes(modes::ModesArgs),
    /// M, C, K, the input matrices and the state space A, B about the equilibrium (or a
    /// state), as JSON, CSV or a MATLAB script.
    Linearize(linearize::LinearizeArgs),
    /// Print a model's parameters as a complete, commented TOML file to edit.
    Params(params::ParamsArgs),
    /// Create a model crate to start from: a model with presets, a test against its hand
    /// derivation, a benchmark and a main.rs with every command.
    New(new::NewArgs),
    /// Frequency response about the static equilibrium to one harmonic input.
    Frf(frf::FrfArgs),
    /// Time history under prescribed inputs, from the static equilibrium by default.
    Simulate(simulate::SimulateArgs),
    /// Static equilibria along one parameter: coordinates, constraint forces, outputs and
    /// natural frequencies at each value (a knee's passive flexion).
    Sweep(sweep::SweepArgs),
    /// Natural frequencies of many subjects whose parameters are drawn from distributions
    /// (inter-subject variability), in parallel: statistics, percentiles, histograms.
    Population(population::PopulationArgs),
    /// A frequency weighting of ISO 2631-1 (whole body) or ISO 5349-1 (hand-arm), tabulated.
    Weighting(weighting::WeightingArgs),
    /// Weighted r.m.s., MTVV, VDV, crest factor, A(8) and the EU Directive's action and limit
    /// values, of a measured signal or of a model's simulated response.
    Exposure(exposure::ExposureArgs),
}

/// What every command can reach: the models.
pub struct Context {
    /// The models the command line knows.
    pub catalog: Catalog,
}

/// A model opened for a command: its catalog entry, the preset and the model with any
/// parameter file applied.
pub struct Opened {
    /// The catalog entry.
    pub info: ModelInfo,
    /// The preset used.
    pub preset: String,
    /// The model.
    pub model: Box<dyn DynModel>,
}

impl Context {
    /// The model named by `args` (an id of the catalog), with its preset and parameter file.
    pub fn open(&self, args: &ModelArgs) -> Result<Opened, CliError> {
        let info = self.find(&args.id)?;
        let mut opened = self.open_info(&info, args.preset.as_deref())?;
        if let Some(path) = &args.params {
            params::apply(opened.model.as_mut(), path)?;
        }
        Ok(opened)
    }

    /// The catalog entry `id`, or the model file `id` (a path ending in `.rs`), read and
    /// derived now.
    pub fn find(&self, id: &str) -> Result<ModelInfo, CliError> {
        if let Some(info) = self.catalog.find(id) {
            return Ok(info.clone());
        }
        if id.ends_with(".rs") {
            return model_file(id);
        }
        Err(usage(format!(
            "unknown model '{id}' (models: {}, or a model file NAME.rs)",
            self.catalog.ids().join(", ")
        )))
    }

    /// The model of `info` with `preset` (or its default).
    pub fn open_info(&self, info: &ModelInfo, preset: Option<&str>) -> Result<Opened, CliError> {
        let preset = match preset.or(info.default_preset()) {
            Some(p) => p.to_string(),
            None => {
                return Err(usage(format!(
                    "model '{}' has no presets: add a `#[preset] fn NAME() -> Params` to it",
                    info.id
                )));
            }
        };
        let model = info.build(&preset).ok_or_else(|| {
            usage(format!(
                "model '{}' has no preset '{preset}' (presets: {})",
                info.id,
                info.presets.join(", ")
            ))
        })?;
        Ok(Opened {
            info: info.clone(),
            preset,
            model,
        })
    }
}

/// The catalog entry of the model file at `path`: its module read, derived and lowered by the
/// macro's engine, evaluated through the tapes. Its errors are the macro's, each as
/// `FILE:LINE:COL: message` with the line and a caret (a usage error).
fn model_file(path: &str) -> Result<ModelInfo, CliError> {
    use crate::biovib_core::interpreted::ModelFile;
    let file = ModelFile::read(std::path::Path::new(path)).map_err(|errors| {
        usage(
            errors
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("\n"),
        )
    })?;
    let (title, description) = crate::catalog::title_and_description(&file.doc);
    let title = if title.is_empty() {
        file.name.clone()
    } else {
        title
    };
    let presets = file.presets.iter().map(|(n, _)| n.clone()).collect();
    Ok(ModelInfo::new(
        path,
        title,
        format!("model file {path}"),
        description,
        presets,
        std::sync::Arc::new(move |preset| {
            file.build(preset)
                .map(|m| Box::new(m) as Box<dyn crate::DynModel>)
        }),
    ))
}

/// Runs the command line on `args` (the program name first) with the seed's models.
pub fn main() -> ExitCode {
    main_with(crate::models::catalog())
}

/// Runs the command line on the process's arguments with `catalog`'s models, printing errors
/// as one line on stderr; returns the exit code.
pub fn main_with(catalog: Catalog) -> ExitCode {
    let stdout = io::stdout();
    let mut out = io::BufWriter::new(stdout.lock());
    let result = run(&Context { catalog }, std::env::args_os(), &mut out)
        .and_then(|()| out.flush().map_err(CliError::from));
    match result {
        Ok(()) | Err(CliError::Closed) => ExitCode::SUCCESS,
        Err(e) => {
            drop(out);
            let _ = writeln!(io::stderr(), "biovib: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// Parses `args` and runs the command, writing its output to `out`.
pub fn run(
    ctx: &Context,
    args: impl IntoIterator<Item = OsString>,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            return match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    write!(out, "{}", e.render())?;
                    Ok(())
                }
                _ => Err(usage(args::one_line(&e))),
            };
        }
    };
    match cli.command {
        Command::List(a) => a.run(ctx, out),
        Command::Report(a) => a.run(ctx, out),
        Command::Params(a) => a.run(ctx, out),
        Command::Equations(a) => a.run(ctx, out),
        Command::Modes(a) => a.run(ctx, out),
        Command::New(a) => a.run(ctx, out),
        Command::Linearize(a) => a.run(ctx, out),
        Command::Frf(a) => a.run(ctx, out),
        Command::Simulate(a) => a.run(ctx, out),
        Command::Eval(a) => a.run(ctx, out),
        Command::Sweep(a) => a.run(ctx, out),
        Command::Population(a) => a.run(ctx, out),
        Command::Weighting(a) => a.run(ctx, out),
        Command::Exposure(a) => a.run(ctx, out),
    }
}

/// Scientific notation as people print it: `1.0136e+00`.
pub(crate) fn sci(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let e: i32 = e.parse().unwrap_or(0);
            format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
        }
        None => s,
    }
}

/// A number with four decimals when that reads well, in scientific notation otherwise.
pub(crate) fn readable(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        sci(v, 4)
    }
}

/// Pretty JSON text with a final newline.
pub(crate) fn json(out: &mut dyn Write, value: &serde_json::Value) -> Result<(), CliError> {
    serde_json::to_writer_pretty(&mut *out, value).map_err(io::Error::from)?;
    writeln!(out)?;
    Ok(())
}
