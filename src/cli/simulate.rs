//! `biovib simulate`: time histories under prescribed inputs, streamed as they are computed.

use std::io::Write;
use std::path::PathBuf;

use serde_json::{Map, Value, json};

use super::args::{ModelArgs, Numbers, PlotArgs, count, finite, numbers, positive};
use super::files::AtomicFile;
use super::progress::Progress;
use super::{CliError, Context, usage};
use crate::DynModel;
use crate::analysis::{
    ATOL_RANGE, Column, Columns, DEFAULT_MAX_STEPS, Method, Options, OutputTimes, Quantity,
    RTOL_RANGE, Sample, Samples, Signal, SimulationError, equilibrium, simulate_into,
};
use crate::symbolic::format_number;

/// Output formats of `simulate`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SimFormat {
    Csv,
    Json,
}

/// Integration methods on the command line.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    Auto,
    Exact,
    Tsit45,
    Bdf,
    TrBdf2,
    Esdirk34,
    Rk4,
    Kinematic,
}

impl MethodArg {
    fn method(self) -> Method {
        match self {
            MethodArg::Auto => Method::Auto,
            MethodArg::Exact => Method::Exact,
            MethodArg::Tsit45 => Method::Tsit45,
            MethodArg::Bdf => Method::Bdf,
            MethodArg::TrBdf2 => Method::TrBdf2,
            MethodArg::Esdirk34 => Method::Esdirk34,
            MethodArg::Rk4 => Method::Rk4,
            MethodArg::Kinematic => Method::Kinematic,
        }
    }
}

/// Most numbers a JSON result may hold (it is built in memory; CSV is streamed).
const JSON_NUMBERS: f64 = 5e7;
/// Most points a plot of a time history draws (longer runs are thinned evenly).
const PLOT_POINTS: usize = 20_000;

/// `biovib simulate <id> --t-end T --dt-out DT [--excitation U=SIGNAL]… [--out FILE]`.
// The fields' comments are the command's help text, written for a terminal: their `[…]` and
// `<…>` are the usual placeholders of a command line, not rustdoc's links or HTML.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    plot: PlotArgs,
    /// INPUT=SIGNAL: sine:amplitude=A,frequency=F[,phase=DEG] | multisine:A@F[@DEG]+… |
    /// sweep:amplitude=A,from=F0,to=F1,duration=T[,log] | csv:FILE | zero (repeatable).
    #[arg(long = "excitation", allow_hyphen_values = true)]
    excitations: Vec<String>,
    /// End time, s.
    #[arg(long = "t-end", allow_hyphen_values = true, value_parser = positive)]
    t_end: f64,
    /// Output interval, s.
    #[arg(long = "dt-out", allow_hyphen_values = true, value_parser = positive)]
    dt_out: f64,
    /// Initial coordinates (default: the static equilibrium).
    #[arg(long, allow_hyphen_values = true, value_parser = numbers)]
    q0: Option<Numbers>,
    /// Initial velocities (default: zero).
    #[arg(long, allow_hyphen_values = true, value_parser = numbers)]
    qd0: Option<Numbers>,
    /// Integration method (auto: exact for linear models, else TR-BDF2 when stiff, Tsit45
    /// otherwise).
    #[arg(long, value_enum, default_value = "auto")]
    method: MethodArg,
    /// Step of the fixed-step RK4 (with --method rk4), s (default: the output interval / 10).
    #[arg(long = "rk4-step", allow_hyphen_values = true, value_parser = positive)]
    rk4_step: Option<f64>,
    /// Relative tolerance of the adaptive methods (1e-14 to 0.1).
    #[arg(long, default_value = "1e-8", allow_hyphen_values = true, value_parser = finite)]
    rtol: f64,
    /// Absolute tolerance of the adaptive methods (1e-20 to 1), in the coordinates' units.
    #[arg(long, default_value = "1e-10", allow_hyphen_values = true, value_parser = finite)]
    atol: f64,
    /// Most integration steps; a run estimated to need more is refused before it starts
    /// (default 5e7).
    #[arg(long = "max-steps", value_parser = count)]
    max_steps: Option<u64>,
    /// Columns to write after `t`, comma-separated (default: all — the coordinates, their
    /// `_dot` and `_ddot`, the `force_<input>`s, the `lambda_<k>`s, the outputs with their
    /// `_dot` and `_ddot`).
    #[arg(long, value_delimiter = ',')]
    columns: Option<Vec<String>>,
    /// Output format (CSV is written as it is computed; JSON is built in memory).
    #[arg(long, value_enum, default_value = "csv")]
    format: SimFormat,
    /// Write to this file instead of standard output: whole or not at all, replacing the file
    /// (other hard links to it keep the old contents) and keeping its permissions.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// `U=SPEC` for each input; `csv:FILE` is read here.
