//! `biovib new`: a model crate to start from — one model with presets, a test against its
//! hand derivation, a benchmark of the generated code against the hand-written one, and a
//! `main.rs` that gives the model every command of `biovib`.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::{CliError, Context, usage};

/// `biovib new NAME [--dir DIR] [--biovib PATH]`.
#[derive(clap::Args, Debug)]
pub struct NewArgs {
    /// The crate's name (letters, digits and `_`, starting with a letter).
    name: String,
    /// Where to create it (default: `./NAME`); it must not exist or be empty.
    #[arg(long)]
    dir: Option<PathBuf>,
    /// The biovib source tree to depend on (default: the one this binary was built from).
    #[arg(long)]
    biovib: Option<PathBuf>,
}

/// The source tree this binary was built from.
const SOURCE_TREE: &str = env!("CARGO_MANIFEST_DIR");

impl NewArgs {
    pub fn run(&self, _ctx: &Context, out: &mut dyn Write) -> Result<(), CliError> {
        let name = &self.name;
        let valid = name.chars().next().is_some_and(|c| c.is_ascii_lowercase())
            && name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        if !valid {
            return Err(usage(format!(
                "new: '{name}' is not a crate name here (lower-case letters, digits and _, starting with a letter)"
            )));
        }
        let dir = self.dir.clone().unwrap_or_else(|| PathBuf::from(name));
        if dir.exists() {
            let empty = dir.is_dir()
                && std::fs::read_dir(&dir)
                    .map(|mut d| d.next().is_none())
                    .unwrap_or(false);
            if !empty {
                return Err(usage(format!(
                    "new: {} exists and is not an empty directory; nothing was written",
                    dir.display()
                )));
            }
        }
        let biovib = self
            .biovib
            .clone()
            .unwrap_or_else(|| PathBuf::from(SOURCE_TREE));
        let biovib = biovib.canonicalize().map_err(|e| {
            usage(format!(
                "new: --biovib {}: {e} (the biovib source tree to depend on)",
                biovib.display()
            ))
        })?;
        if !biovib.join("Cargo.toml").is_file() {
            return Err(usage(format!(
                "new: {} holds no Cargo.toml (the biovib source tree to depend on)",
                biovib.display()
            )));
        }
        let files = template(name, &biovib);
        // Everything is written into a temporary directory beside the target, then renamed
        // into place: the crate appears whole or not at all.
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(|e| {
            CliError::Failed(format!("new: cannot create {}: {e}", parent.display()))
        })?;
        let temp = tempfile::Builder::new()
            .prefix(".biovib-new-")
            .tempdir_in(&parent)
            .map_err(|e| {
                CliError::Failed(format!("new: cannot write in {}: {e}", parent.display()))
            })?;
        for (path, text) in &files {
            let target = temp.path().join(path);
            if let Some(p) = target.parent() {
                std::fs::create_dir_all(p)
                    .map_err(|e| CliError::Failed(format!("new: {}: {e}", p.display())))?;
            }
            std::fs::write(&target, text)
                .map_err(|e| CliError::Failed(format!("new: {}: {e}", target.display())))?;
        }
        if dir.exists() {
            std::fs::remove_dir(&dir)
                .map_err(|e| CliError::Failed(format!("new: {}: {e}", dir.display())))?;
        }
        let kept = temp.keep();
        std::fs::rename(&kept, &dir).map_err(|e| {
            let _ = std::fs::remove_dir_all(&kept);
            CliError::Failed(format!("new: cannot create {}: {e}", dir.display()))
        })?;
        writeln!(
            out,
            "created {} ({} files): cd {} && cargo test && cargo run -- modes {}",
            dir.display(),
            files.len(),
            dir.display(),
            name.replace('_', "-")
        )?;
        Ok(())
    }
}

