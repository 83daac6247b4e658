//! A model's part of the report, computed: everything the page shows, before any HTML.

use serde_json::Value;

use super::ReportError;
use crate::DynModel;
use crate::analysis::{
    Method, Options, Response, Signal, Sine, frequency_response, linearize_at_equilibrium,
    modal_analysis, simulate_dyn, sweep,
};
use crate::biovib_core::units::ratio;
use crate::catalog::ModelInfo;
use crate::lagrange::System;
use crate::plot;
use crate::symbolic::{mathml_listing, mathml_name};

/// A value the seed prints, with whether ours reads the same at its 4 decimals.
#[derive(Clone, Debug, PartialEq)]
pub struct SeedValue {
    /// The seed's ω, rad/s.
    pub omega: f64,
    /// The seed's f, Hz.
    pub freq: f64,
    /// Whether ours prints the same.
    pub same: bool,
}

/// One mode of a frequency table.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyRow {
    /// Mode number, from 1.
    pub mode: usize,
    /// ω, rad/s.
    pub omega: f64,
    /// f, Hz.
    pub freq: f64,
    /// The seed's printed value, where it prints one.
    pub seed: Option<SeedValue>,
}

/// The natural frequencies of one preset.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyTable {
    /// The preset.
    pub preset: String,
    /// Its modes.
    pub rows: Vec<FrequencyRow>,
}

/// Damped modes of the default preset.
#[derive(Clone, Debug, PartialEq)]
pub struct DampedTable {
    /// (ω_n rad/s, ζ, f_d Hz) per oscillating mode.
    pub modes: Vec<(f64, f64, f64)>,
    /// Real roots, 1/s.
    pub real_roots: Vec<f64>,
}

/// An image of the report.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// File name beside the page.
    pub file: String,
    /// The SVG.
    pub bytes: Vec<u8>,
    /// What it shows.
    pub caption: String,
}

/// The exposure of one model at its reference excitation (see
/// [`ExposureSpec`](crate::catalog::ExposureSpec)).
#[derive(Clone, Debug, PartialEq)]
pub struct ExposureSummary {
    /// The coordinate or output whose acceleration is exposed.
    pub response: String,
    /// The path named (`"seat-to-head"`).
    pub path: String,
    /// The weighting.
    pub weighting: String,
    /// Reference frequency, Hz.
    pub frequency_hz: f64,
    /// Seconds simulated.
    pub duration_s: f64,
    /// |W(f) H(f)| × 1 m/s²: the steady state's weighted r.m.s. in closed form, m/s².
    pub a_w_steady: f64,
    /// The simulated history's metrics (from rest: the transient included).
    pub a_w: f64,
    /// MTVV, m/s².
    pub mtvv: f64,
    /// VDV of the simulated history, m/s^1.75.
    pub vdv: f64,
    /// Crest factor.
    pub crest_factor: f64,
    /// A(8) for 8 hours a day at the steady state, m/s².
    pub a8: f64,
    /// The Directive's values: (quantity, kind, value, reached over 8 h, hours to reach).
    pub directive: Vec<(String, String, f64, bool, f64)>,
}

/// Everything the report shows of one model.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelReport {
    /// Id.
    pub id: String,
    /// Title.
    pub title: String,
    /// Source.
    pub source: String,
    /// Documentation (Markdown).
    pub description: String,
    /// Presets.
    pub presets: Vec<String>,
    /// Coordinates.
    pub coordinates: Vec<String>,
    /// Inputs.
    pub inputs: Vec<String>,
    /// Named shared subexpressions: (name, definition), MathML.
    pub shared: Vec<(String, String)>,
    /// Equations: (left side, right side), MathML.
    pub equations: Vec<(String, String)>,
    /// Natural frequencies of every preset.
    pub frequencies: Vec<FrequencyTable>,
    /// Whether the seed's table (if it prints one) is reproduced digit for digit.
    pub reproduced: Option<bool>,
    /// Damped modes of the default preset, if it is damped.
    pub damped: Option<DampedTable>,
    /// Images.
    pub figures: Vec<Figure>,
    /// The exposure at the reference excitation, for whole-body and hand-arm models.
    pub exposure: Option<ExposureSummary>,
    /// The equilibrium path (a knee's passive flexion), if the catalog asks for one.
    pub path: Option<super::PathSummary>,
    /// The parameter file applied, if any.
    pub parameters_from: Option<String>,
}