pub(crate) fn signals(model: &dyn DynModel, specs: &[String]) -> Result<Vec<Signal>, CliError> {
    let inputs = model.inputs();
    let mut out = vec![Signal::Zero; inputs.len()];
    let mut seen = vec![false; inputs.len()];
    for spec in specs {
        let Some((name, signal)) = spec.split_once('=') else {
            return Err(usage(format!("--excitation: '{spec}' is not INPUT=SIGNAL")));
        };
        let Some(k) = inputs.iter().position(|i| *i == name.trim()) else {
            let known = if inputs.is_empty() {
                "the model has no inputs".to_string()
            } else {
                format!("inputs: {}", inputs.join(", "))
            };
            return Err(usage(format!(
                "--excitation: unknown input '{}' ({known})",
                name.trim()
            )));
        };
        if std::mem::replace(&mut seen[k], true) {
            return Err(usage(format!(
                "--excitation: input '{}' is given twice",
                inputs[k]
            )));
        }
        let sig = match signal.trim().strip_prefix("csv:") {
            Some(file) if file.trim().is_empty() => {
                return Err(usage(format!(
                    "--excitation {}: csv: needs a file name (csv:FILE)",
                    inputs[k]
                )));
            }
            Some(file) => {
                let text = std::fs::read_to_string(file).map_err(|e| {
                    usage(format!(
                        "--excitation {}: cannot read {file}: {e}",
                        inputs[k]
                    ))
                })?;
                Signal::Samples(
                    Samples::from_csv(&text)
                        .map_err(|e| usage(format!("--excitation {}: {file}: {e}", inputs[k])))?,
                )
            }
            None => Signal::parse(signal.trim())
                .map_err(|e| usage(format!("--excitation {}: {e}", inputs[k])))?,
        };
        sig.check_finite()
            .map_err(|e| usage(format!("--excitation {}: {e}", inputs[k])))?;
        out[k] = sig;
    }
    Ok(out)
}

/// Times and the chosen columns of a run, column by column.
type Collected = (Vec<f64>, Vec<Vec<f64>>);

/// The run's samples as they arrive: the chosen columns computed, streamed as CSV or collected
/// for JSON, and the coordinates thinned for the plot.
struct Recorder<'a> {
    model: &'a dyn DynModel,
    columns: Columns,
    chosen: Vec<Quantity>,
    row: Vec<f64>,
    format: SimFormat,
    writer: &'a mut dyn Write,
    json: Option<Collected>,
    stride: usize,
    index: usize,
    plot: Option<(Vec<f64>, Vec<Vec<f64>>)>,
    line: String,
    /// The CSV header, written with the first sample (so that a run refused before it starts
    /// writes nothing).
    header: Option<String>,
    /// Least and largest value of each multiplier over the samples.
    multiplier_range: Vec<(f64, f64)>,
    /// For each contact multiplier (its index): samples where it pulls, and the first time.
    lift_off: Vec<LiftOff>,
}

/// Where a contact force went negative: the contact would pull (the bodies separate).
#[derive(Clone, Copy, Debug)]
struct LiftOff {
    multiplier: usize,
    samples: usize,
    first_t: Option<f64>,
}

