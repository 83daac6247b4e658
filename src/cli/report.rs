//! `biovib report`: the HTML report of models (see [`crate::report`]), written into a directory
//! that is replaced whole or not at all.

use std::io::Write;
use std::path::PathBuf;

use serde_json::Value;

use super::files::AtomicDir;
use super::progress::Progress;
use super::{CliError, Context, usage};
use crate::catalog::ModelInfo;
use crate::report::{ModelReport, page};

/// `biovib report [--out DIR] [--models ID,…] [--params FILE]`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Directory to write: created with any missing parent directories, or replaced whole if
    /// it is empty or an earlier report (any other directory or file is refused).
    #[arg(long, default_value = "report")]
    out: PathBuf,
    /// Only these models (comma-separated ids).
    #[arg(long, value_delimiter = ',')]
    models: Option<Vec<String>>,
    /// Parameter file (.toml or .json) applied to every model of the report (each must
    /// accept it: use with --models).
    #[arg(long)]
    params: Option<PathBuf>,
}

impl ReportArgs {
    fn chosen(&self, ctx: &Context) -> Result<Vec<ModelInfo>, CliError> {
        let Some(ids) = &self.models else {
            return Ok(ctx.catalog.iter().cloned().collect());
        };
        let mut v: Vec<ModelInfo> = Vec::new();
        for id in ids {
            let info = ctx.find(id).map_err(|e| usage(format!("--models: {e}")))?;
            if v.iter().any(|m| m.id == info.id) {
                return Err(usage(format!("--models: '{id}' is given twice")));
            }
            v.push(info);
        }
        if v.is_empty() {
            return Err(usage("--models: no models given"));
        }
        Ok(v)
    }

    pub fn run(&self, ctx: &Context, out: &mut dyn Write) -> Result<(), CliError> {
        let chosen = self.chosen(ctx)?;
        let params = self.params.as_deref();
        let shown = params.map(|p| p.display().to_string());
        // Every model and preset is opened, with the parameter file applied, before any work.
        let mut opened = Vec::with_capacity(chosen.len());
        for info in &chosen {
            let mut presets = Vec::new();
            for p in &info.presets {
                let mut o = ctx.open_info(info, Some(p))?;
                if let Some(path) = params {
                    super::params::apply(o.model.as_mut(), path)
                        .map_err(|e| usage(format!("--params (model {}): {e}", info.id)))?;
                }
                presets.push((p.clone(), o.model));
            }
            opened.push((info, presets));
        }
        let tables: Value = serde_json::from_str(crate::models::SEED_TABLES_JSON)
            .map_err(|e| CliError::Failed(e.to_string()))?;
        let mut dir = AtomicDir::create("--out", &self.out)?;
        let mut progress = Progress::items(opened.len());
        let mut reports = Vec::with_capacity(opened.len());
        for (done, (info, mut presets)) in opened.into_iter().enumerate() {
            progress.message(&info.id);
            let (preset, model) = presets.remove(0);
            // The comparison is drawn with both models' default parameters only.
            let compared = match (&info.comparison, params) {
                (Some(c), None) => Some(ctx.open_info(&ctx.find(&c.other)?, None)?.model),
                _ => None,
            };
            let report = ModelReport::new(
                info,
                &preset,
                model.as_ref(),
                &presets,
                shown.as_deref(),
                &tables,
                compared.as_deref(),
            )
            .map_err(|e| CliError::Failed(format!("report: {e}")))?;
            for f in &report.figures {
                dir.write(&f.file, &f.bytes)?;
            }
            reports.push(report);
            progress.update((done + 1) as f64);
        }
        progress.finish();
        dir.write("index.html", page(&reports).as_bytes())?;
        dir.commit()?;
        writeln!(
            out,
            "report of {} models written to {}",
            reports.len(),
            self.out.join("index.html").display()
        )?;
        Ok(())
    }
}