/// `id` as a plain file name: a catalog id (kebab-case) as it is, a model file's path with
/// every character other than letters, digits, `-` and `_` made a `-` (`models/arm.rs` →
/// `models-arm-rs`).
pub fn file_slug(id: &str) -> String {
    let slug: String = id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    slug.trim_start_matches('-').to_string()
}

/// As MATLAB's `num2str` prints these values: 4 decimals, trailing zeros trimmed.
pub fn as_printed(x: f64) -> String {
    let s = format!("{x:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A name or left side and its definition, MathML.
type Pair = (String, String);

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// The equations of `model` in MathML, read back from its equation text.
fn equations(model: &dyn DynModel) -> Result<(Vec<Pair>, Vec<Pair>), String> {
    let coords = model.coordinates();
    let inputs = model.inputs();
    let mut system = System::new(
        &strings(&model.parameters()),
        &strings(&coords),
        &strings(&inputs),
    )
    .map_err(|e| e.to_string())?;
    let parsed = model
        .equations()
        .parse_into(&mut system)
        .map_err(|e| format!("cannot read the equations back: {e}"))?;
    let name = |n: &str| mathml_name(n);
    let mut labels = vec![
        "<mi>T</mi>".to_string(),
        "<mi>V</mi>".to_string(),
        "<mi>D</mi>".to_string(),
    ];
    let mut roots = vec![system.kinetic, system.potential, system.dissipation];
    for (k, &c) in system.constraints.iter().enumerate() {
        labels.push(format!("<msub><mi>φ</mi><mn>{k}</mn></msub>"));
        roots.push(c);
    }
    for (o, &y) in model.outputs().iter().zip(&system.outputs) {
        labels.push(name(o));
        roots.push(y);
    }
    for (i, row) in parsed.mass_matrix.iter().enumerate() {
        for (j, &e) in row.iter().enumerate().skip(i) {
            labels.push(format!(
                "<msub><mi>M</mi><mrow>{}<mo>,</mo>{}</mrow></msub>",
                name(coords[i]),
                name(coords[j])
            ));
            roots.push(e);
        }
    }
    for (c, &f) in coords.iter().zip(&parsed.forcing) {
        labels.push(format!("<msub><mi>f</mi>{}</msub>", name(c)));
        roots.push(f);
    }
    for (u, &f) in inputs.iter().zip(&parsed.input_forces) {
        labels.push(format!("<msub><mi>F</mi>{}</msub>", name(u)));
        roots.push(f);
    }
    let listing = mathml_listing(&system.arena, &roots);
    Ok((
        listing.shared,
        labels.into_iter().zip(listing.items).collect(),
    ))
}

impl ModelReport {
    /// The report of `info`'s model with `preset` (its default) and the other presets as
    /// `others`, all with any parameter file already applied (named by `parameters_from`);
    /// `tables` are the seed's printed values; `compared` is the model of `info`'s
    /// [`comparison`](crate::catalog::Comparison), if the report draws it.
    pub fn new(
        info: &ModelInfo,
        preset: &str,
        model: &dyn DynModel,
        others: &[(String, Box<dyn DynModel>)],
        parameters_from: Option<&str>,
        tables: &Value,
        compared: Option<&dyn DynModel>,
    ) -> Result<ModelReport, ReportError> {
        let id = info.id.as_str();
        let fail = |message: String| ReportError {
            id: id.to_string(),
            message,
        };
        let coords = model.coordinates();
        let inputs = model.inputs();
        let (shared, equations) = equations(model).map_err(fail)?;

        let mut frequencies = Vec::new();
        let mut reproduced = None;
        let mut damped = None;
        let mut all: Vec<(&str, &dyn DynModel)> = vec![(preset, model)];
        all.extend(others.iter().map(|(p, m)| (p.as_str(), m.as_ref())));
        for (p, m) in all {
            let a = modal_analysis(m).map_err(|e| fail(e.to_string()))?;
            // The seed's table applies to the published parameters as they are.
            let printed = tables["models"][id]
                .as_object()
                .filter(|_| p == "published" && parameters_from.is_none());
            let mut all_same = true;
            let rows = a
                .undamped
                .omega
                .iter()
                .zip(&a.undamped.freq_hz)
                .enumerate()
                .map(|(k, (&omega, &freq))| {
                    let seed = printed.map(|t| {
                        let pw = t["omega_rad_s"][k].as_f64().unwrap_or(f64::NAN);
                        let pf = t["freq_hz"][k].as_f64().unwrap_or(f64::NAN);
                        let same = as_printed(omega) == as_printed(pw)
                            && as_printed(freq) == as_printed(pf);
                        all_same &= same;
                        SeedValue {
                            omega: pw,
                            freq: pf,
                            same,
                        }
                    });
                    FrequencyRow {
                        mode: k + 1,
                        omega,
                        freq,
                        seed,
                    }
                })
                .collect();
            if printed.is_some() {
                reproduced = Some(all_same);
            }
            if p == preset {
                damped = a.damped.as_ref().map(|d| DampedTable {
                    modes: d
                        .modes
                        .iter()
                        .map(|m| (m.omega_n, m.zeta, m.omega_d / std::f64::consts::TAU))
                        .collect(),
                    real_roots: d.real_roots.clone(),
                });
            }
            frequencies.push(FrequencyTable {
                preset: p.to_string(),
                rows,
            });
        }

        let mut figures =
            figures(id, preset, model, &coords, &inputs, &info.contacts).map_err(fail)?;
        if let (Some(c), Some(other)) = (&info.comparison, compared) {
            figures.push(comparison(id, preset, model, c, other).map_err(fail)?);
        }
        let exposure = match &info.exposure {
            Some(spec) => {
                let (summary, figure) = exposure(id, preset, model, spec).map_err(fail)?;
                figures.push(figure);
                Some(summary)
            }
            None => None,
        };
        let path = match &info.path {
            Some(spec) => {
                let (summary, path_figures) =
                    super::path::path_section(id, preset, model, spec, &info.contacts)
                        .map_err(fail)?;
                figures.extend(path_figures);
                Some(summary)
            }
            None => None,
        };
        // Image names from the id as a plain file name (a model file's id is its path).
        let slug = file_slug(id);
        for f in &mut figures {
            if let Some(rest) = f.file.strip_prefix(id) {
                f.file = format!("{slug}{rest}");
            }
        }
        Ok(ModelReport {
            id: id.to_string(),
            title: info.title.clone(),
            source: info.source.clone(),
            description: info.description.clone(),
            presets: info.presets.clone(),
            coordinates: strings(&coords),
            inputs: strings(&inputs),
            shared,
            equations,
            frequencies,
            reproduced,
            damped,
            figures,
            exposure,
            path,
            parameters_from: parameters_from.map(str::to_string),
        })
    }
}

/// Seconds the reference excitation is simulated.
const EXPOSURE_SECONDS: f64 = 10.0;

/// The weighted transmissibility of `spec.response` and the exposure at the reference
/// excitation: a sinusoidal input acceleration of 1 m/s² r.m.s. at `spec.frequency_hz`,
/// simulated from the equilibrium, weighted sample by sample.
fn exposure(
    id: &str,
    preset: &str,
    model: &dyn DynModel,
    spec: &crate::catalog::ExposureSpec,
) -> Result<(ExposureSummary, Figure), String> {
    use crate::analysis::{
        Columns, DigitalWeighting, Exposure, daily_exposure, daily_vdv, hours_to_reach_a8,
        hours_to_reach_vdv, metrics, output_response, simulate_into,
    };
    let (eq, lin) = linearize_at_equilibrium(model).map_err(|e| e.to_string())?;
    let response = match model.coordinates().iter().position(|c| *c == spec.response) {
        Some(j) => Response::Transmissibility(j),
        None => {
            let j = model
                .outputs()
                .iter()
                .position(|c| *c == spec.response)
                .ok_or_else(|| format!("no coordinate or output {}", spec.response))?;
            output_response(model, &eq, j, 0).map_err(|e| e.to_string())?
        }
    };
    let w = spec.weighting;
    let (lo, hi) = w.nominal_range_hz();
    let freqs = sweep(lo, hi, 300, true).map_err(|e| e.to_string())?;
    let h = frequency_response(&lin, 0, &response, &freqs).map_err(|e| e.to_string())?;
    let weighted: Vec<f64> = h
        .values
        .iter()
        .zip(&freqs)
        .map(|(v, f)| (v * w.response(*f)).norm())
        .collect();
    let bytes = plot::magnitudes(
        plot::Format::Svg,
        &format!("{id} ({preset}): {} acceleration ratio", spec.path),
        "|A/A_u| [1]",
        &freqs,
        &[
            (format!("{} / input", spec.response), h.magnitude()),
            (format!("weighted by {}", w.name()), weighted),
        ],
    )
    .map_err(|e| e.to_string())?;
    let figure = Figure {
        file: format!("{id}-weighted.svg"),
        bytes,
        caption: format!(
            "{} acceleration ratio of {} over {}–{} Hz, plain and weighted by {} (ISO {})",
            spec.path,
            spec.response,
            lo,
            hi,
            w.name(),
            if w.is_hand_arm() { "5349-1" } else { "2631-1" }
        ),
    };
    // The reference excitation: ü = √2 sin ωt m/s², so u = −√2/ω² sin ωt.
    let f = spec.frequency_hz;
    let omega = std::f64::consts::TAU * f;
    let steady = (frequency_response(&lin, 0, &response, &[f])
        .map_err(|e| e.to_string())?
        .values[0]
        * w.response(f))
    .norm();
    // Ample at the reference frequencies (5 Hz, 40 Hz): the digital weighting is within
    // 0.01 dB of the analogue one there.
    let rate = if w.is_hand_arm() { 8192.0 } else { 2048.0 };
    let signals = vec![Signal::Sines(vec![Sine {
        amplitude: std::f64::consts::SQRT_2 / (omega * omega),
        frequency_hz: f,
        phase_rad: std::f64::consts::PI,
    }])];
    let options = Options {
        t_end: EXPOSURE_SECONDS,
        dt_out: 1.0 / rate,
        rtol: 1e-8,
        atol: 1e-12,
        method: Method::Auto,
        rk4_step: None,
        max_steps: None,
    };
    // Started on the linearised steady state, so that the history shows the exposure itself
    // rather than a start from rest: u = Re(Û e^{iωt}) with Û = −i A e^{iφ}, q = Re(H Û e^{iωt}).
    let u_hat = nalgebra::Complex::new(0.0, -std::f64::consts::SQRT_2 / (omega * omega))
        * nalgebra::Complex::from_polar(1.0, std::f64::consts::PI);
    let n = model.dof();
    let mut q0 = eq.q.clone();
    let mut qd0 = vec![0.0; n];
    for j in 0..n {
        let hj = frequency_response(&lin, 0, &Response::Transmissibility(j), &[f])
            .map_err(|e| e.to_string())?
            .values[0];
        q0[j] += (hj * u_hat).re;
        qd0[j] = (nalgebra::Complex::new(0.0, omega) * hj * u_hat).re;
    }
    let mut columns = Columns::of(model);
    let column = columns
        .find(&format!("{}_ddot", spec.response))
        .ok_or_else(|| format!("no column {}_ddot", spec.response))?
        .quantity;
    let mut filter = DigitalWeighting::new(w, rate).map_err(|e| e.to_string())?;
    let mut history = Vec::new();
    let mut row = Vec::new();
    simulate_into(
        model,
        &signals,
        &q0,
        &qd0,
        &options,
        &mut |_| {},
        &mut |sample| {
            columns
                .values(model, sample, &[column], &mut row)
                .map_err(std::io::Error::other)?;
            history.push(filter.filter(row[0]));
            Ok(())
        },
    )
    .map_err(|e| e.to_string())?;
    let m = metrics(&history, 1.0 / rate).map_err(|e| e.to_string())?;
    let kind = if w.is_hand_arm() {
        Exposure::HandArm
    } else {
        Exposure::WholeBody
    };
    let a8 = daily_exposure(steady, 8.0);
    let day_vdv = daily_vdv(m.vdv, m.duration_s, 8.0);
    let directive = kind
        .directive_values()
        .iter()
        .map(|d| {
            let (reached, hours) = if d.quantity == "A(8)" {
                (a8 >= d.value, hours_to_reach_a8(steady, d.value))
            } else {
                (
                    day_vdv >= d.value,
                    hours_to_reach_vdv(m.vdv, m.duration_s, d.value),
                )
            };
            (
                d.quantity.to_string(),
                d.kind.to_string(),
                d.value,
                reached,
                hours,
            )
        })
        .collect();
    Ok((
        ExposureSummary {
            response: spec.response.clone(),
            path: spec.path.clone(),
            weighting: w.name().to_string(),
            frequency_hz: f,
            duration_s: m.duration_s,
            a_w_steady: steady,
            a_w: m.a_w,
            mtvv: m.mtvv,
            vdv: m.vdv,
            crest_factor: m.crest_factor,
            a8,
            directive,
        },
        figure,
    ))
}

/// The distinct units of a model's coordinates, as a plot label reads them (`"m"`, `"m, rad"`).
pub fn coordinate_units(model: &dyn DynModel) -> String {
    let mut units: Vec<&str> = Vec::new();
    for u in crate::biovib_core::flat_units(model.coordinate_fields()) {
        if !u.is_empty() && !units.contains(&u) {
            units.push(u);
        }
    }
    if units.is_empty() {
        "unit unknown".to_string()
    } else {
        units.join(", ")
    }
}

/// The transmissibility of one coordinate in this model and in another reading of it.
fn comparison(
    id: &str,
    preset: &str,
    model: &dyn DynModel,
    c: &crate::catalog::Comparison,
    other: &dyn DynModel,
) -> Result<Figure, String> {
    let freqs = sweep(c.from_hz, c.to_hz, 300, true).map_err(|e| e.to_string())?;
    let mut series = Vec::new();
    for (name, m) in [(id, model), (c.other.as_str(), other)] {
        let j = m
            .coordinates()
            .iter()
            .position(|x| *x == c.coordinate)
            .ok_or_else(|| format!("{name} has no coordinate {}", c.coordinate))?;
        let (_, lin) = linearize_at_equilibrium(m).map_err(|e| e.to_string())?;
        let h = frequency_response(&lin, 0, &Response::Transmissibility(j), &freqs)
            .map_err(|e| e.to_string())?;
        series.push((name.to_string(), h.magnitude()));
    }
    let bytes = plot::magnitudes(
        plot::Format::Svg,
        &format!(
            "{id} ({preset}) and {}: transmissibility of {}",
            c.other, c.coordinate
        ),
        "|X/U| [1]",
        &freqs,
        &series,
    )
    .map_err(|e| e.to_string())?;
    Ok(Figure {
        file: format!("{id}-compared.svg"),
        bytes,
        caption: format!(
            "Transmissibility of {} from {} to {} Hz in this reading and in {} (its default preset)",
            c.coordinate, c.from_hz, c.to_hz, c.other
        ),
    })
}

/// What a run's contact forces did: their least values, and the samples where one pulls.
fn contact_note(multipliers: &biovib_core::analysis::Rows, contacts: &[usize]) -> String {
    if contacts.is_empty() {
        return String::new();
    }
    let parts: Vec<String> = contacts
        .iter()
        .map(|&k| {
            let least = multipliers
                .iter()
                .map(|l| l[k])
                .fold(f64::INFINITY, f64::min);
            let pulling = multipliers.iter().filter(|l| l[k] < 0.0).count();
            if pulling > 0 {
                format!(
                    "contact λ{k} at least {least:.1} N — negative at {pulling} of {} samples: \
                     the contact would lift off there",
                    multipliers.len()
                )
            } else {
                format!("contact λ{k} at least {least:.1} N, compressive throughout")
            }
        })
        .collect();
    format!("; {}", parts.join("; "))
}

/// Mode shapes, transmissibility and apparent mass, and a time history.
fn figures(
    id: &str,
    preset: &str,
    model: &dyn DynModel,
    coords: &[&str],
    inputs: &[&str],
    contacts: &[usize],
) -> Result<Vec<Figure>, String> {
    let a = modal_analysis(model).map_err(|e| e.to_string())?;
    let n = model.dof();
    let modes = a.undamped.omega.len();
    let shapes: Vec<Vec<f64>> = (0..modes)
        .map(|j| a.undamped.shapes.column(j).iter().copied().collect())
        .collect();
    let render = |bytes: Result<Vec<u8>, plot::PlotError>| bytes.map_err(|e| e.to_string());
    let mut figures = Vec::new();
    if modes > 0 {
        figures.push(Figure {
            file: format!("{id}-modes.svg"),
            bytes: render(plot::mode_shapes(
                plot::Format::Svg,
                &format!("{id} ({preset}): mode shapes"),
                coords,
                &a.undamped.freq_hz,
                &shapes,
            ))?,
            caption: "Mode shapes, each scaled to a largest component of 1 (bars: the \
                      coordinates are lumped, not points along a line)"
                .into(),
        });
    }
    // A model without freedom (its motion dictated by the inputs) is shown from 0.5 to 100 Hz.
    let f1 = a.undamped.freq_hz.first().map_or(5.0, |f| f.max(1e-3));
    let f_last = a.undamped.freq_hz.last().map_or(50.0, |f| *f);
    let freqs = sweep(
        (f1 / 10.0).max(0.1),
        (3.0 * f_last).clamp(10.0 * f1.max(0.1), 1000.0),
        400,
        true,
    )
    .map_err(|e| e.to_string())?;
    let (_, lin) = linearize_at_equilibrium(model).map_err(|e| e.to_string())?;
    if !inputs.is_empty() {
        // The coordinate that moves most in the first mode (the first without modes).
        let j = (0..n)
            .max_by(|&x, &y| {
                let at = |c: usize| shapes.first().map_or(0.0, |s| s[c].abs());
                at(x).total_cmp(&at(y))
            })
            .unwrap_or(0);
        let cu = crate::biovib_core::flat_units(model.coordinate_fields());
        let iu = crate::biovib_core::flat_units(model.input_fields());
        let input_unit = iu.first().copied().unwrap_or("");
        let with_unit = |symbol: &str, unit: String| {
            if unit.is_empty() {
                symbol.to_string()
            } else {
                format!("{symbol} [{unit}]")
            }
        };
        let transmissibility_unit = ratio(cu.get(j).copied().unwrap_or(""), input_unit);
        let mass_unit = ratio(
            crate::analysis::force_unit(input_unit),
            &crate::biovib_core::units::rate(input_unit, 2),
        );
        for (response, name, quantity, file) in [
            (
                Response::Transmissibility(j),
                format!("transmissibility of {}", coords[j]),
                with_unit("|X/U|", transmissibility_unit),
                "transmissibility",
            ),
            (
                Response::ApparentMass,
                "apparent mass".to_string(),
                with_unit("|F/ü|", mass_unit),
                "apparent-mass",
            ),
        ] {
            let h = frequency_response(&lin, 0, &response, &freqs).map_err(|e| e.to_string())?;
            figures.push(Figure {
                file: format!("{id}-{file}.svg"),
                bytes: render(plot::frequency_response(
                    plot::Format::Svg,
                    &format!("{id} ({preset}): {name} for input {}", inputs[0]),
                    &quantity,
                    &h.freq_hz,
                    &h.magnitude(),
                    &h.phase_deg(),
                    true,
                    &a.undamped.freq_hz,
                ))?,
                caption: "Frequency response (grey lines: natural frequencies)".into(),
            });
        }
    }
    let t_end = (10.0 / f1).min(2.0);
    let amplitude = 1e-3;
    // The first input vibrates, the others stay at zero.
    let mut signals = vec![Signal::Zero; inputs.len()];
    if let Some(first) = signals.first_mut() {
        *first = Signal::Sines(vec![Sine {
            amplitude,
            frequency_hz: f1,
            phase_rad: 0.0,
        }]);
    }
    let options = Options {
        t_end,
        dt_out: t_end / 400.0,
        rtol: 1e-7,
        atol: 1e-11,
        method: Method::Auto,
        rk4_step: None,
        max_steps: None,
    };
    let traj = simulate_dyn(model, &signals, &a.equilibrium, &vec![0.0; n], &options)
        .map_err(|e| e.to_string())?;
    let series: Vec<(String, Vec<f64>)> = coords
        .iter()
        .enumerate()
        .map(|(c, name)| {
            (
                name.to_string(),
                traj.q.iter().map(|q| q[c] - traj.q[0][c]).collect(),
            )
        })
        .collect();
    figures.push(Figure {
        file: format!("{id}-time.svg"),
        bytes: render(plot::time_history(
            plot::Format::Svg,
            &format!("{id}: response to a {amplitude} m sine at f₁ = {f1:.3} Hz"),
            &format!("q(t) − q(0) [{}]", coordinate_units(model)),
            &traj.t,
            &series,
        ))?,
        caption: format!("Time history from rest ({})", traj.method.name()),
    });
    if model.constraint_count() > 0 {
        let series: Vec<(String, Vec<f64>)> = (0..model.constraint_count())
            .map(|k| {
                (
                    format!("λ{k}"),
                    traj.multipliers.iter().map(|l| l[k]).collect(),
                )
            })
            .collect();
        figures.push(Figure {
            file: format!("{id}-multipliers.svg"),
            bytes: render(plot::time_history(
                plot::Format::Svg,
                &format!("{id}: constraint forces λ under the same excitation"),
                "λ [N or N·m per unit of the constraint]",
                &traj.t,
                &series,
            ))?,
            caption: format!(
                "Multipliers of the constraints over the same run (largest residual {:.1e}){}",
                traj.constraints.residual_max,
                contact_note(&traj.multipliers, contacts)
            ),
        });
    }
    Ok(figures)
}
