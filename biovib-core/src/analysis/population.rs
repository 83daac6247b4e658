//! Population studies: the natural frequencies of many subjects whose parameters are drawn
//! from distributions (the inter-subject variability that ISO 5982 gives as ranges), computed
//! in parallel on every core.
//!
//! Reproducible: subject `i` draws its parameters from its own generator, seeded from the
//! study's seed and `i` alone (xoshiro256++ through SplitMix64), so a study gives the same
//! subjects, bit for bit, whatever the number of threads and however the work is split.
//!
//! The work per subject uses the model's structure: a linear model's M and K do not depend on
//! the coordinates, so it is linearised at its rest guess without an equilibrium search; a
//! model without constraints and massless coordinates needs only the eigenvalues of
//! `(M, K)`, not the mode shapes.

use std::fmt;
use std::str::FromStr;

use rand::SeedableRng;
use rand_distr::Distribution as _;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use super::dynamic::{DynModel, DynState};
use super::equilibrium::static_equilibrium;
use super::modes::natural_frequencies_of;
use super::modes_of;

/// How one parameter varies over the population.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Distribution {
    /// Normal with mean and standard deviation (in the parameter's unit).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation, > 0.
        sd: f64,
    },
    /// Log-normal: `median · exp(σ z)` with z standard normal (σ of the logarithm, so the
    /// geometric standard deviation is `exp σ`); always positive.
    LogNormal {
        /// Median (and geometric mean), > 0, in the parameter's unit.
        median: f64,
        /// Standard deviation of the natural logarithm, > 0.
        sigma: f64,
    },
    /// Uniform on `[low, high)`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound, > low.
        high: f64,
    },
}

/// Why a distribution or a study was refused.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum PopulationError {
    /// The distribution's text is not `normal(MEAN,SD)`, `lognormal(MEDIAN,SIGMA)` or
    /// `uniform(LOW,HIGH)` with finite numbers.
    #[error(
        "'{0}' is not a distribution: write normal(MEAN,SD), lognormal(MEDIAN,SIGMA) or uniform(LOW,HIGH) with finite numbers"
    )]
    Syntax(String),
    /// The distribution's numbers are out of range.
    #[error("{0}")]
    Range(String),
    /// The parameter is not one of the model's.
    #[error("unknown parameter '{name}' (parameters: {known})")]
    UnknownParameter {
        /// The name asked for.
        name: String,
        /// The model's parameters, comma-separated.
        known: String,
    },
    /// The same parameter varies twice.
    #[error("parameter '{0}' is varied twice")]
    Duplicate(String),
    /// No subjects asked for, or more than [`MAX_SUBJECTS`].
    #[error("the number of subjects must be between 1 and {max}, got {got}", max = MAX_SUBJECTS)]
    Count {
        /// The number asked for.
        got: usize,
    },
    /// The model has no vibration modes (its constraints leave no freedom).
    #[error("the model has no vibration modes (its constraints leave no freedom)")]
    NoModes,
    /// Every subject failed (the first failure says why).
    #[error("every subject failed; subject 0: {0}")]
    AllFailed(String),
}

/// Largest population (10⁸ subjects: about 3 GB of frequencies for an 8-DOF model).
pub const MAX_SUBJECTS: usize = 100_000_000;

impl Distribution {
    /// Checks the numbers.
    pub fn new(self) -> Result<Distribution, PopulationError> {
        let bad = |what: String| Err(PopulationError::Range(what));
        match self {
            Distribution::Normal { mean, sd } if !(mean.is_finite() && sd.is_finite()) => {
                bad(format!("normal({mean},{sd}): the numbers must be finite"))
            }
            Distribution::Normal { sd, .. } if sd <= 0.0 => bad(format!(
                "normal: the standard deviation must be positive, got {sd}"
            )),
            Distribution::LogNormal { median, sigma }
                if !(median.is_finite() && sigma.is_finite() && median > 0.0 && sigma > 0.0) =>
            {
                bad(format!(
                    "lognormal({median},{sigma}): the median and sigma must be positive and finite"
                ))
            }
            Distribution::Uniform { low, high }
                if !(low.is_finite() && high.is_finite() && low < high) =>
            {
                bad(format!(
                    "uniform({low},{high}): the bounds must be finite with low < high"
                ))
            }
            d => Ok(d),
        }
    }

