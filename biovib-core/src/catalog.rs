//! A catalog of models: what the command line and the report list, open by id and build with
//! a preset's parameters. Compiled models enter with [`ModelInfo::compiled`]; models read at
//! run time with [`ModelInfo::new`].

use std::sync::Arc;

use crate::analysis::{DynModel, Erased};
use crate::model::Lagrangian;

/// Builds a model with the parameters of a preset (`None`: no such preset).
pub type Builder = Arc<dyn Fn(&str) -> Option<Box<dyn DynModel>> + Send + Sync>;

/// A model of a catalog.
#[derive(Clone)]
pub struct ModelInfo {
    /// Id used on the command line (kebab-case for the built-in models, the path for a file).
    pub id: String,
    /// One-line title.
    pub title: String,
    /// Where the model comes from.
    pub source: String,
    /// What the model represents: its documentation after the title (Markdown).
    pub description: String,
    /// Parameter presets, the default first.
    pub presets: Vec<String>,
    /// Another model the report sets this one beside, if any.
    pub comparison: Option<Comparison>,
    /// The vibration exposure the report computes for the model, if any.
    pub exposure: Option<ExposureSpec>,
    /// The multipliers that are unilateral contact forces (must stay ≥ 0: a negative one means
    /// the contact would pull, the bodies would separate). The model holds every constraint
    /// as bilateral; `simulate` and the report flag the states where one of these is negative.
    pub contacts: Vec<usize>,
    /// The equilibrium path the report draws along a parameter, if any.
    pub path: Option<PathSpec>,
    build: Builder,
}

/// The exposure the report computes: the acceleration of `response` (a coordinate or an
/// output) per unit of input acceleration, frequency-weighted, and the exposure metrics at a
/// reference excitation (a sinusoidal input acceleration of 1 m/s² r.m.s. at `frequency_hz`).
#[derive(Clone, Debug, PartialEq)]
pub struct ExposureSpec {
    /// The coordinate or output whose acceleration is exposed.
    pub response: String,
    /// The weighting (Wk for the whole body's vertical axis, Wh for the hand-arm system).
    pub weighting: crate::analysis::Weighting,
    /// What the ratio is called (`"seat-to-head"`, `"handle-to-hand"`).
    pub path: String,
    /// Frequency of the reference excitation, Hz.
    pub frequency_hz: f64,
}

/// The equilibrium path the report draws: static equilibria, constraint forces, outputs and
/// natural frequencies along `parameter` (see
/// [`equilibrium_path`](crate::analysis::equilibrium_path)) — the knees' passive flexion.
#[derive(Clone, Debug, PartialEq)]
pub struct PathSpec {
    /// The parameter swept (an angle in rad is drawn in degrees).
    pub parameter: String,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values.
    pub points: usize,
    /// Outputs drawn as forces along the path (ligament tensions, N).
    pub forces: Vec<String>,
    /// Outputs drawn as the path's geometry (translations, contact points, m).
    pub geometry: Vec<String>,
    /// The output whose response to the first input is drawn at a few values of the path.
    pub response: String,
    /// Whether to draw the ligament force–elongation laws (published and the seed's).
    pub ligament_law: bool,
}

/// A comparison the report draws: the transmissibility of one coordinate in this model and
/// in another model of the catalog (another reading of the same source), over a band.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// The other model's id.
    pub other: String,
    /// The coordinate compared (present in both models).
    pub coordinate: String,
    /// Lowest frequency, Hz.
    pub from_hz: f64,
    /// Highest frequency, Hz.
    pub to_hz: f64,
}

impl std::fmt::Debug for ModelInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelInfo")
            .field("id", &self.id)
            .field("presets", &self.presets)
            .finish_non_exhaustive()
    }
}

/// Splits a model's documentation into its title (the first paragraph, without a final
/// full stop) and the rest.
pub fn title_and_description(doc: &str) -> (String, String) {
    let doc = doc.trim();
    let (first, rest) = doc.split_once("\n\n").unwrap_or((doc, ""));
    let title = first.split_whitespace().collect::<Vec<_>>().join(" ");
    (
        title.trim_end_matches('.').to_string(),
        rest.trim().to_string(),
    )
}

impl ModelInfo {
    /// An entry for a model built by `build`.
    pub fn new(
        id: impl Into<String>,
        title: impl Into<String>,
        source: impl Into<String>,
        description: impl Into<String>,
        presets: Vec<String>,
        build: Builder,
    ) -> ModelInfo {
        ModelInfo {
            id: id.into(),
            title: title.into(),
            source: source.into(),
            description: description.into(),
            presets,
            comparison: None,
            exposure: None,
            contacts: Vec::new(),
            path: None,
            build,
        }
    }

    /// The entry with an exposure for the report (see [`ExposureSpec`]).
    pub fn exposed(
        mut self,
        response: &str,
        weighting: crate::analysis::Weighting,
        path: &str,
        frequency_hz: f64,
    ) -> ModelInfo {
        self.exposure = Some(ExposureSpec {
            response: response.to_string(),
            weighting,
            path: path.to_string(),
            frequency_hz,
        });
        self
    }