impl Recorder<'_> {
    fn sample(&mut self, sample: &Sample<'_>) -> std::io::Result<()> {
        use std::fmt::Write as _;
        let t = sample.t();
        self.columns
            .values(self.model, sample, &self.chosen, &mut self.row)
            .map_err(std::io::Error::other)?;
        let values = self.row.iter();
        match self.format {
            SimFormat::Csv => {
                if let Some(h) = self.header.take() {
                    self.writer.write_all(h.as_bytes())?;
                }
                self.line.clear();
                // Shortest round-trip form: exact, and compact for very large or small numbers.
                let _ = write!(self.line, "{t:?}");
                for v in values {
                    let _ = write!(self.line, ",{v:?}");
                }
                self.line.push('\n');
                self.writer.write_all(self.line.as_bytes())?;
            }
            SimFormat::Json => {
                let (ts, columns) = self.json.as_mut().expect("collecting");
                ts.push(t);
                for (column, v) in columns.iter_mut().zip(values) {
                    column.push(*v);
                }
            }
        }
        for (range, &l) in self.multiplier_range.iter_mut().zip(sample.multipliers) {
            *range = (range.0.min(l), range.1.max(l));
        }
        for c in &mut self.lift_off {
            if sample
                .multipliers
                .get(c.multiplier)
                .is_some_and(|&l| l < 0.0)
            {
                c.samples += 1;
                c.first_t.get_or_insert(t);
            }
        }
        if let Some((ts, q)) = &mut self.plot
            && self.index.is_multiple_of(self.stride)
        {
            ts.push(t);
            for (column, v) in q.iter_mut().zip(sample.q()) {
                column.push(*v);
            }
        }
        self.index += 1;
        Ok(())
    }
}

impl SimulateArgs {
    /// Checks every argument that needs no model, before any work.
    fn check(&self) -> Result<OutputTimes, CliError> {
        if self.rk4_step.is_some() && self.method != MethodArg::Rk4 {
            return Err(usage("--rk4-step applies to --method rk4 only"));
        }
        for (flag, v, (lo, hi)) in [
            ("--rtol", self.rtol, RTOL_RANGE),
            ("--atol", self.atol, ATOL_RANGE),
        ] {
            if !(v >= lo && v <= hi) {
                return Err(usage(format!(
                    "{flag}: {} is out of range (from {} to {})",
                    format_number(v),
                    format_number(lo),
                    format_number(hi)
                )));
            }
        }
        if self.dt_out > self.t_end {
            return Err(usage(format!(
                "--dt-out: {} s is longer than --t-end ({} s)",
                format_number(self.dt_out),
                format_number(self.t_end)
            )));
        }
        if let Some(h) = self.rk4_step {
            let steps = self.t_end / h;
            let limit = self.max_steps.unwrap_or(DEFAULT_MAX_STEPS);
            if steps > limit as f64 {
                return Err(usage(format!(
                    "--rk4-step: {} s needs {steps:.1e} steps to reach --t-end, more than --max-steps ({limit})",
                    format_number(h)
                )));
            }
        }
        OutputTimes::new(self.t_end, self.dt_out).map_err(|e| usage(format!("--dt-out: {e}")))
    }