    /// One draw.
    fn sample(&self, rng: &mut Xoshiro256PlusPlus) -> f64 {
        // The constructors cannot fail: `new` checked the numbers.
        match *self {
            Distribution::Normal { mean, sd } => rand_distr::Normal::new(mean, sd)
                .map(|d| d.sample(rng))
                .unwrap_or(f64::NAN),
            Distribution::LogNormal { median, sigma } => {
                rand_distr::LogNormal::new(median.ln(), sigma)
                    .map(|d| d.sample(rng))
                    .unwrap_or(f64::NAN)
            }
            Distribution::Uniform { low, high } => rand_distr::Uniform::new(low, high)
                .map(|d| d.sample(rng))
                .unwrap_or(f64::NAN),
        }
    }

    /// The distribution's mean.
    pub fn mean(&self) -> f64 {
        match *self {
            Distribution::Normal { mean, .. } => mean,
            Distribution::LogNormal { median, sigma } => median * (0.5 * sigma * sigma).exp(),
            Distribution::Uniform { low, high } => 0.5 * (low + high),
        }
    }

    /// The distribution's standard deviation.
    pub fn sd(&self) -> f64 {
        match *self {
            Distribution::Normal { sd, .. } => sd,
            Distribution::LogNormal { sigma, .. } => {
                self.mean() * ((sigma * sigma).exp() - 1.0).sqrt()
            }
            Distribution::Uniform { low, high } => (high - low) / 12f64.sqrt(),
        }
    }
}

impl FromStr for Distribution {
    type Err = PopulationError;

    /// `normal(MEAN,SD)`, `lognormal(MEDIAN,SIGMA)`, `uniform(LOW,HIGH)` (spaces allowed).
    fn from_str(text: &str) -> Result<Distribution, PopulationError> {
        let syntax = || PopulationError::Syntax(text.trim().to_string());
        let t = text.trim();
        let (name, rest) = t.split_once('(').ok_or_else(syntax)?;
        let args = rest.strip_suffix(')').ok_or_else(syntax)?;
        let numbers: Vec<f64> = args
            .split(',')
            .map(|a| a.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(syntax)?;
        let [a, b] = numbers[..] else {
            return Err(syntax());
        };
        match name.trim() {
            "normal" => Distribution::Normal { mean: a, sd: b },
            "lognormal" => Distribution::LogNormal {
                median: a,
                sigma: b,
            },
            "uniform" => Distribution::Uniform { low: a, high: b },
            _ => return Err(syntax()),
        }
        .new()
    }
}

impl fmt::Display for Distribution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Distribution::Normal { mean, sd } => write!(f, "normal({mean},{sd})"),
            Distribution::LogNormal { median, sigma } => write!(f, "lognormal({median},{sigma})"),
            Distribution::Uniform { low, high } => write!(f, "uniform({low},{high})"),
        }
    }
}

/// One varied parameter.
#[derive(Clone, PartialEq, Debug)]
pub struct Variation {
    /// Flattened parameter name (`k_0` for an array element).
    pub parameter: String,
    /// How it varies.
    pub distribution: Distribution,
}

/// Which frequency response's peak a study finds for each subject (the response to one input,
/// as [`frequency_response`](super::frequency_response) defines them).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum PeakTarget {
    /// The transmissibility of coordinate `j`.
    Coordinate(usize),
    /// The response of output `j`, linearised about the subject's equilibrium.
    Output(usize),
    /// The apparent mass at the driven input.
    ApparentMass,
    /// The driving-point impedance.
    Impedance,
}

