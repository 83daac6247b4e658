//! `biovib frf`: frequency responses about the static equilibrium.

use std::io::Write;

use serde_json::json;

use super::args::{ModelArgs, PlotArgs, finite, points};
use super::{CliError, Context, usage};
use crate::DynModel;
use crate::analysis::{
    FrfError, Response, Weighting, force_unit, frequency_response, linearize_at_equilibrium,
    modes_of, output_response, sweep,
};
use crate::biovib_core::units::{rate, ratio};

/// Output formats of `frf`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FrfFormat {
    Text,
    Json,
    Csv,
}

/// `biovib frf <id> --output … --from HZ --to HZ [--points N] [--log] [--input U]`.
// The fields' comments are the command's help text, written for a terminal: their `[…]` and
// `<…>` are the usual placeholders of a command line, not rustdoc's links or HTML.
#[allow(rustdoc::invalid_html_tags)]
#[derive(clap::Args, Debug)]
pub struct FrfArgs {
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    plot: PlotArgs,
    /// The input to excite (default: the first).
    #[arg(long)]
    input: Option<String>,
    /// transmissibility:<name>, acceleration:<name> (a coordinate or an output of the model),
    /// apparent-mass or impedance.
    #[arg(long)]
    output: String,
    /// Multiply a transmissibility by a frequency weighting (Wk, Wd, Wf, Wc, We, Wj, Wh): the
    /// weighted response per unit of input.
    #[arg(long)]
    weighting: Option<String>,
    /// Lowest frequency, Hz.
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    from: f64,
    /// Highest frequency, Hz.
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    to: f64,
    /// Number of frequencies (at least 2).
    #[arg(long, default_value = "200", allow_hyphen_values = true, value_parser = points)]
    points: usize,
    /// Space the frequencies logarithmically.
    #[arg(long)]
    log: bool,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    format: FrfFormat,
}

/// What `--output` names: a ratio of a coordinate or an output to the input, or a
/// driving-point quantity.
pub(crate) enum Wanted {
    /// `transmissibility:NAME` (or `acceleration:NAME`, the same ratio of accelerations).
    Ratio {
        output: Option<usize>,
        coordinate: Option<usize>,
        acceleration: bool,
    },
    ApparentMass,
    Impedance,
}

/// `transmissibility:<name>`, `acceleration:<name>`, `apparent-mass` or `impedance`; a name is
/// a coordinate or an output.
pub(crate) fn parse_output(model: &dyn DynModel, text: &str) -> Result<Wanted, CliError> {
    match text.split_once(':') {
        Some((kind @ ("transmissibility" | "acceleration"), name)) => {
            let coordinate = model.coordinates().iter().position(|c| *c == name);
            let output = model.outputs().iter().position(|c| *c == name);
            if coordinate.is_none() && output.is_none() {
                let mut known: Vec<&str> = model.coordinates();
                known.extend(model.outputs());
                return Err(usage(format!(
                    "--output: unknown coordinate or output '{name}' (known: {})",
                    known.join(", ")
                )));
            }
            Ok(Wanted::Ratio {
                output,
                coordinate,
                acceleration: kind == "acceleration",
            })
        }
        None if text == "apparent-mass" => Ok(Wanted::ApparentMass),
        None if text == "impedance" => Ok(Wanted::Impedance),
        _ => Err(usage(format!(
            "--output: '{text}' is not transmissibility:<name>, acceleration:<name>, apparent-mass or impedance"
        ))),
    }
}

impl Wanted {
    /// The response's unit for input `input` and the symbol of its magnitude.
    pub(crate) fn unit(&self, model: &dyn DynModel, input: usize) -> (String, &'static str) {
        let input_unit = units_of(model.input_fields())
            .get(input)
            .copied()
            .unwrap_or("")
            .to_string();
        match self {
            Wanted::Ratio {
                output,
                coordinate,
                acceleration,
            } => {
                let unit = match (output, coordinate) {
                    (Some(j), _) => units_of(model.output_fields()).get(*j).copied(),
                    (None, Some(j)) => units_of(model.coordinate_fields()).get(*j).copied(),
                    (None, None) => None,
                }
                .unwrap_or("");
                if *acceleration {
                    (ratio(&rate(unit, 2), &rate(&input_unit, 2)), "|A/A_u|")
                } else {
                    (ratio(unit, &input_unit), "|X/U|")
                }
            }
            Wanted::ApparentMass => (
                ratio(force_unit(&input_unit), &rate(&input_unit, 2)),
                "|apparent mass|",
            ),
            Wanted::Impedance => (
                ratio(force_unit(&input_unit), &rate(&input_unit, 1)),
                "|impedance|",
            ),
        }
    }
}

/// The input named `name` (the first when `None`), or a usage error naming `--input`.
pub(crate) fn input_index(model: &dyn DynModel, name: Option<&str>) -> Result<usize, CliError> {
    let inputs = model.inputs();
    match name {
        Some(name) => inputs.iter().position(|i| *i == name).ok_or_else(|| {
            usage(format!(
                "--input: unknown input '{name}' (inputs: {})",
                inputs.join(", ")
            ))
        }),
        None => Ok(0),
    }
}