    pub fn run(&self, ctx: &Context, out: &mut dyn Write) -> Result<(), CliError> {
        let times = self.check()?;
        let plot_format = self.plot.format()?;
        let o = ctx.open(&self.model)?;
        let model = o.model.as_ref();
        let id = &o.info.id;
        let n = model.dof();
        let coords = model.coordinates();
        let inputs = signals(model, &self.excitations)?;
        for (flag, v) in [("--q0", &self.q0), ("--qd0", &self.qd0)] {
            if let Some(v) = v
                && v.0.len() != n
            {
                return Err(usage(format!(
                    "{flag} needs {n} values ({}), got {}",
                    coords.join(", "),
                    v.0.len()
                )));
            }
        }
        let columns = Columns::of(model);
        let chosen: Vec<&Column> = match &self.columns {
            None => columns.all.iter().collect(),
            Some(names) => {
                let mut v = Vec::new();
                for name in names {
                    let name = name.trim();
                    if name == "t" {
                        continue;
                    }
                    let Some(c) = columns.find(name) else {
                        let known: Vec<&str> =
                            columns.all.iter().map(|c| c.name.as_str()).collect();
                        return Err(usage(format!(
                            "--columns: unknown column '{name}' (columns: t, {})",
                            known.join(", ")
                        )));
                    };
                    if v.iter().any(|x: &&Column| x.name == c.name) {
                        return Err(usage(format!("--columns: '{name}' is given twice")));
                    }
                    v.push(c);
                }
                v
            }
        };
        let mut header = vec!["t".to_string()];
        header.extend(chosen.iter().map(|c| c.name.clone()));
        let units: Vec<(String, String)> = std::iter::once(("t".to_string(), "s".to_string()))
            .chain(chosen.iter().map(|c| (c.name.clone(), c.unit.clone())))
            .collect();
        let chosen: Vec<Quantity> = chosen.iter().map(|c| c.quantity).collect();
        if self.format == SimFormat::Json
            && (times.len() as f64) * header.len() as f64 > JSON_NUMBERS
        {
            return Err(usage(format!(
                "--format json: {} samples of {} columns are too many to hold in memory; use --format csv, which is streamed",
                times.len(),
                header.len()
            )));
        }
        let mut file = match &self.out {
            Some(path) => Some(AtomicFile::create("--out", path)?),
            None => None,
        };
        let q0 = match &self.q0 {
            Some(q) => q.0.clone(),
            None => {
                equilibrium(model)
                    .map_err(|e| CliError::Failed(format!("{id}: {e}")))?
                    .q
            }
        };
        let qd0 = self
            .qd0
            .as_ref()
            .map_or_else(|| vec![0.0; n], |q| q.0.clone());
        let options = Options {
            t_end: self.t_end,
            dt_out: self.dt_out,
            rtol: self.rtol,
            atol: self.atol,
            method: self.method.method(),
            rk4_step: self.rk4_step,
            max_steps: Some(self.max_steps.unwrap_or(DEFAULT_MAX_STEPS)),
        };
        let writer: &mut dyn Write = match &mut file {
            Some(f) => f.writer(),
            None => &mut *out,
        };
        let mut recorder = Recorder {
            model,
            columns,
            chosen,
            row: Vec::new(),
            format: self.format,
            writer,
            json: (self.format == SimFormat::Json)
                .then(|| (Vec::new(), vec![Vec::new(); header.len() - 1])),
            stride: times.len().div_ceil(PLOT_POINTS).max(1),
            index: 0,
            plot: plot_format.map(|_| (Vec::new(), vec![Vec::new(); n])),
            line: String::new(),
            header: Some(header.join(",") + "\n"),
            multiplier_range: vec![(f64::INFINITY, f64::NEG_INFINITY); model.constraint_count()],
            lift_off: o
                .info
                .contacts
                .iter()
                .map(|&multiplier| LiftOff {
                    multiplier,
                    samples: 0,
                    first_t: None,
                })
                .collect(),
        };
        let mut progress = Progress::simulated(self.t_end);
        let result = simulate_into(
            model,
            &inputs,
            &q0,
            &qd0,
            &options,
            &mut |t| progress.update(t),
            &mut |sample| recorder.sample(sample),
        );
        progress.finish();
        let summary = result.map_err(|e| match e {
            SimulationError::TooMuchWork { .. } => usage(format!(
                "{id}: {e} (--max-steps, default {DEFAULT_MAX_STEPS})"
            )),
            SimulationError::Output { message } if message.contains("Broken pipe") => {
                CliError::Closed
            }
            SimulationError::InvalidOption { .. }
            | SimulationError::InvalidSignal { .. }
            | SimulationError::NonFiniteInitialState
            | SimulationError::NonFiniteLinearisation
            | SimulationError::NotApplicable(_)
            | SimulationError::NotExact(_) => usage(format!("{id}: {e}")),
            other => CliError::Failed(format!("{id}: {other}")),
        })?;
        let initial = summary.constraints.initial;
        if model.constraint_count() > 0 && (initial.moved_q > 0.0 || initial.moved_qd > 0.0) {
            eprintln!(
                "note: {id}: the initial state was made consistent with the model's constraints, \
                 moving coordinates by up to {} and velocities by up to {}",
                format_number(initial.moved_q),
                format_number(initial.moved_qd)
            );
        }
        for c in recorder.lift_off.iter().filter(|c| c.samples > 0) {
            eprintln!(
                "warning: {id}: contact force lambda_{} is negative (the contact would pull: \
                 the bodies separate) at {} of {} samples, first at t = {} s, least {}; \
                 the model holds the contact, so these samples are not physical",
                c.multiplier,
                c.samples,
                summary.samples,
                format_number(c.first_t.unwrap_or(f64::NAN)),
                format_number(recorder.multiplier_range[c.multiplier].0),
            );
        }
        if let (Some(f), Some((ts, q))) = (plot_format, &recorder.plot) {
            // Motion about the start: the coordinates' static values can dwarf the vibration.
            let series: Vec<(String, Vec<f64>)> = coords
                .iter()
                .zip(q)
                .map(|(c, qj)| (c.to_string(), qj.iter().map(|v| v - qj[0]).collect()))
                .collect();
            let title = format!("{id} ({}): coordinates relative to t = 0", o.preset);
            self.plot.write(crate::plot::time_history(
                f,
                &title,
                &format!("q(t) − q(0) [{}]", crate::report::coordinate_units(model)),
                ts,
                &series,
            ))?;
        }
        if let Some((ts, columns)) = recorder.json.take() {
            let mut v = Map::new();
            v.insert("id".into(), json!(id));
            v.insert("preset".into(), json!(o.preset));
            v.insert("method".into(), json!(summary.method.name()));
            let c = &summary.constraints;
            v.insert(
                "statistics".into(),
                json!({
                    "steps": summary.statistics.steps,
                    "rhs_evaluations": summary.statistics.rhs_evaluations,
                    "jacobian_evaluations": summary.statistics.jacobian_evaluations,
                    "constraint_residual_max": c.residual_max,
                    "constraint_drift_max": c.drift_max,
                    "initial_state_moved": {
                        "q": c.initial.moved_q,
                        "qd": c.initial.moved_qd,
                    },
                    "multipliers": recorder.multiplier_range.iter().map(|(lo, hi)| json!({
                        "min": lo, "max": hi,
                    })).collect::<Vec<_>>(),
                    "lift_off": recorder.lift_off.iter().map(|c| json!({
                        "multiplier": c.multiplier,
                        "samples": c.samples,
                        "first_t": c.first_t,
                    })).collect::<Vec<_>>(),
                }),
            );
            v.insert("t".into(), json!(ts));
            let mut named = Map::new();
            for (name, column) in header.iter().skip(1).zip(columns) {
                named.insert(name.clone(), json!(column));
            }
            v.insert("columns".into(), Value::Object(named));
            let units: Map<String, Value> = units.into_iter().map(|(n, u)| (n, json!(u))).collect();
            v.insert("units".into(), Value::Object(units));
            super::json(recorder.writer, &Value::Object(v))?;
        }
        if let (Some(f), Some(path)) = (file, &self.out) {
            f.commit()?;
            writeln!(
                out,
                "{id}: {} samples to {} s written to {} ({}, {} steps)",
                summary.samples,
                format_number(self.t_end),
                path.display(),
                summary.method.name(),
                summary.statistics.steps
            )?;
        }
        Ok(())
    }
}