/// The largest |H| of a response over a frequency grid, refined between the grid's neighbours
/// of the largest point by golden-section search (to 1e-7 of the frequency). A maximum at an
/// end of the grid is reported there (no resonance inside it). For an undamped model the peak
/// is the natural frequency and its magnitude grows without bound as the search closes in.
#[derive(Clone, PartialEq, Debug)]
pub struct PeakSearch {
    /// The driven input.
    pub input: usize,
    /// The response.
    pub target: PeakTarget,
    /// The frequencies searched, Hz, ascending (at least 3).
    pub freq_hz: Vec<f64>,
}

/// The subjects of a study.
#[derive(Clone, PartialEq, Debug)]
pub struct Population {
    /// Number of subjects.
    pub count: usize,
    /// The varied parameters, in the order asked.
    pub parameters: Vec<String>,
    /// Number of modes per subject (the model's degrees of freedom less constraints and
    /// condensed massless coordinates).
    pub modes: usize,
    /// Each subject's drawn values, `parameters.len()` per subject, subject after subject.
    pub values: Vec<f64>,
    /// Each subject's natural frequencies (Hz, ascending), `modes` per subject; NaN for a
    /// subject that failed.
    pub frequencies_hz: Vec<f64>,
    /// Each subject's response peak `(frequency Hz, |H|)` when a [`PeakSearch`] was asked for
    /// (NaN for a subject that failed); empty otherwise.
    pub peaks: Vec<(f64, f64)>,
    /// The subjects that failed (index, why), in order of index.
    pub failures: Vec<(usize, String)>,
}

impl Population {
    /// Number of subjects.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether there are no subjects.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Subject `i`'s drawn values.
    pub fn subject_values(&self, i: usize) -> &[f64] {
        let p = self.parameters.len();
        &self.values[i * p..(i + 1) * p]
    }

    /// Subject `i`'s frequencies (Hz).
    pub fn subject_frequencies(&self, i: usize) -> &[f64] {
        &self.frequencies_hz[i * self.modes..(i + 1) * self.modes]
    }

    /// The peaks' frequencies (Hz) and magnitudes over the subjects that did not fail.
    pub fn peak_samples(&self) -> (Vec<f64>, Vec<f64>) {
        self.peaks
            .iter()
            .filter(|(f, h)| f.is_finite() && h.is_finite())
            .copied()
            .unzip()
    }

    /// Mode `j`'s frequencies over the subjects that did not fail (Hz).
    pub fn mode(&self, j: usize) -> Vec<f64> {
        self.frequencies_hz
            .iter()
            .skip(j)
            .step_by(self.modes)
            .copied()
            .filter(|f| f.is_finite())
            .collect()
    }
}

/// Summary statistics of a sample.
#[derive(Clone, PartialEq, Debug)]
pub struct SampleSummary {
    /// Number of values.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub sd: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// `(p, value)` for each percentile asked (p in 0–100).
    pub percentiles: Vec<(f64, f64)>,
}

