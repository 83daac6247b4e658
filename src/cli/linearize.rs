//! `biovib linearize`: M, C, K and the input matrices about the equilibrium (or a given
//! state), and the first-order state space A, B — as JSON, CSV or a MATLAB script to paste
//! into an `eig` session.

use std::io::Write;
use std::path::PathBuf;

use nalgebra::DMatrix;
use serde_json::{Map, Value, json};

use super::args::{ModelArgs, Numbers, numbers};
use super::files::AtomicFile;
use super::{CliError, Context, usage};
use crate::analysis::{equilibrium, state_space};
use crate::{DynModel, DynState};

/// Output formats of `linearize`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearFormat {
    Json,
    Csv,
    Matlab,
}

/// `biovib linearize <id> [--q … --qd …] [--format json|csv|matlab] [--out FILE]`.
#[derive(clap::Args, Debug)]
pub struct LinearizeArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Linearise at these coordinates instead of the static equilibrium (with --qd).
    #[arg(long, allow_hyphen_values = true, value_parser = numbers, requires = "qd")]
    q: Option<Numbers>,
    /// Velocities of the state given with --q.
    #[arg(long, allow_hyphen_values = true, value_parser = numbers, requires = "q")]
    qd: Option<Numbers>,
    /// Output format: JSON, CSV (`matrix,row,column,value`) or a MATLAB script.
    #[arg(long, value_enum, default_value = "json")]
    format: LinearFormat,
    /// Write to this file instead of standard output (whole or not at all).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// A named matrix of the output.
struct Named {
    name: &'static str,
    value: DMatrix<f64>,
}

impl LinearizeArgs {
    fn state(&self, id: &str, model: &dyn DynModel) -> Result<(DynState, &'static str), CliError> {
        let n = model.dof();
        match (&self.q, &self.qd) {
            (Some(q), Some(qd)) => {
                for (flag, v) in [("--q", q), ("--qd", qd)] {
                    if v.0.len() != n {
                        return Err(usage(format!(
                            "{flag} needs {n} values ({}), got {}",
                            model.coordinates().join(", "),
                            v.0.len()
                        )));
                    }
                }
                let mut s = DynState::zeros(n, model.input_count());
                s.q.clone_from(&q.0);
                s.qd.clone_from(&qd.0);
                Ok((s, "state"))
            }
            _ => Ok((
                equilibrium(model).map_err(|e| CliError::Failed(format!("{id}: {e}")))?,
                "equilibrium",
            )),
        }
    }

