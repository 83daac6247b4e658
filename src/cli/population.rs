//! `biovib population`: the natural frequencies of many subjects whose parameters vary,
//! with their statistics and histograms.

use std::io::Write;

use serde_json::{Map, Value, json};

use super::args::{ModelArgs, PlotArgs};
use super::frf::FrfFormat;
use super::frf::{Wanted, input_index, parse_output};
use super::progress::Progress;
use super::{CliError, Context, readable, sci, usage};
use crate::analysis::{
    Distribution, MAX_SUBJECTS, PeakSearch, PeakTarget, PopulationError, Variation, population,
    summarize, sweep,
};
use crate::biovib_core::flat_unit;

/// `biovib population <id> --vary NAME=DIST … [--samples N] [--seed S]`.
// The fields' comments are the command's help text, written for a terminal: their `[…]` and
// `<…>` are the usual placeholders of a command line, not rustdoc's links or HTML.
#[allow(rustdoc::invalid_html_tags)]
#[derive(clap::Args, Debug)]
pub struct PopulationArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// A parameter and its distribution over the population, NAME=normal(MEAN,SD),
    /// NAME=lognormal(MEDIAN,SIGMA) (σ of the logarithm) or NAME=uniform(LOW,HIGH), in the
    /// parameter's unit (flattened names: `k_0` for an array element; see `biovib params`).
    /// Repeat for several parameters; the others keep the preset's values.
    #[arg(long = "vary", value_name = "NAME=DIST", required = true, value_parser = variation)]
    vary: Vec<Variation>,
    /// Number of subjects.
    #[arg(long, default_value = "1000", value_parser = subjects)]
    samples: usize,
    /// Seed of the draws: the same seed gives the same subjects whatever the thread count.
    #[arg(long, default_value = "1")]
    seed: u64,
    /// Percentiles to report, in percent, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "5,25,50,75,95", value_parser = percent)]
    percentiles: Vec<f64>,
    /// Also find each subject's peak of this frequency response (the syntax of `frf
    /// --output`: transmissibility:<name>, acceleration:<name>, apparent-mass, impedance),
    /// searched over --from … --to (log-spaced --points) and refined between grid points.
    #[arg(long, value_name = "RESPONSE", requires_all = ["from", "to"])]
    peak: Option<String>,
    /// The input the peak's response is to (default: the first).
    #[arg(long, requires = "peak")]
    input: Option<String>,
    /// Lowest frequency of the peak search, Hz.
    #[arg(long, requires = "peak", value_parser = super::args::positive)]
    from: Option<f64>,
    /// Highest frequency of the peak search, Hz.
    #[arg(long, requires = "peak", value_parser = super::args::positive)]
    to: Option<f64>,
    /// Frequencies of the peak search's grid (at least 3).
    #[arg(long, default_value = "200", requires = "peak", value_parser = grid_points)]
    points: usize,
    /// Worker threads (default: one per core).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    threads: Option<u16>,
    /// Output format: text and json give the statistics of every mode (and of the drawn
    /// values); csv gives every subject, one row each.
    #[arg(long, value_enum, default_value = "text")]
    format: FrfFormat,
    /// Histograms of the natural frequencies, one panel per mode.
    #[command(flatten)]
    plot: PlotArgs,
}

fn variation(text: &str) -> Result<Variation, String> {
    let (name, dist) = text
        .split_once('=')
        .ok_or_else(|| format!("'{text}' is not NAME=DISTRIBUTION"))?;
    let distribution: Distribution = dist.parse().map_err(|e: PopulationError| e.to_string())?;
    Ok(Variation {
        parameter: name.trim().to_string(),
        distribution,
    })
}

fn subjects(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_SUBJECTS).contains(&n) => Ok(n),
        _ => Err(format!(
            "'{}' is not a whole number from 1 to {MAX_SUBJECTS}",
            text.trim()
        )),
    }
}

fn grid_points(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (3..=crate::analysis::MAX_POINTS).contains(&n) => Ok(n),
        _ => Err(format!(
            "'{}' is not a whole number from 3 to {}",
            text.trim(),
            crate::analysis::MAX_POINTS
        )),
    }
}

fn percent(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(p) if (0.0..=100.0).contains(&p) => Ok(p),
        _ => Err(format!(
            "'{}' is not a percentage from 0 to 100",
            text.trim()
        )),
    }
}

