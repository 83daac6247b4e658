//! The force–elongation law of a ligament bundle: the reference implementation the knee models'
//! energies are checked against, and what the report plots.
//!
//! **Published law** (Wismans et al., *J Biomech* 13 (1980) 677–685; Blankevoort & Huiskes,
//! *J Biomech Eng* 113 (1991) 263–269; the form of OpenSim's `Blankevoort1991Ligament`): with
//! strain ε = (L − L0)/L0, linear stiffness k (N per unit strain) and the toe-region parameter
//! ε1 (0.03),
//!
//! ```text
//! F = 0                   ε ≤ 0
//! F = k ε² / (4 ε1)       0 ≤ ε ≤ 2 ε1     (toe: quadratic)
//! F = k (ε − ε1)          ε ≥ 2 ε1         (linear)
//! ```
//!
//! continuous with its derivative at 2ε1. In the K1/K2 notation of Wismans and of Hefzy &
//! Abdel-Rahman, `F = K1 (L − L0)²` and `F = K2 (L − (1 + ε1) L0)` with K1 = k / (4 ε1 L0²)
//! (N/m²) and K2 = k / L0 (N/m), so that K2 = 4 K1 ε1 L0.
//!
//! **The seed's form** (§5.2) squares both branches, `F = K2 (L − (1 + ε1) L0)²` beyond 2ε1,
//! and calls K1 the linear and K2 the parabolic coefficient: a misprint (the law it cites is
//! linear beyond the toe, and K1 is its parabolic coefficient). Read literally, with K1 as
//! above and K2 = 4 K1 so that the force is continuous, it is [`LigamentLaw::SeedLiteral`]:
//! its stiffness doubles abruptly at 2ε1 and keeps growing with the strain.

/// The toe-region strain parameter ε1 of the seed (§5.2) and of Blankevoort (1991).
pub const TOE_STRAIN: f64 = 0.03;

/// Which force–elongation law.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum LigamentLaw {
    /// Quadratic toe region to 2ε1, linear beyond, C¹ (Wismans 1980, Blankevoort 1991).
    Published,
    /// The seed's printed form read literally: quadratic in both regions, continuous force,
    /// stiffness jumping at 2ε1.
    SeedLiteral,
}

impl LigamentLaw {
    /// The law a knee model's `law` parameter selects: 0 the published law, 1 the seed's
    /// literal form (the models test `law > 0.5`).
    pub fn from_flag(flag: f64) -> LigamentLaw {
        if flag > 0.5 {
            LigamentLaw::SeedLiteral
        } else {
            LigamentLaw::Published
        }
    }

