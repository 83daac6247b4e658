//! The report's equilibrium path (a knee's passive flexion): equilibria along a parameter,
//! with the constraint and ligament forces, the pose, the natural frequencies and the response
//! to the first input at a few points of the path; and the ligament laws.

use super::model::Figure;
use crate::analysis::{
    EquilibriumPoint, LigamentLaw, TOE_STRAIN, equilibrium_path, frequency_response,
    output_response, parameter_values, sweep,
};
use crate::catalog::PathSpec;
use crate::{DynModel, plot};

/// One row of the path's table.
#[derive(Clone, Debug, PartialEq)]
pub struct PathRow {
    /// The parameter's value, in the table's unit.
    pub value: f64,
    /// Multipliers (constraint forces) at the equilibrium.
    pub multipliers: Vec<f64>,
    /// Natural frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// The force outputs above 1 N there, with their values, N.
    pub loaded: Vec<(String, f64)>,
}

/// The path as the report's table shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct PathSummary {
    /// The parameter.
    pub parameter: String,
    /// Its unit in the table (degrees for an angle).
    pub unit: String,
    /// Every other point of the path.
    pub rows: Vec<PathRow>,
    /// Which multipliers are contact forces (flagged when negative).
    pub contacts: Vec<usize>,
}

/// Every `TABLE_STRIDE`-th point of the path is a table row.
const TABLE_STRIDE: usize = 3;

/// The path's summary and figures for `model` (its parameters are left as they were).
pub fn path_section(
    id: &str,
    preset: &str,
    model: &dyn DynModel,
    spec: &PathSpec,
    contacts: &[usize],
) -> Result<(PathSummary, Vec<Figure>), String> {
    let render = |bytes: Result<Vec<u8>, plot::PlotError>| bytes.map_err(|e| e.to_string());
    let values = parameter_values(spec.from, spec.to, spec.points).map_err(|e| e.to_string())?;
    let mut swept = model.boxed_clone();
    let points =
        equilibrium_path(swept.as_mut(), &spec.parameter, &values).map_err(|e| e.to_string())?;
    let unit = crate::biovib_core::flat_unit(model.parameter_fields(), &spec.parameter).to_string();
    let degrees = unit == "rad";
    let shown = |v: f64| if degrees { v.to_degrees() } else { v };
    let (x_unit, x): (String, Vec<f64>) = (
        if degrees { "°".into() } else { unit.clone() },
        values.iter().map(|&v| shown(v)).collect(),
    );
    let x_label = format!("{} [{x_unit}]", spec.parameter);
    let outputs = model.outputs();
    let output = |p: &EquilibriumPoint, name: &str| -> Result<f64, String> {
        outputs
            .iter()
            .position(|o| *o == name)
            .map(|i| p.outputs[i])
            .ok_or_else(|| format!("the path names an unknown output '{name}'"))
    };
    let column = |name: &str| -> Result<Vec<f64>, String> {
        points.iter().map(|p| output(p, name)).collect()
    };
    let mut figures = Vec::new();

    // Forces: the ligaments and the constraints' multipliers that are contacts.
    let mut series: Vec<(String, Vec<f64>)> = Vec::new();
    for name in &spec.forces {
        series.push((name.trim_end_matches("_force").to_string(), column(name)?));
    }
    for &k in contacts {
        series.push((
            format!("contact λ{k}"),
            points.iter().map(|p| p.multipliers[k]).collect(),
        ));
    }
    figures.push(Figure {
        file: format!("{id}-path-forces.svg"),
        bytes: render(plot::lines(
            plot::Format::Svg,
            &format!(
                "{id} ({preset}): ligament and contact forces along {}",
                spec.parameter
            ),
            &x_label,
            "force [N]",
            &x,
            &series,
        ))?,
        caption: format!(
            "Static equilibria along {} (each from the previous one): the bundles' tensions \
             and the contact forces (negative would be lift-off)",
            spec.parameter
        ),
    });

    // Pose: the translations (mm) and the path's geometry outputs (mm).
    let coords = model.coordinates();
    let coordinate_units = crate::biovib_core::flat_units(model.coordinate_fields());
    let mut pose: Vec<(String, Vec<f64>)> = Vec::new();
    let mut angles: Vec<(String, Vec<f64>)> = Vec::new();
    for (j, c) in coords.iter().enumerate() {
        let v: Vec<f64> = points.iter().map(|p| p.state.q[j]).collect();
        match coordinate_units.get(j).copied() {
            Some("m") => pose.push((c.to_string(), v.iter().map(|x| 1e3 * x).collect())),
            Some("rad") if *c != spec.parameter && !is_prescribed(&v, &values) => {
                angles.push((c.to_string(), v.iter().map(|x| x.to_degrees()).collect()))
            }
            _ => {}
        }
    }
    for name in &spec.geometry {
        pose.push((
            name.clone(),
            column(name)?.iter().map(|v| 1e3 * v).collect(),
        ));
    }
    figures.push(Figure {
        file: format!("{id}-path-pose.svg"),
        bytes: render(plot::lines(
            plot::Format::Svg,
            &format!("{id} ({preset}): translations and contact path"),
            &x_label,
            "position [mm]",
            &x,
            &pose,
        ))?,
        caption: "The tibia's translations and the contact points along the path".into(),
    });
    if !angles.is_empty() {
        figures.push(Figure {
            file: format!("{id}-path-rotations.svg"),
            bytes: render(plot::lines(
                plot::Format::Svg,
                &format!("{id} ({preset}): rotations along the path"),
                &x_label,
                "angle [°]",
                &x,
                &angles,
            ))?,
            caption: "The tibia's rotations that follow from the equilibria".into(),
        });
    }

    // Natural frequencies.
    let modes = points
        .iter()
        .map(|p| p.modes.undamped.freq_hz.len())
        .min()
        .unwrap_or(0);
    let frequencies: Vec<(String, Vec<f64>)> = (0..modes)
        .map(|k| {
            (
                format!("f{}", k + 1),
                points.iter().map(|p| p.modes.undamped.freq_hz[k]).collect(),
            )
        })
        .collect();
    if modes > 0 {
        figures.push(Figure {
            file: format!("{id}-path-frequencies.svg"),
            bytes: render(plot::lines(
                plot::Format::Svg,
                &format!("{id} ({preset}): natural frequencies along the path"),
                &x_label,
                "frequency [Hz]",
                &x,
                &frequencies,
            ))?,
            caption: "Undamped natural frequencies about each equilibrium".into(),
        });
    }

    // The response of one output to the first input at four points of the path.
    let input = model.inputs().first().map(|s| s.to_string());
    if let (Some(input), Some(index)) = (
        input,
        outputs.iter().position(|o| *o == spec.response.as_str()),
    ) {
        let freqs = sweep(1.0, 200.0, 300, true).map_err(|e| e.to_string())?;
        let mut responses = Vec::new();
        // At the start, a third, two thirds and the end of the path.
        let last = points.len() - 1;
        let mut at: Vec<usize> = (0..4).map(|k| (k * last + 1) / 3).collect();
        at.dedup();
        for p in at.into_iter().map(|i| &points[i]) {
            let lin = swept_model_at(model, spec, p)?;
            let response =
                output_response(lin.as_ref(), &p.state, index, 0).map_err(|e| e.to_string())?;
            let linear = lin
                .linearize(&p.state, &vec![0.0; lin.dof()])
                .map_err(|e| e.to_string())?;
            let h = frequency_response(&linear, 0, &response, &freqs).map_err(|e| e.to_string())?;
            responses.push((format!("{:.0}{x_unit}", shown(p.value)), h.magnitude()));
        }
        let units = crate::biovib_core::flat_units(model.output_fields());
        let input_units = crate::biovib_core::flat_units(model.input_fields());
        let quantity = format!(
            "|{}/{input}| [{}]",
            spec.response,
            crate::biovib_core::units::ratio(
                units.get(index).copied().unwrap_or(""),
                input_units.first().copied().unwrap_or("")
            )
        );
        figures.push(Figure {
            file: format!("{id}-path-response.svg"),
            bytes: render(plot::magnitudes(
                plot::Format::Svg,
                &format!(
                    "{id} ({preset}): {} per {input} along the path",
                    spec.response
                ),
                &quantity,
                &freqs,
                &responses,
            ))?,
            caption: format!(
                "Frequency response of {} to {input} about the equilibria at a few points \
                 of the path",
                spec.response
            ),
        });
    }

    if spec.ligament_law {
        figures.push(ligament_law_figure(id)?);
    }

    let rows = points
        .iter()
        .step_by(TABLE_STRIDE)
        .map(|p| {
            let loaded = spec
                .forces
                .iter()
                .filter_map(|name| {
                    let f = output(p, name).ok()?;
                    (f > 1.0).then(|| (name.trim_end_matches("_force").to_string(), f))
                })
                .collect();
            PathRow {
                value: shown(p.value),
                multipliers: p.multipliers.clone(),
                freq_hz: p.modes.undamped.freq_hz.clone(),
                loaded,
            }
        })
        .collect();
    Ok((
        PathSummary {
            parameter: spec.parameter.clone(),
            unit: x_unit,
            rows,
            contacts: contacts.to_vec(),
        },
        figures,
    ))
}