impl PopulationArgs {
    pub fn run(&self, ctx: &Context, out: &mut dyn Write) -> Result<(), CliError> {
        let plot_format = self.plot.format()?;
        let o = ctx.open(&self.model)?;
        let id = o.info.id.clone();
        let model = o.model.as_ref();
        let analysis = crate::analysis::modal_analysis(model)
            .map_err(|e| CliError::Failed(format!("{id} (preset {}): {e}", o.preset)))?;
        if self.peak.is_some() && analysis.damped.is_none() {
            eprintln!(
                "warning: {id} has no damping: each peak is a natural frequency, and its \
                 magnitude grows without bound as the search closes in (the modes give the \
                 frequencies directly)"
            );
        }
        let nominal = analysis.undamped.freq_hz;
        // The peak search: its response, unit and grid.
        let peak = match &self.peak {
            None => None,
            Some(text) => {
                let wanted = parse_output(model, text).map_err(|e| match e {
                    CliError::Usage(m) => usage(m.replacen("--output", "--peak", 1)),
                    other => other,
                })?;
                if model.input_count() == 0 {
                    return Err(usage(format!("--peak: model '{id}' has no inputs")));
                }
                let input = input_index(model, self.input.as_deref())?;
                let (from, to) = (self.from.unwrap_or(0.0), self.to.unwrap_or(0.0));
                let freq_hz = sweep(from, to, self.points, true)
                    .map_err(|e| usage(format!("--from/--to/--points: {e}")))?;
                let target = match wanted {
                    Wanted::Ratio {
                        output: Some(j), ..
                    } => PeakTarget::Output(j),
                    Wanted::Ratio {
                        coordinate: Some(j),
                        ..
                    } => PeakTarget::Coordinate(j),
                    Wanted::Ratio { .. } => unreachable!("checked when parsed"),
                    Wanted::ApparentMass => PeakTarget::ApparentMass,
                    Wanted::Impedance => PeakTarget::Impedance,
                };
                let (unit, _) = wanted.unit(model, input);
                Some((
                    PeakSearch {
                        input,
                        target,
                        freq_hz,
                    },
                    unit,
                    text.clone(),
                    model.inputs()[input].to_string(),
                ))
            }
        };
        let pool = {
            let mut b = rayon::ThreadPoolBuilder::new();
            if let Some(t) = self.threads {
                b = b.num_threads(t.into());
            }
            b.build()
                .map_err(|e| CliError::Failed(format!("cannot start the worker threads: {e}")))?
        };
        let mut progress = Progress::items(self.samples);
        progress.message("subjects");
        let study = pool.install(|| {
            population(
                model,
                &self.vary,
                self.samples,
                self.seed,
                peak.as_ref().map(|p| &p.0),
                &mut |done| progress.update(done as f64),
            )
        });
        progress.finish();
        let pop = study.map_err(|e| match e {
            PopulationError::AllFailed(_) | PopulationError::NoModes => {
                CliError::Failed(format!("{id}: {e}"))
            }
            other => usage(format!("--vary: {other}")),
        })?;
        if let Some((i, why)) = pop.failures.first() {
            eprintln!(
                "warning: {id}: {} of {} subjects have no modes (their frequencies are left out); \
                 subject {i}: {why}",
                pop.failures.len(),
                pop.len()
            );
        }
        let units: Vec<&str> = pop
            .parameters
            .iter()
            .map(|p| flat_unit(model.parameter_fields(), p))
            .collect();
        let mode_samples: Vec<Vec<f64>> = (0..pop.modes).map(|j| pop.mode(j)).collect();
        match self.format {
            FrfFormat::Csv => {
                let mut header = vec!["subject".to_string()];
                header.extend(pop.parameters.iter().cloned());
                header.extend((1..=pop.modes).map(|j| format!("f{j}_hz")));
                if peak.is_some() {
                    header.extend(["peak_hz".to_string(), "peak_magnitude".to_string()]);
                }
                writeln!(out, "{}", header.join(","))?;
                for i in 0..pop.len() {
                    let mut cells = vec![i.to_string()];
                    cells.extend(pop.subject_values(i).iter().map(|v| format!("{v:?}")));
                    let number = |v: &f64| {
                        if v.is_finite() {
                            format!("{v:?}")
                        } else {
                            String::new()
                        }
                    };
                    cells.extend(pop.subject_frequencies(i).iter().map(number));
                    if let Some((f, h)) = pop.peaks.get(i) {
                        cells.extend([number(f), number(h)]);
                    }
                    writeln!(out, "{}", cells.join(","))?;
                }
            }
            FrfFormat::Json => {
                let stats = |values: &[f64]| -> Value {
                    match summarize(values, &self.percentiles) {
                        None => Value::Null,
                        Some(s) => {
                            let mut pct = Map::new();
                            for (p, v) in &s.percentiles {
                                pct.insert(crate::symbolic::format_number(*p), json!(v));
                            }
                            json!({
                                "count": s.count, "mean": s.mean, "sd": s.sd,
                                "min": s.min, "max": s.max, "percentiles": pct,
                            })
                        }
                    }
                };
                let varied: Vec<Value> = self
                    .vary
                    .iter()
                    .zip(&units)
                    .enumerate()
                    .map(|(k, (v, unit))| {
                        let drawn: Vec<f64> =
                            (0..pop.len()).map(|i| pop.subject_values(i)[k]).collect();
                        json!({
                            "parameter": v.parameter,
                            "distribution": v.distribution.to_string(),
                            "unit": unit,
                            "drawn": stats(&drawn),
                        })
                    })
                    .collect();
                let modes: Vec<Value> = mode_samples
                    .iter()
                    .enumerate()
                    .map(|(j, f)| {
                        json!({
                            "mode": j + 1,
                            "nominal_hz": nominal.get(j),
                            "frequency_hz": stats(f),
                        })
                    })
                    .collect();
                let failures: Vec<Value> = pop
                    .failures
                    .iter()
                    .take(20)
                    .map(|(i, why)| json!({"subject": i, "why": why}))
                    .collect();
                let (peak_f, peak_h) = pop.peak_samples();
                let peak_json = match &peak {
                    None => Value::Null,
                    Some((_, unit, response, input)) => json!({
                        "response": response,
                        "input": input,
                        "unit": unit,
                        "frequency_hz": stats(&peak_f),
                        "magnitude": stats(&peak_h),
                    }),
                };
                super::json(
                    out,
                    &json!({
                        "id": id,
                        "preset": o.preset,
                        "subjects": pop.len(),
                        "peak": peak_json,
                        "seed": self.seed,
                        "varied": varied,
                        "modes": modes,
                        "failed": pop.failures.len(),
                        "failures": failures,
                    }),
                )?;
            }
            FrfFormat::Text => {
                writeln!(
                    out,
                    "{id} (preset {}): {} subjects, seed {}",
                    o.preset,
                    pop.len(),
                    self.seed
                )?;
                for (v, unit) in self.vary.iter().zip(&units) {
                    writeln!(out, "  {} = {} [{unit}]", v.parameter, v.distribution)?;
                }
                if !pop.failures.is_empty() {
                    writeln!(
                        out,
                        "  {} subjects without modes left out",
                        pop.failures.len()
                    )?;
                }
                writeln!(out, "\nnatural frequencies, Hz")?;
                let mut head = vec![
                    format!("{:>4}", "mode"),
                    format!("{:>11}", "nominal"),
                    format!("{:>11}", "mean"),
                    format!("{:>11}", "sd"),
                ];
                head.extend(self.percentiles.iter().map(|p| {
                    format!("{:>11}", format!("p{}", crate::symbolic::format_number(*p)))
                }));
                writeln!(out, "{}", head.join(" "))?;
                // Mean, sd and the percentiles of `values`, after the row's leading cells.
                let row = |mut cells: Vec<String>, values: &[f64]| {
                    let s = summarize(values, &self.percentiles)?;
                    cells.push(format!("{:>11}", readable(s.mean)));
                    cells.push(format!("{:>11}", sci(s.sd, 3)));
                    cells.extend(
                        s.percentiles
                            .iter()
                            .map(|(_, v)| format!("{:>11}", readable(*v))),
                    );
                    Some(cells.join(" "))
                };
                for (j, f) in mode_samples.iter().enumerate() {
                    let nominal = nominal.get(j).map(|v| readable(*v)).unwrap_or_default();
                    if let Some(line) =
                        row(vec![format!("{:>4}", j + 1), format!("{nominal:>11}")], f)
                    {
                        writeln!(out, "{line}")?;
                    }
                }
                if let Some((_, unit, response, input)) = &peak {
                    let (peak_f, peak_h) = pop.peak_samples();
                    writeln!(out, "\npeak of {response} for input {input}")?;
                    writeln!(out, "{:>16} {}", "", head[2..].join(" "))?;
                    let magnitude = format!("|H| [{unit}]");
                    for (name, values) in [("frequency [Hz]", &peak_f), (&magnitude[..], &peak_h)] {
                        if let Some(line) = row(vec![format!("{name:>16}")], values) {
                            writeln!(out, "{line}")?;
                        }
                    }
                }
            }
        }
        if let Some(format) = plot_format {
            let panels: Vec<(String, Vec<f64>)> = mode_samples
                .into_iter()
                .enumerate()
                .map(|(j, f)| (format!("mode {}", j + 1), f))
                .collect();
            let title = format!("{id}: natural frequencies of {} subjects", pop.len());
            self.plot.write(crate::plot::histograms(
                format,
                &title,
                "frequency, Hz",
                &panels,
            ))?;
        }
        Ok(())
    }
}
