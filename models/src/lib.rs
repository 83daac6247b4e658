//! The seed report's biomechanical vibration models, each written as energies in a
//! `#[lagrangian]` module with its parameter presets, and the catalog the command line uses.
//!
//! Presets: `published` is exactly what the seed computed, `corrected` where the seed's
//! computation departs from its own tables, `reference` literature values where the seed
//! prints none.

#![warn(missing_docs)]

use biovib_core::analysis::Weighting::{Wh, Wk};
use biovib_core::catalog::{Catalog, ModelInfo, PathSpec};

/// Reference excitations of the report's exposures: a sinusoidal input acceleration of
/// 1 m/s² r.m.s. at a frequency typical of the exposure — 5 Hz for the whole body (vehicle
/// seats, near its resonance), 40 Hz for the hand-arm system (hand-held power tools).
const WHOLE_BODY_HZ: f64 = 5.0;
const HAND_ARM_HZ: f64 = 40.0;

pub mod body_4dof_iso;
pub mod body_4dof_iso_maxwell;
pub mod body_7dof_goel;
pub mod body_7dof_patil;
pub mod elbow_2dof;
pub mod elbow_2dof_rigid;
pub mod hand_arm_3dof_pendulum;
pub mod hand_arm_3dof_suggs_mishoe;
pub mod hand_arm_8dof;
pub mod knee_3d;
pub mod knee_sagittal;

/// The natural pulsations and frequencies exactly as the seed prints them, for the models whose
/// tables it computes (JSON: `models.<id>.omega_rad_s`, `freq_hz`, `seed_section`, `notes`).
pub const SEED_TABLES_JSON: &str = include_str!("../data/seed-tables.json");

/// A catalog entry for the compiled model of module `$m`.
macro_rules! entry {
    ($m:ident, $id:literal, $source:literal) => {
        ModelInfo::compiled::<$m::Model, { $m::DOF }, { $m::INPUT_COUNT }>($id, $source)
    };
}

/// The knees' passive flexion for the report: 0–90° in 5° steps, every bundle's tension, the
/// contact path, and the tuberosity's anterior response to the floor's vibration.
fn passive_flexion(geometry: &[&str]) -> PathSpec {
    PathSpec {
        parameter: "posture".into(),
        from: 0.0,
        to: std::f64::consts::FRAC_PI_2,
        points: 19,
        forces: [
            "acl_am", "acl_pl", "pcl_al", "pcl_pm", "mcl_s", "mcl_d", "mcl_p", "lcl", "pfl",
            "capsule",
        ]
        .iter()
        .map(|b| format!("{b}_force"))
        .collect(),
        geometry: geometry.iter().map(|g| g.to_string()).collect(),
        response: "drawer".into(),
        ligament_law: true,
    }
}

/// Every model, in catalog order.
pub fn catalog() -> Catalog {
    Catalog::from(vec![
        entry!(hand_arm_8dof, "hand-arm-8dof", "seed §3.1, tables 1-2").exposed(
            "x_5",
            Wh,
            "shoulder-to-palm",
            HAND_ARM_HZ,
        ),
        entry!(
            hand_arm_3dof_suggs_mishoe,
            "hand-arm-3dof-suggs-mishoe",
            "seed §3.3"
        )
        .exposed("x3", Wh, "shoulder-to-hand", HAND_ARM_HZ),
        entry!(elbow_2dof, "elbow-2dof", "seed §3.3").exposed(
            "hand_along",
            Wh,
            "handle-to-hand",
            HAND_ARM_HZ,
        ),
        entry!(elbow_2dof_rigid, "elbow-2dof-rigid", "seed §3.3").exposed(
            "hand_along",
            Wh,
            "handle-to-hand",
            HAND_ARM_HZ,
        ),
        entry!(
            hand_arm_3dof_pendulum,
            "hand-arm-3dof-pendulum",
            "seed §3.1"
        )
        .with_presets(&["reference"])
        .exposed("distal_along", Wh, "shoulder-to-hand", HAND_ARM_HZ),
        // The finger is the same three-link chain, of uniform bars.
        ModelInfo::from_preset::<
            hand_arm_3dof_pendulum::Model,
            { hand_arm_3dof_pendulum::DOF },
            { hand_arm_3dof_pendulum::INPUT_COUNT },
        >("finger-3dof", "seed §3.1", "finger", "reference")
        .exposed("distal_along", Wh, "base-to-fingertip phalanx", HAND_ARM_HZ),
        entry!(body_7dof_patil, "body-7dof-patil", "seed §4, table 3").exposed(
            "z_6",
            Wk,
            "seat-to-head",
            WHOLE_BODY_HZ,
        ),
        entry!(body_4dof_iso, "body-4dof-iso", "seed §4").exposed(
            "z_3",
            Wk,
            "seat-to-head",
            WHOLE_BODY_HZ,
        ),
        // The head's transmissibility in the ISO band, beside the pure-damper reading.
        entry!(body_4dof_iso_maxwell, "body-4dof-iso-maxwell", "seed §4")
            .compared_with("body-4dof-iso", "z_3", 0.5, 31.5)
            .exposed("z_3", Wk, "seat-to-head", WHOLE_BODY_HZ),
        entry!(body_7dof_goel, "body-7dof-goel", "seed §4").exposed(
            "z_4",
            Wk,
            "floor-to-head",
            WHOLE_BODY_HZ,
        ),
        // The knees' contact forces are multipliers 0 (and 1): compressive when positive.
        entry!(knee_sagittal, "knee-sagittal", "seed §5.2")
            .with_contacts(&[0])
            .along(passive_flexion(&["contact_ap"])),
        entry!(knee_3d, "knee-3d", "seed §5.2")
            .with_contacts(&[0, 1])
            .along(passive_flexion(&[
                "medial_contact_x",
                "medial_contact_z",
                "lateral_contact_x",
                "lateral_contact_z",
            ])),
    ])
}