/// The unit of each flattened value of a model struct's fields.
fn units_of(fields: &[crate::biovib_core::ParamField]) -> Vec<&str> {
    crate::biovib_core::flat_units(fields)
}

impl FrfArgs {
    pub fn run(&self, ctx: &Context, out: &mut dyn Write) -> Result<(), CliError> {
        let plot_format = self.plot.format()?;
        let o = ctx.open(&self.model)?;
        let model = o.model.as_ref();
        let id = &o.info.id;
        let inputs = model.inputs();
        if inputs.is_empty() {
            return Err(usage(format!("model '{id}' has no inputs to excite")));
        }
        let input = input_index(model, self.input.as_deref())?;
        let wanted = parse_output(model, &self.output)?;
        let weighting = match &self.weighting {
            Some(w) => Some(Weighting::from_name(w).ok_or_else(|| {
                usage(format!(
                    "--weighting: unknown weighting '{w}' (Wk, Wd, Wf, Wc, We, Wj, Wh)"
                ))
            })?),
            None => None,
        };
        if weighting.is_some() && !matches!(wanted, Wanted::Ratio { .. }) {
            return Err(usage(
                "--weighting applies to transmissibility:<name> and acceleration:<name>",
            ));
        }
        let freqs = sweep(self.from, self.to, self.points, self.log)
            .map_err(|e| usage(format!("--from/--to/--points: {e}")))?;
        if matches!(wanted, Wanted::ApparentMass | Wanted::Impedance) && self.from <= 0.0 {
            return Err(usage(
                "--from: apparent mass and impedance are undefined at 0 Hz (they divide by the frequency)",
            ));
        }
        let fail = |e: String| CliError::Failed(format!("{id}: {e}"));
        let (eq, lin) = linearize_at_equilibrium(model).map_err(|e| fail(e.to_string()))?;
        let (unit, symbol) = wanted.unit(model, input);
        let response = match &wanted {
            Wanted::Ratio {
                output, coordinate, ..
            } => match (output, coordinate) {
                (Some(j), _) => {
                    output_response(model, &eq, *j, input).map_err(|e| fail(e.to_string()))?
                }
                (None, Some(j)) => Response::Transmissibility(*j),
                (None, None) => unreachable!("checked when parsed"),
            },
            Wanted::ApparentMass => Response::ApparentMass,
            Wanted::Impedance => Response::Impedance,
        };
        let mut h = frequency_response(&lin, input, &response, &freqs).map_err(|e| match e {
            FrfError::Singular { .. } => fail(e.to_string()),
            other => usage(other.to_string()),
        })?;
        if let Some(w) = weighting {
            for (v, f) in h.values.iter_mut().zip(&freqs) {
                *v *= w.response(*f);
            }
        }
        let (mag, phase) = (h.magnitude(), h.phase_deg());
        if let Some(f) = plot_format {
            let marks = modes_of(&lin, eq.q.clone())
                .map(|a| a.undamped.freq_hz)
                .unwrap_or_default();
            let weighted =
                weighting.map_or(String::new(), |w| format!(" weighted by {}", w.name()));
            let quantity = if unit.is_empty() {
                format!("{symbol}{weighted}")
            } else {
                format!("{symbol}{weighted} [{unit}]")
            };
            let title = format!(
                "{id} ({}): {} for input {}",
                o.preset, self.output, inputs[input]
            );
            self.plot.write(crate::plot::frequency_response(
                f, &title, &quantity, &h.freq_hz, &mag, &phase, self.log, &marks,
            ))?;
        }
        let re: Vec<f64> = h.values.iter().map(|z| z.re).collect();
        let im: Vec<f64> = h.values.iter().map(|z| z.im).collect();
        match self.format {
            FrfFormat::Json => super::json(
                out,
                &json!({
                    "id": id,
                    "preset": o.preset,
                    "input": inputs[input],
                    "output": self.output,
                    "unit": unit,
                    "weighting": weighting.map(|w| w.name()),
                    "freq_hz": h.freq_hz,
                    "re": re,
                    "im": im,
                    "magnitude": mag,
                    "phase_deg": phase,
                }),
            ),
            FrfFormat::Csv => {
                writeln!(out, "freq_hz,re,im,magnitude,phase_deg")?;
                for i in 0..freqs.len() {
                    writeln!(
                        out,
                        "{:?},{:?},{:?},{:?},{:?}",
                        freqs[i], re[i], im[i], mag[i], phase[i]
                    )?;
                }
                Ok(())
            }
            FrfFormat::Text => {
                let weighted =
                    weighting.map_or(String::new(), |w| format!(", weighted by {}", w.name()));
                let unit = if unit.is_empty() {
                    "unit unknown".to_string()
                } else {
                    unit.clone()
                };
                writeln!(
                    out,
                    "{id} (preset {}): {} for input {} [{unit}]{weighted}\n\n        f [Hz]      magnitude   phase [deg]",
                    o.preset, self.output, inputs[input]
                )?;
                for i in 0..freqs.len() {
                    writeln!(
                        out,
                        "{:>14}  {:>13}  {:>11.3}",
                        super::readable(freqs[i]),
                        super::sci(mag[i], 6),
                        phase[i]
                    )?;
                }
                Ok(())
            }
        }
    }
}
