//! Seed §4: the ISO 7962 4-DOF body model with each k* as a spring in series with its damper
//! (id `body-4dof-iso-maxwell`).
//!
//! The model, its parameters and presets are documented on the module
//! [`body_4dof_iso_maxwell`].

use biovib_macros::lagrangian;

/// ISO 7962:1987 body model with Maxwell arms: k* in series with each damper.
///
/// Seed §4, the second reading of the ISO 7962:1987 model (id `body-4dof-iso-maxwell`; the
/// first is `body-4dof-iso`). The seed prints two sets of stiffnesses, kᵢ and kᵢ*, without the
/// figure that would say how they connect. `body-4dof-iso` keeps the dampers pure and records
/// k* as data; this model reads each k*ᵢ as a spring **in series with the damper cᵢ** — a
/// Maxwell arm — in parallel with kᵢ: every level is then a standard linear solid, whose
/// dynamic stiffness is `kᵢ + iω cᵢ k*ᵢ / (k*ᵢ + iω cᵢ)`.
///
/// **Topology** (as in `body-4dof-iso`): a serial chain support → m1 → m2 → m3 → m4 (the
/// head, z_3). Between level i's lower body (the support for i = 0) and mᵢ act the spring kᵢ
/// and the Maxwell arm: the damper cᵢ from the lower body to a massless node, the spring k*ᵢ
/// from the node to mᵢ.
///
/// **Why the nodes are coordinates by their springs' stretch.** The node between a damper and
/// a spring of 6.5·10¹⁰ N/m sits within 10⁻⁶ of its mass's position in band; as an absolute
/// coordinate its spring force would be the difference of two nearly equal numbers, which
/// loses digits: measured against a 60-digit matrix exponential, exact stepping from a
/// displaced state was 1.8·10⁻⁸ of the motion off with absolute node coordinates and
/// 2.4·10⁻⁹ off with stretches; the rest was the rounding of an eigen-decomposition whose
/// eigenvalues span 30 to 1.1·10⁸ 1/s, and with each eigenpair refined by a Newton step it is
/// 2.4·10⁻¹² off (`tests/reference/maxwell_exponential.py`).
///
/// **What the reading changes.** The arms' corner frequencies k*ᵢ/(2π cᵢ) are 77 kHz and
/// 18 MHz at levels 1–2 — there the arms are pure dashpots in band, as in `body-4dof-iso` —
/// but 28 Hz and 12 Hz at levels 3–4: towards those frequencies the upper arms turn from
/// dampers into springs and dissipate less. The head's transmissibility peaks at 2.81 at
/// 5.58 Hz instead of 2.34 at 5.07 Hz, and is higher than with pure dampers from 3.7 Hz to
/// 26.4 Hz (at 10 Hz 1.19 against 0.82); the second damped mode moves from 8.4 Hz with ζ = 0.68
/// to 14.9 Hz with ζ = 0.24. The report shows both readings' head transmissibility from 0.5
/// to 31.5 Hz. The undamped modes (the massless nodes condensed: with no damping the arms
/// carry no force) are those of `body-4dof-iso`.
///
/// **Coordinates** (m): `z_0`…`z_3`, the masses' absolute vertical displacements; `e_0`…`e_3`,
/// the stretches of the series springs (massless: the node of arm i is at zᵢ − eᵢ). **Input**
/// `u` (m): the support's vertical motion. **Energies**: `T = ½ Σ mᵢ żᵢ²`,
/// `V = ½ Σ kᵢ (zᵢ − zᵢ₋₁)² + ½ Σ k*ᵢ eᵢ²`, `D = ½ Σ cᵢ (żᵢ − ėᵢ − żᵢ₋₁)²` with z₋₁ = u.
#[lagrangian]
pub mod body_4dof_iso_maxwell {
    /// Masses (kg), stiffnesses (N/m), dampers (N·s/m), level 1 at the support.
    pub struct Params {
        /// Masses, kg.
        pub m: [f64; 4],
        /// Level stiffnesses, N/m.
        pub k: [f64; 4],
        /// Stiffnesses in series with the dampers, N/m.
        pub k_star: [f64; 4],
        /// Level dampers, N·s/m.
        pub c: [f64; 4],
    }

    /// Vertical displacements and stretches, m.
    pub struct Coords {
        /// Displacements of m1…m4 (z_3 is the head).
        pub z: [f64; 4],
        /// Stretches of the series springs k*: the massless node between damper i and its
        /// spring sits at zᵢ − eᵢ.
        pub e: [f64; 4],
    }

    /// Prescribed motion.
    pub struct Inputs {
        /// Support displacement, m.
        pub u: f64,
    }

    /// Kinetic energy, J (the nodes carry none).
    pub fn kinetic(p: &Params, v: &Coords) -> f64 {
        let mut t = 0.0;
        for i in 0..4 {
            t += 0.5 * p.m[i] * v.z[i].powi(2);
        }
        t
    }

    /// Spring energy, J: the level springs and the series springs.
    pub fn potential(p: &Params, q: &Coords, u: &Inputs) -> f64 {
        let mut energy = 0.0;
        for i in 0..4 {
            let below = if i == 0 { u.u } else { q.z[i - 1] };
            energy += 0.5 * p.k[i] * (q.z[i] - below).powi(2);
            energy += 0.5 * p.k_star[i] * q.e[i].powi(2);
        }
        energy
    }

    /// Rayleigh dissipation, W: each damper between the level below and its node.
    pub fn dissipation(p: &Params, v: &Coords, du: &Inputs) -> f64 {
        let mut d = 0.0;
        for i in 0..4 {
            let below = if i == 0 { du.u } else { v.z[i - 1] };
            d += 0.5 * p.c[i] * (v.z[i] - v.e[i] - below).powi(2);
        }
        d
    }

    /// The `published` preset: the values the seed prints (k4 = 36,47·10³ N/m with a decimal
    /// comma), k* as `body-4dof-iso` records them.
    #[preset]
    pub fn published() -> Params {
        Params {
            m: [8.24, 8.05, 44.85, 13.86],
            k: [22.0e8, 20.13e4, 88.56e3, 36.47e3],
            k_star: [36.0e7, 65.0e9, 52.34e4, 69.3e3],
            c: [748.1, 578.0, 2964.0, 901.8],
        }
    }
}

pub use body_4dof_iso_maxwell::*;