/// Mean, standard deviation, extremes and percentiles (linear interpolation between order
/// statistics, NumPy's default) of `values`; `None` when empty.
pub fn summarize(values: &[f64], percentiles: &[f64]) -> Option<SampleSummary> {
    if values.is_empty() {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let mean = sorted.iter().sum::<f64>() / n as f64;
    let var = if n > 1 {
        sorted.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    let at = |p: f64| {
        let x = (p / 100.0).clamp(0.0, 1.0) * (n - 1) as f64;
        let (i, frac) = (x.floor() as usize, x - x.floor());
        let j = (i + 1).min(n - 1);
        sorted[i] + frac * (sorted[j] - sorted[i])
    };
    Some(SampleSummary {
        count: n,
        mean,
        sd: var.sqrt(),
        min: sorted[0],
        max: sorted[n - 1],
        percentiles: percentiles.iter().map(|&p| (p, at(p))).collect(),
    })
}

/// One subject's draws and results (or why it has none).
type Subject = (Vec<f64>, Result<SubjectResult, String>);

/// A subject's natural frequencies and response peak.
type SubjectResult = (Vec<f64>, Option<(f64, f64)>);

/// Subjects per parallel block: between two blocks `progress` is told how many are done.
const BLOCK: usize = 8192;

/// The natural frequencies of `count` subjects of `model`, each with the parameters of
/// `variations` drawn from their distributions (the others at the model's values), with the
/// static equilibrium searched from the rest guess. `progress(done)` is called (on the calling
/// thread) between blocks
/// of subjects. A subject whose drawn parameters leave no stable equilibrium (a negative mass
/// from a wide normal, say) is recorded in [`Population::failures`] and its frequencies are NaN.
/// With `peak`, each subject's response peak is found as well.
pub fn population(
    model: &dyn DynModel,
    variations: &[Variation],
    count: usize,
    seed: u64,
    peak: Option<&PeakSearch>,
    progress: &mut dyn FnMut(usize),
) -> Result<Population, PopulationError> {
    if count == 0 || count > MAX_SUBJECTS {
        return Err(PopulationError::Count { got: count });
    }
    let names = model.parameters();
    let mut indices = Vec::with_capacity(variations.len());
    for v in variations {
        let i = names
            .iter()
            .position(|p| *p == v.parameter)
            .ok_or_else(|| PopulationError::UnknownParameter {
                name: v.parameter.clone(),
                known: names.join(", "),
            })?;
        if indices.contains(&i) {
            return Err(PopulationError::Duplicate(v.parameter.clone()));
        }
        v.distribution.new()?;
        indices.push(i);
    }
    let base = model.parameter_values();
    // The number of modes, from the model as given (the last subject may fail, not this).
    if let Some(p) = peak {
        let bad = |what: &str| Err(PopulationError::Range(format!("the peak search {what}")));
        if p.freq_hz.len() < 3
            || p.freq_hz.windows(2).any(|w| w[0] >= w[1])
            || p.freq_hz.iter().any(|f| !(f.is_finite() && *f > 0.0))
        {
            return bad("needs at least 3 positive, ascending frequencies");
        }
        if p.input >= model.input_count() {
            return bad("names an input the model does not have");
        }
        let in_range = match p.target {
            PeakTarget::Coordinate(j) => j < model.dof(),
            PeakTarget::Output(j) => j < model.outputs().len(),
            PeakTarget::ApparentMass | PeakTarget::Impedance => true,
        };
        if !in_range {
            return bad("names a coordinate or output the model does not have");
        }
    }
    let modes = match subject(model, None) {
        Ok((f, _)) => f.len(),
        Err(_) => model.dof() - model.constraint_count() - model.massless().len(),
    };
    if modes == 0 {
        return Err(PopulationError::NoModes);
    }
    let dists: Vec<Distribution> = variations.iter().map(|v| v.distribution).collect();
    let mut values = Vec::with_capacity(count * dists.len());
    let mut freqs = Vec::with_capacity(count * modes);
    let mut peaks = Vec::with_capacity(if peak.is_some() { count } else { 0 });
    let mut failures = Vec::new();
    let mut start = 0;
    while start < count {
        let end = (start + BLOCK).min(count);
        let block: Vec<Subject> = (start..end)
            .into_par_iter()
            .map_init(
                || model.boxed_clone(),
                |m, i| {
                    let drawn = draw(&dists, seed, i);
                    let mut p = base.clone();
                    for (&k, &v) in indices.iter().zip(&drawn) {
                        p[k] = v;
                    }
                    let result = m
                        .set_parameter_values(&p)
                        .map_err(|e| e.to_string())
                        .and_then(|()| subject(m.as_ref(), peak));
                    (drawn, result)
                },
            )
            .collect();
        for (i, (drawn, result)) in (start..).zip(block) {
            values.extend(drawn);
            let result = result.and_then(|(f, p)| {
                if f.len() == modes {
                    Ok((f, p))
                } else {
                    Err(format!("{} modes instead of {modes}", f.len()))
                }
            });
            match result {
                Ok((f, p)) => {
                    freqs.extend(f);
                    peaks.extend(p);
                }
                Err(why) => {
                    failures.push((i, why));
                    freqs.extend(std::iter::repeat_n(f64::NAN, modes));
                    if peak.is_some() {
                        peaks.push((f64::NAN, f64::NAN));
                    }
                }
            }
        }
        start = end;
        progress(end);
    }
    if failures.len() == count {
        return Err(PopulationError::AllFailed(failures.swap_remove(0).1));
    }
    Ok(Population {
        count,
        parameters: variations.iter().map(|v| v.parameter.clone()).collect(),
        modes,
        values,
        frequencies_hz: freqs,
        peaks,
        failures,
    })
}

/// Subject `i`'s draws: its own generator, seeded from `(seed, i)` only.
fn draw(dists: &[Distribution], seed: u64, i: usize) -> Vec<f64> {
    // SplitMix64 (inside `seed_from_u64`) turns neighbouring seeds into unrelated states; the
    // odd multiplier keeps (seed, i) → seed' one-to-one for a fixed seed.
    let key = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(key);
    dists.iter().map(|d| d.sample(&mut rng)).collect()
}

/// The natural frequencies (Hz, ascending) of `model` about its static equilibrium, and the
/// peak of `peak`'s response there.
fn subject(model: &dyn DynModel, peak: Option<&PeakSearch>) -> Result<SubjectResult, String> {
    let n = model.dof();
    let guess = DynState::at_rest(&model.rest_guess(), model.input_count());
    // A linear model's M and K are the same at every q: no equilibrium search needed (unless
    // an output, which may be nonlinear in q, is linearised about it).
    let output_peak = matches!(peak, Some(p) if matches!(p.target, PeakTarget::Output(_)));
    let s = if model.structure().linear && model.constraint_count() == 0 && !output_peak {
        guess
    } else {
        static_equilibrium(model, &guess).map_err(|e| e.to_string())?
    };
    let lin = model
        .linearize(&s, &vec![0.0; n])
        .map_err(|e| e.to_string())?;
    let omega = if model.constraint_count() == 0 && model.massless().is_empty() {
        natural_frequencies_of(&lin.m, &lin.k).map_err(|e| e.to_string())?
    } else {
        modes_of(&lin, Vec::new())
            .map_err(|e| e.to_string())?
            .undamped
            .omega
    };
    let freqs = omega
        .into_iter()
        .map(|w| w / std::f64::consts::TAU)
        .collect();
    let found = match peak {
        None => None,
        Some(p) => Some(find_peak(model, &s, &lin, p).map_err(|e| e.to_string())?),
    };
    Ok((freqs, found))
}

/// The peak of `p`'s response of the linearisation `lin` about `s` (see [`PeakSearch`]).
fn find_peak(
    model: &dyn DynModel,
    s: &DynState,
    lin: &crate::model::LinearSystem,
    p: &PeakSearch,
) -> Result<(f64, f64), String> {
    use super::{Response, frequency_response, frequency_response_direct, output_response};
    let response = match p.target {
        PeakTarget::Coordinate(j) => Response::Transmissibility(j),
        PeakTarget::Output(j) => {
            output_response(model, s, j, p.input).map_err(|e| e.to_string())?
        }
        PeakTarget::ApparentMass => Response::ApparentMass,
        PeakTarget::Impedance => Response::Impedance,
    };
    let h = frequency_response(lin, p.input, &response, &p.freq_hz).map_err(|e| e.to_string())?;
    let mag = h.magnitude();
    let best = (0..mag.len())
        .max_by(|&a, &b| mag[a].total_cmp(&mag[b]))
        .unwrap_or(0);
    if best == 0 || best + 1 == mag.len() {
        return Ok((p.freq_hz[best], mag[best]));
    }
    // Golden-section search of |H| on the bracket of the largest grid point, in log f.
    let at = |f: f64| -> Result<f64, String> {
        frequency_response_direct(lin, p.input, &response, &[f])
            .map(|r| r.values[0].norm())
            .map_err(|e| e.to_string())
    };
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (p.freq_hz[best - 1].ln(), p.freq_hz[best + 1].ln());
    let (mut x1, mut x2) = (b - golden * (b - a), a + golden * (b - a));
    let (mut h1, mut h2) = (at(x1.exp())?, at(x2.exp())?);
    while b - a > 1e-7 {
        if h1 > h2 {
            b = x2;
            (x2, h2) = (x1, h1);
            x1 = b - golden * (b - a);
            h1 = at(x1.exp())?;
        } else {
            a = x1;
            (x1, h1) = (x2, h2);
            x2 = a + golden * (b - a);
            h2 = at(x2.exp())?;
        }
    }
    let (f, hmax) = if h1 > h2 { (x1, h1) } else { (x2, h2) };
    // The grid point itself may stand higher than the refined search found (a flat top).
    if mag[best] > hmax {
        Ok((p.freq_hz[best], mag[best]))
    } else {
        Ok((f.exp(), hmax))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distributions_parse_and_check() {
        assert_eq!(
            "normal(1.5, 0.2)".parse::<Distribution>(),
            Ok(Distribution::Normal { mean: 1.5, sd: 0.2 })
        );
        assert_eq!(
            " lognormal(4e4,0.1) ".parse::<Distribution>(),
            Ok(Distribution::LogNormal {
                median: 4e4,
                sigma: 0.1
            })
        );
        for bad in [
            "normal(1)",
            "normal(1,2,3)",
            "gauss(1,2)",
            "normal(1,inf)",
            "normal 1,2",
            "normal(1,2",
        ] {
            assert!(
                matches!(bad.parse::<Distribution>(), Err(PopulationError::Syntax(_))),
                "{bad}"
            );
        }
        for bad in ["normal(1,0)", "lognormal(-1,0.1)", "uniform(2,1)"] {
            assert!(
                matches!(bad.parse::<Distribution>(), Err(PopulationError::Range(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn draws_follow_their_distributions() {
        // 200 000 draws: the sample mean within 4 standard errors, the sd within 1 %.
        for d in [
            Distribution::Normal { mean: 3.0, sd: 0.5 },
            Distribution::LogNormal {
                median: 2.0,
                sigma: 0.3,
            },
            Distribution::Uniform {
                low: -1.0,
                high: 5.0,
            },
        ] {
            let n = 200_000;
            let x: Vec<f64> = (0..n).map(|i| draw(&[d], 7, i)[0]).collect();
            let s = summarize(&x, &[50.0]).unwrap();
            let se = d.sd() / (n as f64).sqrt();
            assert!((s.mean - d.mean()).abs() < 4.0 * se, "{d}: mean {}", s.mean);
            assert!((s.sd / d.sd() - 1.0).abs() < 0.01, "{d}: sd {}", s.sd);
        }
    }

    #[test]
    fn percentiles_interpolate() {
        let s = summarize(&[4.0, 1.0, 3.0, 2.0], &[0.0, 50.0, 25.0, 100.0]).unwrap();
        assert_eq!(
            s.percentiles,
            vec![(0.0, 1.0), (50.0, 2.5), (25.0, 1.75), (100.0, 4.0)]
        );
        assert_eq!((s.min, s.max, s.count), (1.0, 4.0, 4));
        assert!((s.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!(summarize(&[], &[50.0]).is_none());
    }

    #[test]
    fn draws_depend_on_seed_and_index_only() {
        let d = [
            Distribution::Normal { mean: 0.0, sd: 1.0 },
            Distribution::Uniform {
                low: 0.0,
                high: 1.0,
            },
        ];
        assert_eq!(draw(&d, 42, 1000), draw(&d, 42, 1000));
        assert_ne!(draw(&d, 42, 1000), draw(&d, 42, 1001));
        assert_ne!(draw(&d, 42, 1000), draw(&d, 43, 1000));
    }
}