    /// A short name for tables and legends.
    pub fn name(self) -> &'static str {
        match self {
            LigamentLaw::Published => "published (Wismans/Blankevoort)",
            LigamentLaw::SeedLiteral => "seed, as printed",
        }
    }

    /// Tension, N, at strain `strain` of a bundle of linear stiffness `k` (N per unit strain)
    /// and toe parameter `toe` (ε1).
    pub fn force(self, strain: f64, k: f64, toe: f64) -> f64 {
        if strain <= 0.0 {
            return 0.0;
        }
        let k1 = k / (4.0 * toe); // per unit strain²: K1 L0².
        match self {
            _ if strain <= 2.0 * toe => k1 * strain * strain,
            LigamentLaw::Published => k * (strain - toe),
            LigamentLaw::SeedLiteral => 4.0 * k1 * (strain - toe).powi(2),
        }
    }

    /// dF/dε, N per unit strain.
    pub fn stiffness(self, strain: f64, k: f64, toe: f64) -> f64 {
        if strain <= 0.0 {
            return 0.0;
        }
        let k1 = k / (4.0 * toe);
        match self {
            _ if strain <= 2.0 * toe => 2.0 * k1 * strain,
            LigamentLaw::Published => k,
            LigamentLaw::SeedLiteral => 8.0 * k1 * (strain - toe),
        }
    }

    /// Strain energy, J, of a bundle of slack length `l0` (m): `L0 ∫₀^ε F dε`.
    pub fn energy(self, strain: f64, k: f64, toe: f64, l0: f64) -> f64 {
        if strain <= 0.0 {
            return 0.0;
        }
        let k1 = k / (4.0 * toe);
        let toe_energy = |e: f64| k1 * e.powi(3) / 3.0;
        let per_length = match self {
            _ if strain <= 2.0 * toe => toe_energy(strain),
            LigamentLaw::Published => {
                toe_energy(2.0 * toe) + 0.5 * k * ((strain - toe).powi(2) - toe * toe)
            }
            LigamentLaw::SeedLiteral => {
                toe_energy(2.0 * toe) + 4.0 * k1 * ((strain - toe).powi(3) - toe.powi(3)) / 3.0
            }
        };
        l0 * per_length
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const K: f64 = 2500.0;

    #[test]
    fn force_and_stiffness_are_continuous_at_the_end_of_the_toe() {
        let e = 2.0 * TOE_STRAIN;
        let h = 1e-12;
        let law = LigamentLaw::Published;
        let (below, above) = (
            law.force(e - h, K, TOE_STRAIN),
            law.force(e + h, K, TOE_STRAIN),
        );
        assert!((below - above).abs() <= 1e-8, "{below} vs {above}");
        assert!((law.force(e, K, TOE_STRAIN) - K * TOE_STRAIN).abs() <= 1e-12 * K);
        let (sb, sa) = (
            law.stiffness(e - h, K, TOE_STRAIN),
            law.stiffness(e + h, K, TOE_STRAIN),
        );
        assert!((sb - sa).abs() <= 1e-6 * K, "{sb} vs {sa}");
        // The seed's literal form: the force is continuous, the stiffness doubles.
        let seed = LigamentLaw::SeedLiteral;
        let (below, above) = (
            seed.force(e - h, K, TOE_STRAIN),
            seed.force(e + h, K, TOE_STRAIN),
        );
        assert!((below - above).abs() <= 1e-8);
        let ratio = seed.stiffness(e + h, K, TOE_STRAIN) / seed.stiffness(e - h, K, TOE_STRAIN);
        assert!((ratio - 2.0).abs() <= 1e-9, "{ratio}");
    }

    #[test]
    fn the_k1_k2_form_is_the_same_law() {
        // Wismans' notation with K1 = k/(4 ε1 L0²), K2 = k/L0.
        let l0 = 0.035;
        let (k1, k2) = (K / (4.0 * TOE_STRAIN * l0 * l0), K / l0);
        for strain in [0.01, 0.05, 0.06, 0.1, 0.2] {
            let l = l0 * (1.0 + strain);
            let wismans = if strain <= 2.0 * TOE_STRAIN {
                k1 * (l - l0).powi(2)
            } else {
                k2 * (l - (1.0 + TOE_STRAIN) * l0)
            };
            let ours = LigamentLaw::Published.force(strain, K, TOE_STRAIN);
            assert!((wismans - ours).abs() <= 1e-12 * ours.abs().max(1.0));
        }
        assert!((k2 - 4.0 * k1 * TOE_STRAIN * l0).abs() <= 1e-9 * k2);
    }

    proptest! {
        #[test]
        fn tension_only(strain in -1.0f64..0.0, k in 1.0f64..1e4) {
            for law in [LigamentLaw::Published, LigamentLaw::SeedLiteral] {
                prop_assert_eq!(law.force(strain, k, TOE_STRAIN), 0.0);
                prop_assert_eq!(law.energy(strain, k, TOE_STRAIN, 0.03), 0.0);
            }
        }

        #[test]
        fn the_energy_derivative_is_the_force(strain in 1e-4f64..0.3, k in 1.0f64..1e4) {
            // dE/dL = (1/L0) dE/dε = F, by central differences (relative error of h²).
            let l0 = 0.04;
            for law in [LigamentLaw::Published, LigamentLaw::SeedLiteral] {
                let h = 1e-6 * strain;
                let de = (law.energy(strain + h, k, TOE_STRAIN, l0)
                    - law.energy(strain - h, k, TOE_STRAIN, l0))
                    / (2.0 * h * l0);
                let f = law.force(strain, k, TOE_STRAIN);
                // Across the kink of the seed's form the difference sees both sides.
                let near_kink = (strain - 2.0 * TOE_STRAIN).abs() <= h;
                prop_assume!(!near_kink);
                prop_assert!((de - f).abs() <= 1e-6 * f.abs().max(1e-3 * k), "{law:?}: {de} vs {f}");
                let ds = (law.force(strain + h, k, TOE_STRAIN) - law.force(strain - h, k, TOE_STRAIN)) / (2.0 * h);
                prop_assert!((ds - law.stiffness(strain, k, TOE_STRAIN)).abs() <= 1e-5 * k);
            }
        }

        #[test]
        fn monotone(a in 0.0f64..0.3, b in 0.0f64..0.3) {
            for law in [LigamentLaw::Published, LigamentLaw::SeedLiteral] {
                let (lo, hi) = (a.min(b), a.max(b));
                prop_assert!(law.force(lo, K, TOE_STRAIN) <= law.force(hi, K, TOE_STRAIN));
            }
        }
    }
}