/// A coordinate that equals the swept values is the prescribed one (drawn as the abscissa).
fn is_prescribed(v: &[f64], values: &[f64]) -> bool {
    v.iter().zip(values).all(|(a, b)| (a - b).abs() < 1e-9)
}

/// The model with the path's parameter at `p.value`.
fn swept_model_at(
    model: &dyn DynModel,
    spec: &PathSpec,
    p: &EquilibriumPoint,
) -> Result<Box<dyn DynModel>, String> {
    let mut m = model.boxed_clone();
    let mut values = m.parameter_values();
    let i = m
        .parameters()
        .iter()
        .position(|n| *n == spec.parameter)
        .ok_or_else(|| format!("unknown parameter '{}'", spec.parameter))?;
    values[i] = p.value;
    m.set_parameter_values(&values).map_err(|e| e.to_string())?;
    Ok(m)
}

/// Force over stiffness against strain for the published law and the seed's printed form.
fn ligament_law_figure(id: &str) -> Result<Figure, String> {
    let strain: Vec<f64> = (0..=200).map(|i| -0.02 + 0.14 * i as f64 / 200.0).collect();
    let series: Vec<(String, Vec<f64>)> = [LigamentLaw::Published, LigamentLaw::SeedLiteral]
        .into_iter()
        .map(|law| {
            (
                law.name().to_string(),
                strain
                    .iter()
                    .map(|&e| law.force(e, 1.0, TOE_STRAIN))
                    .collect(),
            )
        })
        .collect();
    Ok(Figure {
        file: format!("{id}-ligament-law.svg"),
        bytes: plot::lines(
            plot::Format::Svg,
            "ligament force–elongation law (ε1 = 0.03)",
            "strain ε [1]",
            "F / k [1]",
            &strain,
            &series,
        )
        .map_err(|e| e.to_string())?,
        caption: "The published law (quadratic toe to 2ε1, linear beyond, C¹) and the seed's \
                  printed form read literally (quadratic beyond 2ε1 too, stiffness doubling \
                  there), force per unit of the bundle's stiffness k"
            .into(),
    })
}