    /// The entry with multipliers `indices` marked as contact forces (see
    /// [`ModelInfo::contacts`]).
    pub fn with_contacts(mut self, indices: &[usize]) -> ModelInfo {
        self.contacts = indices.to_vec();
        self
    }

    /// The entry with an equilibrium path for the report (see [`PathSpec`]).
    pub fn along(mut self, path: PathSpec) -> ModelInfo {
        self.path = Some(path);
        self
    }

    /// The entry with a comparison for the report (see [`Comparison`]).
    pub fn compared_with(
        mut self,
        other: &str,
        coordinate: &str,
        from_hz: f64,
        to_hz: f64,
    ) -> ModelInfo {
        self.comparison = Some(Comparison {
            other: other.to_string(),
            coordinate: coordinate.to_string(),
            from_hz,
            to_hz,
        });
        self
    }

    /// The entry of a compiled model: title and description from its documentation, presets
    /// from its `#[preset]` functions.
    pub fn compiled<M, const N: usize, const NU: usize>(id: &str, source: &str) -> ModelInfo
    where
        M: Lagrangian<N, NU> + Clone + Send + Sync + 'static,
    {
        let (title, description) = title_and_description(M::DESCRIPTION);
        ModelInfo::new(
            id,
            title,
            source,
            description,
            M::PRESETS.iter().map(|p| p.to_string()).collect(),
            Arc::new(|preset: &str| {
                M::with_preset(preset).map(|m| Box::new(Erased::<M, N, NU>(m)) as Box<dyn DynModel>)
            }),
        )
    }

    /// The entry of one preset of a compiled model as a model of its own (a specialisation:
    /// the finger as the three-link chain of uniform bars), its preset shown as `shown_as`:
    /// title and description from the preset's documentation.
    pub fn from_preset<M, const N: usize, const NU: usize>(
        id: &str,
        source: &str,
        preset: &'static str,
        shown_as: &'static str,
    ) -> ModelInfo
    where
        M: Lagrangian<N, NU> + Clone + Send + Sync + 'static,
    {
        let doc = M::PRESETS
            .iter()
            .position(|p| *p == preset)
            .map_or("", |i| M::PRESET_DOCS[i]);
        let (title, description) = title_and_description(doc);
        ModelInfo::new(
            id,
            title,
            source,
            description,
            vec![shown_as.to_string()],
            Arc::new(move |p: &str| {
                (p == shown_as)
                    .then(|| M::with_preset(preset))
                    .flatten()
                    .map(|m| Box::new(Erased::<M, N, NU>(m)) as Box<dyn DynModel>)
            }),
        )
    }

    /// The entry with only these presets (those another entry shows as a model of its own
    /// left out).
    pub fn with_presets(mut self, presets: &[&str]) -> ModelInfo {
        self.presets.retain(|p| presets.contains(&p.as_str()));
        let build = self.build.clone();
        let allowed: Vec<String> = self.presets.clone();
        self.build = Arc::new(move |p: &str| {
            if allowed.iter().any(|a| a == p) {
                build(p)
            } else {
                None
            }
        });
        self
    }

    /// The default preset (the first), or `None` when the model has no presets.
    pub fn default_preset(&self) -> Option<&str> {
        self.presets.first().map(String::as_str)
    }

    /// The model with a preset's parameters (`None`: no such preset).
    pub fn build(&self, preset: &str) -> Option<Box<dyn DynModel>> {
        (self.build)(preset)
    }
}

/// Models by id, in the order they were added.
#[derive(Clone, Debug, Default)]
pub struct Catalog {
    models: Vec<ModelInfo>,
}

impl From<Vec<ModelInfo>> for Catalog {
    fn from(models: Vec<ModelInfo>) -> Catalog {
        Catalog { models }
    }
}

impl Catalog {
    /// An empty catalog.
    pub fn new() -> Catalog {
        Catalog::default()
    }

    /// Adds a model (replacing one with the same id).
    pub fn push(&mut self, info: ModelInfo) {
        match self.models.iter_mut().find(|m| m.id == info.id) {
            Some(old) => *old = info,
            None => self.models.push(info),
        }
    }

    /// The catalog with `other`'s models added.
    pub fn with(mut self, other: Catalog) -> Catalog {
        for m in other.models {
            self.push(m);
        }
        self
    }

    /// The model with this id.
    pub fn find(&self, id: &str) -> Option<&ModelInfo> {
        self.models.iter().find(|m| m.id == id)
    }

    /// Every model, in order.
    pub fn iter(&self) -> impl Iterator<Item = &ModelInfo> {
        self.models.iter()
    }

    /// Number of models.
    pub fn len(&self) -> usize {
        self.models.len()
    }

    /// True when there are no models.
    pub fn is_empty(&self) -> bool {
        self.models.is_empty()
    }

    /// The ids, in order.
    pub fn ids(&self) -> Vec<&str> {
        self.models.iter().map(|m| m.id.as_str()).collect()
    }
}