    pub fn run(&self, ctx: &Context, out: &mut dyn Write) -> Result<(), CliError> {
        let o = ctx.open(&self.model)?;
        let id = o.info.id.clone();
        let model = o.model.as_ref();
        let mut file = match &self.out {
            Some(path) => Some(AtomicFile::create("--out", path)?),
            None => None,
        };
        let (s, at) = self.state(&id, model)?;
        let mut qdd = vec![0.0; model.dof()];
        model
            .accelerations(&s, &mut qdd)
            .map_err(|e| CliError::Failed(format!("{id}: {e}")))?;
        let lin = model
            .linearize(&s, &qdd)
            .map_err(|e| CliError::Failed(format!("{id}: {e}")))?;
        let mut matrices = vec![
            Named {
                name: "M",
                value: lin.m.clone(),
            },
            Named {
                name: "C",
                value: lin.c.clone(),
            },
            Named {
                name: "K",
                value: lin.k.clone(),
            },
            Named {
                name: "B_u",
                value: lin.b_u.clone(),
            },
            Named {
                name: "B_ud",
                value: lin.b_ud.clone(),
            },
            Named {
                name: "B_udd",
                value: lin.b_udd.clone(),
            },
        ];
        if model.constraint_count() > 0 {
            matrices.push(Named {
                name: "Phi_q",
                value: lin.phi_q.clone(),
            });
            matrices.push(Named {
                name: "Phi_u",
                value: lin.phi_u.clone(),
            });
        }
        let coords = model.coordinates();
        let inputs = model.inputs();
        let (space, why_not) = match state_space(&lin) {
            Ok(ss) => {
                let state: Vec<String> = coords
                    .iter()
                    .map(|c| c.to_string())
                    .chain(ss.massive.iter().map(|&i| format!("{}_dot", coords[i])))
                    .collect();
                let input: Vec<String> = ["", "_dot", "_ddot"]
                    .iter()
                    .flat_map(|d| inputs.iter().map(move |u| format!("{u}{d}")))
                    .collect();
                matrices.push(Named {
                    name: "A",
                    value: ss.a.clone(),
                });
                matrices.push(Named {
                    name: "B",
                    value: ss.b.clone(),
                });
                (Some((state, input)), None)
            }
            Err(e) => (None, Some(e.to_string())),
        };
        let writer: &mut dyn Write = match &mut file {
            Some(f) => f.writer(),
            None => &mut *out,
        };
        match self.format {
            LinearFormat::Json => {
                let mut m = Map::new();
                for named in &matrices {
                    m.insert(named.name.to_string(), rows(&named.value));
                }
                let mut v = json!({
                    "id": id,
                    "preset": o.preset,
                    "at": at,
                    "q": s.q,
                    "qd": s.qd,
                    "coordinates": coords,
                    "inputs": inputs,
                    "matrices": Value::Object(m),
                });
                match (&space, &why_not) {
                    (Some((state, input)), _) => {
                        v["state_space"] = json!({ "state": state, "inputs": input });
                    }
                    (None, Some(reason)) => v["state_space"] = json!({ "missing": reason }),
                    _ => {}
                }
                super::json(writer, &v)?;
            }
            LinearFormat::Csv => {
                writeln!(writer, "matrix,row,column,value")?;
                for named in &matrices {
                    for i in 0..named.value.nrows() {
                        for j in 0..named.value.ncols() {
                            writeln!(writer, "{},{i},{j},{:?}", named.name, named.value[(i, j)])?;
                        }
                    }
                }
            }
            LinearFormat::Matlab => {
                writeln!(
                    writer,
                    "% biovib linearize {id} (preset {}), at the {at}: M q'' + C q' + K q = B_u u + B_ud u' + B_udd u''",
                    o.preset
                )?;
                writeln!(writer, "% coordinates: {}", coords.join(", "))?;
                writeln!(writer, "% inputs: {}", inputs.join(", "))?;
                match (&space, &why_not) {
                    (Some((state, input)), _) => {
                        writeln!(writer, "% x' = A x + B w, x = [{}]", state.join("; "))?;
                        writeln!(writer, "% w = [{}]", input.join("; "))?;
                    }
                    (None, Some(reason)) => writeln!(writer, "% no A, B: {reason}")?,
                    _ => {}
                }
                for named in &matrices {
                    writeln!(writer, "{} = {};", named.name, matlab(&named.value))?;
                }
                writeln!(
                    writer,
                    "% natural frequencies [Hz]: sqrt(eig(K, M)) / (2*pi)"
                )?;
            }
        }
        if let (Some(f), Some(path)) = (file, &self.out) {
            f.commit()?;
            writeln!(out, "{id}: linearisation written to {}", path.display())?;
        }
        Ok(())
    }
}

/// A matrix as rows of numbers.
fn rows(m: &DMatrix<f64>) -> Value {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| json!(m[(i, j)])).collect::<Vec<_>>())
        .collect()
}

/// A MATLAB literal: `[a, b; c, d]`, every digit kept; `zeros(r, c)` when empty.
fn matlab(m: &DMatrix<f64>) -> String {
    if m.nrows() == 0 || m.ncols() == 0 {
        return format!("zeros({}, {})", m.nrows(), m.ncols());
    }
    let rows: Vec<String> = (0..m.nrows())
        .map(|i| {
            (0..m.ncols())
                .map(|j| format!("{:?}", m[(i, j)]))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect();
    format!("[{}]", rows.join("; "))
}