/// The crate's files: (relative path, contents).
fn template(name: &str, biovib: &Path) -> Vec<(&'static str, String)> {
    let id = name.replace('_', "-");
    let cargo = format!(
        r#"[package]
name = "{name}"
version = "0.1.0"
edition = "2024"
rust-version = "1.95"

[dependencies]
biovib = {{ path = "{biovib}" }}

[dev-dependencies]
criterion = {{ version = "0.7", default-features = false, features = ["cargo_bench_support"] }}

[[bench]]
name = "equations"
harness = false

# The macro derives the equations at compile time: optimise it (a profile is not inherited
# from biovib's workspace; without this the derivation is about twice as slow).
[profile.dev.build-override]
opt-level = 3
[profile.test.build-override]
opt-level = 3
[profile.release.build-override]
opt-level = 3
"#,
        biovib = biovib.display().to_string().replace('\\', "/")
    );
    let lib = format!(
        r#"//! {name}: a two-mass seat-and-trunk model on a vibrating floor, written as energies.

use biovib::lagrangian;

/// Seat and trunk on a vibrating floor.
///
/// Two masses in a chain: the seat on its suspension (k1, c1) over the floor, the trunk on the
/// cushion (k2, c2) over the seat. Coordinates: vertical displacements, m. Input: the floor's
/// vertical displacement, m.
#[lagrangian(crate = ::biovib::biovib_core)]
pub mod seat {{
    /// Parameters (SI units).
    pub struct Params {{
        /// Seat mass, kg.
        pub m1: f64,
        /// Trunk mass, kg.
        pub m2: f64,
        /// Suspension stiffness, N/m.
        pub k1: f64,
        /// Cushion stiffness, N/m.
        pub k2: f64,
        /// Suspension damping, N·s/m.
        pub c1: f64,
        /// Cushion damping, N·s/m.
        pub c2: f64,
    }}

    /// Vertical displacements, m.
    pub struct Coords {{
        /// The seat.
        pub z1: f64,
        /// The trunk.
        pub z2: f64,
    }}

    /// The floor, m.
    pub struct Inputs {{
        /// Vertical displacement of the floor.
        pub floor: f64,
    }}

    /// Kinetic energy, J.
    pub fn kinetic(p: &Params, v: &Coords) -> f64 {{
        0.5 * p.m1 * v.z1.powi(2) + 0.5 * p.m2 * v.z2.powi(2)
    }}

    /// Potential energy of the springs, J.
    pub fn potential(p: &Params, q: &Coords, u: &Inputs) -> f64 {{
        0.5 * p.k1 * (q.z1 - u.floor).powi(2) + 0.5 * p.k2 * (q.z2 - q.z1).powi(2)
    }}

    /// Rayleigh dissipation of the dampers, W.
    pub fn dissipation(p: &Params, v: &Coords, du: &Inputs) -> f64 {{
        0.5 * p.c1 * (v.z1 - du.floor).powi(2) + 0.5 * p.c2 * (v.z2 - v.z1).powi(2)
    }}

    /// A suspended seat with a 60 kg trunk (values for illustration).
    #[preset]
    pub fn typical() -> Params {{
        Params {{ m1: 15.0, m2: 60.0, k1: 4.0e4, k2: 6.0e4, c1: 800.0, c2: 1.2e3 }}
    }}

    /// The same, stiffer and less damped.
    #[preset]
    pub fn firm() -> Params {{
        Params {{ k1: 8.0e4, c1: 400.0, ..typical() }}
    }}
}}

/// The equations written by hand: M and f of M q̈ = f, for the tests and the benchmark.
pub mod hand {{
    use super::seat::Params;

    /// M and f at q, q̇ and the floor's u, u̇.
    pub fn mass_and_forcing(p: &Params, q: [f64; 2], qd: [f64; 2], u: f64, ud: f64) -> ([[f64; 2]; 2], [f64; 2]) {{
        let m = [[p.m1, 0.0], [0.0, p.m2]];
        let f = [
            -p.k1 * (q[0] - u) + p.k2 * (q[1] - q[0]) - p.c1 * (qd[0] - ud) + p.c2 * (qd[1] - qd[0]),
            -p.k2 * (q[1] - q[0]) - p.c2 * (qd[1] - qd[0]),
        ];
        (m, f)
    }}
}}

/// The catalog of this crate's models (beside the seed's, in `main.rs`).
pub fn catalog() -> biovib::catalog::Catalog {{
    let mut c = biovib::catalog::Catalog::new();
    c.push(biovib::catalog::ModelInfo::compiled::<seat::Model, {{ seat::DOF }}, {{ seat::INPUT_COUNT }}>(
        "{id}",
        "{name}",
    ));
    c
}}
"#
    );
    let main = format!(
        r#"//! Every `biovib` command for this crate's models, beside the seed's:
//! `cargo run -- modes {id}`, `cargo run -- report --models {id}`.

fn main() -> std::process::ExitCode {{
    biovib::cli::main_with(biovib::models::catalog().with({name}::catalog()))
}}
"#
    );
    let test = format!(
        r#"//! The generated equations against the hand derivation, at random states and parameters.

use biovib::nalgebra::{{DMatrix, DVector}};
use biovib::testing::{{HandDerivation, Sampling, check_with_oracle, compare_with_hand}};
use biovib::{{DynState, Erased, Lagrangian}};
use {name}::{{hand, seat}};

#[test]
fn generated_equations_equal_the_hand_derivation() {{
    let params = |p: &[f64]| seat::Params::from_array(&p.try_into().unwrap());
    let at = |s: &DynState| ([s.q[0], s.q[1]], [s.qd[0], s.qd[1]], s.u[0], s.ud[0]);
    let derivation = HandDerivation::new()
        .mass(move |p, s| {{
            let (q, qd, u, ud) = at(s);
            let (m, _) = hand::mass_and_forcing(&params(p), q, qd, u, ud);
            DMatrix::from_fn(2, 2, |i, j| m[i][j])
        }})
        .forcing(move |p, s| {{
            let (q, qd, u, ud) = at(s);
            DVector::from_column_slice(&hand::mass_and_forcing(&params(p), q, qd, u, ud).1)
        }});
    for preset in ["typical", "firm"] {{
        let model = Erased::new(seat::Model::with_preset(preset).unwrap());
        compare_with_hand(&model, &derivation, &Sampling::default())
            .unwrap()
            .assert_within(1e-12);
    }}
}}

#[test]
fn generated_equations_equal_automatic_differentiation() {{
    // M, f, K, C and B against exact derivatives of the energies (dual numbers).
    let model = seat::Model::with_preset("firm").unwrap();
    let s = biovib::State::<2, 1> {{
        t: 0.0,
        q: [1e-3, -2e-3].into(),
        qd: [0.1, 0.3].into(),
        u: [5e-4].into(),
        ud: [0.02].into(),
        udd: [1.0].into(),
    }};
    check_with_oracle(&model, &s).unwrap().assert_within(1e-12);
}}

#[test]
fn natural_frequencies_are_those_of_the_chain() {{
    let model = Erased::new(seat::Model::with_preset("typical").unwrap());
    let modes = biovib::analysis::modal_analysis(&model).unwrap();
    // det(K − ω² M) = 0 for the two-mass chain, solved by hand.
    let p = seat::typical();
    let (a, b, c) = (
        p.m1 * p.m2,
        -(p.m1 * p.k2 + p.m2 * (p.k1 + p.k2)),
        p.k1 * p.k2,
    );
    let disc = (b * b - 4.0 * a * c).sqrt();
    let omega = [((-b - disc) / (2.0 * a)).sqrt(), ((-b + disc) / (2.0 * a)).sqrt()];
    for (got, want) in modes.undamped.omega.iter().zip(omega) {{
        assert!((got - want).abs() < 1e-10 * want, "{{got}} vs {{want}}");
    }}
}}
"#
    );
    let bench = format!(
        r#"//! M and f of the generated code against the hand-written functions, at 64 states.

use std::hint::black_box;

use biovib::nalgebra::SVector;
use biovib::{{Lagrangian, State}};
use criterion::{{Criterion, criterion_group, criterion_main}};
use {name}::{{hand, seat}};

fn bench(c: &mut Criterion) {{
    let p = seat::typical();
    let model = seat::Model::new(p);
    let states: Vec<State<2, 1>> = (0..64)
        .map(|k| {{
            let x = 0.1 * k as f64;
            State {{
                t: 0.0,
                q: SVector::from([1e-3 * x.sin(), 2e-3 * x.cos()]),
                qd: SVector::from([0.1 * x.cos(), -0.2 * x.sin()]),
                u: SVector::from([1e-3 * x]),
                ud: SVector::from([0.01]),
                udd: SVector::from([0.0]),
            }}
        }})
        .collect();
    c.bench_function("generated M + f", |b| {{
        b.iter(|| {{
            for s in &states {{
                black_box(model.mass_and_forcing(black_box(s)));
            }}
        }})
    }});
    c.bench_function("hand-written M + f", |b| {{
        b.iter(|| {{
            for s in &states {{
                let s = black_box(s);
                black_box(hand::mass_and_forcing(&p, [s.q[0], s.q[1]], [s.qd[0], s.qd[1]], s.u[0], s.ud[0]));
            }}
        }})
    }});
}}

criterion_group!(benches, bench);
criterion_main!(benches);
"#
    );
    let readme = format!(
        "# {name}\n\nA biovib model crate: `src/lib.rs` holds the model as energies (`#[lagrangian]`), \
         its presets and a hand derivation; `tests/` compares the generated equations with it \
         (`biovib::testing`); `benches/` times the generated code against the hand-written one; \
         `src/main.rs` gives the model every `biovib` command:\n\n```sh\ncargo test\ncargo run -- modes {id}\n\
         cargo run -- frf {id} --output transmissibility:z2 --from 0.5 --to 20 --points 200 --log\n\
         cargo run -- report --models {id} --out report\ncargo bench\n```\n"
    );
    vec![
        ("Cargo.toml", cargo),
        ("src/lib.rs", lib),
        ("src/main.rs", main),
        ("tests/hand.rs", test),
        ("benches/equations.rs", bench),
        ("README.md", readme),
        (".gitignore", "/target\n/report\n".to_string()),
    ]
}
