//! `biovib sweep`: static equilibria along one parameter — coordinates, constraint forces,
//! outputs and natural frequencies at each value (a knee's passive flexion).

use std::io::Write;

use serde_json::{Map, Value, json};

use super::args::{ModelArgs, finite, points};
use super::frf::FrfFormat;
use super::{CliError, Context, usage};
use crate::analysis::{SweepError, equilibrium_path, parameter_values};
use crate::biovib_core::flat_unit;

/// `biovib sweep <id> --param NAME --from A --to B [--points N]`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// The parameter to sweep (flattened name, `k_0` for an array element; see `biovib params`).
    #[arg(long)]
    param: String,
    /// First value, in the parameter's unit (SI: rad for an angle); the values may descend.
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    from: f64,
    /// Last value.
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    to: f64,
    /// Number of values, evenly spaced (at least 2).
    #[arg(long, default_value = "10", allow_hyphen_values = true, value_parser = points)]
    points: usize,
    /// Output format (text shows coordinates, multipliers and frequencies; json and csv add
    /// every output).
    #[arg(long, value_enum, default_value = "text")]
    format: FrfFormat,
}

impl SweepArgs {
    pub fn run(&self, ctx: &Context, out: &mut dyn Write) -> Result<(), CliError> {
        let values = parameter_values(self.from, self.to, self.points)
            .map_err(|e| usage(format!("--from/--to/--points: {e}")))?;
        let mut o = ctx.open(&self.model)?;
        let id = o.info.id.clone();
        let model = o.model.as_mut();
        let path = equilibrium_path(model, &self.param, &values).map_err(|e| match e {
            SweepError::UnknownParameter { .. } => usage(format!("--param: {e}")),
            other => CliError::Failed(format!("{id}: {other}")),
        })?;
        let model = o.model.as_ref();
        for p in &path {
            for &k in &o.info.contacts {
                if let Some(&l) = p.multipliers.get(k).filter(|l| **l < 0.0) {
                    eprintln!(
                        "warning: {id}: at {} = {} the contact force lambda_{k} is negative ({}): \
                         the contact would pull, so this equilibrium is not physical",
                        self.param,
                        super::readable(p.value),
                        super::readable(l)
                    );
                }
            }
        }
        let coords = model.coordinates();
        let outputs = model.outputs();
        let k = model.constraint_count();
        let modes = path
            .iter()
            .map(|p| p.modes.undamped.freq_hz.len())
            .max()
            .unwrap_or(0);
        let param_unit = flat_unit(model.parameter_fields(), &self.param);
        let mut header = vec![self.param.clone()];
        header.extend(coords.iter().map(|c| c.to_string()));
        header.extend((0..k).map(|j| format!("lambda_{j}")));
        let text_columns = header.len();
        header.extend(outputs.iter().map(|c| c.to_string()));
        header.extend((1..=modes).map(|j| format!("f{j}_hz")));
        let rows: Vec<Vec<f64>> = path
            .iter()
            .map(|p| {
                let mut row = vec![p.value];
                row.extend(&p.state.q);
                row.extend(&p.multipliers);
                row.extend(&p.outputs);
                let f = &p.modes.undamped.freq_hz;
                row.extend((0..modes).map(|j| f.get(j).copied().unwrap_or(f64::NAN)));
                row
            })
            .collect();
        match self.format {
            FrfFormat::Json => {
                let mut columns = Map::new();
                for (j, name) in header.iter().enumerate() {
                    let column: Vec<Value> = rows
                        .iter()
                        .map(|r| {
                            if r[j].is_finite() {
                                json!(r[j])
                            } else {
                                Value::Null
                            }
                        })
                        .collect();
                    columns.insert(name.clone(), Value::Array(column));
                }
                let mut units = Map::new();
                units.insert(self.param.clone(), json!(param_unit));
                for c in &coords {
                    units.insert(
                        c.to_string(),
                        json!(flat_unit(model.coordinate_fields(), c)),
                    );
                }
                for y in &outputs {
                    units.insert(y.to_string(), json!(flat_unit(model.output_fields(), y)));
                }
                super::json(
                    out,
                    &json!({
                        "id": id,
                        "preset": o.preset,
                        "parameter": self.param,
                        "columns": Value::Object(columns),
                        "units": Value::Object(units),
                    }),
                )
            }
            FrfFormat::Csv => {
                writeln!(out, "{}", header.join(","))?;
                for r in &rows {
                    let cells: Vec<String> = r.iter().map(|v| format!("{v:?}")).collect();
                    writeln!(out, "{}", cells.join(","))?;
                }
                Ok(())
            }
            FrfFormat::Text => {
                writeln!(
                    out,
                    "{id} (preset {}): static equilibria along {} [{param_unit}]\n",
                    o.preset, self.param
                )?;
                let shown: Vec<&String> = header[..text_columns]
                    .iter()
                    .chain(&header[header.len() - modes..])
                    .collect();
                let line: Vec<String> = shown.iter().map(|h| format!("{h:>13}")).collect();
                writeln!(out, "{}", line.join(" "))?;
                for r in &rows {
                    let cells: Vec<String> = r[..text_columns]
                        .iter()
                        .chain(&r[r.len() - modes..])
                        .map(|v| format!("{:>13}", super::sci(*v, 5)))
                        .collect();
                    writeln!(out, "{}", cells.join(" "))?;
                }
                Ok(())
            }
        }
    }
}
