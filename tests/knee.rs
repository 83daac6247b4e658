//! The knees (seed §5.2): the ligament law the models carry, the contact geometry, static
//! equilibria that balance, energy kept in motion, the load-sharing the sources describe, and
//! what the command line reports of them.

use std::process::Command;

use biovib_core::analysis::{
    EquilibriumPoint, Erased, LigamentLaw, Method, Options, Signal, equilibrium_path, simulate_dyn,
};
use biovib_core::{ConstraintValues, DynModel, Energies, Lagrangian, State};
use models::{knee_3d, knee_sagittal};
use nalgebra::{Rotation3, Vector3};

const BUNDLES: [&str; 10] = [
    "acl_am", "acl_pl", "pcl_al", "pcl_pm", "mcl_s", "mcl_d", "mcl_p", "lcl", "pfl", "capsule",
];

fn biovib() -> Command {
    Command::new(env!("CARGO_BIN_EXE_biovib"))
}

/// The output named `name` at an equilibrium.
fn output(model: &dyn DynModel, point: &EquilibriumPoint, name: &str) -> f64 {
    let i = model
        .outputs()
        .iter()
        .position(|o| *o == name)
        .unwrap_or_else(|| panic!("no output {name}"));
    point.outputs[i]
}

/// The 3-D knee's tibia pose from its coordinates, independently of the model: the rotation
/// R = Rz(−flexion) Rx(adduction) Ry(rotation) (nalgebra's) and the translation.
fn pose(q: &[f64]) -> (Rotation3<f64>, Vector3<f64>) {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), -q[3])
        * Rotation3::from_axis_angle(&Vector3::x_axis(), q[4])
        * Rotation3::from_axis_angle(&Vector3::y_axis(), q[5]);
    (r, Vector3::new(q[0], q[1], q[2]))
}

fn path(model: &mut dyn DynModel, degrees: &[f64]) -> Vec<EquilibriumPoint> {
    let values: Vec<f64> = degrees.iter().map(|d| d.to_radians()).collect();
    equilibrium_path(model, "posture", &values).unwrap()
}

/// The tensions and strains the models report are the reference law's, for both laws, at
/// strains across the slack, toe and linear regions (and the seed's kink at 2ε1).
#[test]
fn the_models_carry_the_reference_law() {
    for law in [LigamentLaw::Published, LigamentLaw::SeedLiteral] {
        let mut p = knee_sagittal::standing();
        p.law = if law == LigamentLaw::SeedLiteral {
            1.0
        } else {
            0.0
        };
        let model = Erased::new(knee_sagittal::Model::new(p));
        let names = model.outputs();
        let mut seen = [false; 3];
        for k in 0..40 {
            let x = k as f64 / 39.0;
            let q = [-6e-3 + 12e-3 * x, -1e-3 + 2e-3 * (7.0 * x).sin(), 1.6 * x];
            let s = biovib_core::analysis::DynState::at_rest(&q, 3);
            let mut out = biovib_core::OutputValues::zeros(names.len());
            model.output_values(&s, &[0.0; 3], &mut out).unwrap();
            for (i, b) in BUNDLES.iter().enumerate() {
                let e = out.y[names
                    .iter()
                    .position(|n| *n == format!("{b}_strain"))
                    .unwrap()];
                let f = out.y[names
                    .iter()
                    .position(|n| *n == format!("{b}_force"))
                    .unwrap()];
                let want = law.force(e, p.lig_k[i], p.toe);
                assert!(
                    (f - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "{law:?} {b} at strain {e}: {f} vs {want}"
                );
                seen[if e <= 0.0 {
                    0
                } else if e <= 2.0 * p.toe {
                    1
                } else {
                    2
                }] = true;
            }
        }
        assert_eq!(seen, [true; 3], "the poses reach every region of the law");
    }
}

/// A sphere on a plane at a known pose: the three-dimensional knee's contact residual is the
/// sphere centre's distance from the plane less the radius, computed here with nalgebra's
/// rotations — with the seed's own sphere and plane values (Hefzy & Abdel-Rahman, lateral
/// r, h, k, l = 21, 23.75, 18, 12 mm on z' = 0.358 y' + 213 mm; medial 20, 2.3, 16, 11.5 mm on
/// z' = −0.341 y' + 212.9 mm), the seed's z read as the model's vertical y.
#[test]
fn sphere_on_plane_contact_geometry() {
    let mut p = knee_3d::standing();
    let mm = 1e-3;
    // Seed frame (x, y, z) → model frame (x, z, y): the seed's z is vertical.
    let seed_point = |x: f64, y: f64, z: f64| [x * mm, z * mm, y * mm];
    p.lateral_centre = seed_point(23.75, 18.0, 12.0);
    p.lateral_radius = 21.0 * mm;
    p.medial_centre = seed_point(2.3, 16.0, 11.5);
    p.medial_radius = 20.0 * mm;
    // z' = m y' + c: normal (0, −m, 1)/√(1 + m²) in seed axes, offset c/√(1 + m²).
    let plane = |m: f64, c: f64| {
        let n = (1.0 + m * m).sqrt();
        [0.0, 1.0 / n, -m / n, c * mm / n]
    };
    p.lateral_plane = plane(0.358, 213.0);
    p.medial_plane = plane(-0.341, 212.9);
    let model = knee_3d::Model::new(p);
    let q = [4e-3, -0.2, 3e-3, 0.6, 0.05, -0.12];
    let s = State::<6, 3> {
        t: 0.0,
        q: q.into(),
        qd: [0.0; 6].into(),
        u: [0.0; 3].into(),
        ud: [0.0; 3].into(),
        udd: [0.0; 3].into(),
    };
    let mut values = ConstraintValues::zeros(3, 6, 3);
    model.constraints(&s, &mut values).unwrap();
    // The centre in the tibia frame, Rᵀ(c − t).
    let (r, t) = pose(&q);
    for (k, (centre, radius, plane)) in [
        (p.medial_centre, p.medial_radius, p.medial_plane),
        (p.lateral_centre, p.lateral_radius, p.lateral_plane),
    ]
    .into_iter()
    .enumerate()
    {
        let local = r.inverse() * (Vector3::from(centre) - t);
        let normal = Vector3::new(plane[0], plane[1], plane[2]);
        let want = normal.dot(&local) - plane[3] - radius;
        assert!(
            (values.phi[k] - want).abs() <= 1e-15,
            "contact {k}: {} vs {want}",
            values.phi[k]
        );
    }
    assert!((values.phi[2] - (q[3] - p.posture)).abs() <= 1e-15);
    // The seed's condyle centres are 21.5 mm apart; its own Table 4 says 45.9 ± 3.4 mm.
    let d = Vector3::from(p.lateral_centre) - Vector3::from(p.medial_centre);
    assert!((d.norm() / mm - 21.54).abs() < 0.01, "{}", d.norm() / mm);
}

/// The sagittal contact: the condyle's centre one radius above the plateau line, against a
/// direct computation, and the preset's condyle touching the plateau at the reference pose.
#[test]
fn circle_on_line_contact_geometry() {
    let p = knee_sagittal::standing();
    let model = knee_sagittal::Model::new(p);
    let at = |q: [f64; 3]| {
        let s = State::<3, 3> {
            t: 0.0,
            q: q.into(),
            qd: [0.0; 3].into(),
            u: [0.0; 3].into(),
            ud: [0.0; 3].into(),
            udd: [0.0; 3].into(),
        };
        let mut values = ConstraintValues::zeros(2, 3, 3);
        model.constraints(&s, &mut values).unwrap();
        values.phi[0]
    };
    assert!(at([0.0; 3]).abs() < 1e-17);
    let q: [f64; 3] = [3e-3, -2e-3, 0.9];
    // The plateau line in the femur frame: through o + R p0 with direction R (1, b).
    let (s, c) = q[2].sin_cos();
    let rot = |v: [f64; 2]| [c * v[0] + s * v[1], -s * v[0] + c * v[1]];
    let p0 = rot([p.plateau_x, p.plateau_y]);
    let p0 = [q[0] + p0[0], q[1] + p0[1]];
    let dir = rot([1.0, p.plateau_slope]);
    let len = dir[0].hypot(dir[1]);
    let (ex, ey) = (p.condyle_x - p0[0], p.condyle_y - p0[1]);
    // Signed distance, positive on the side the plateau's normal points to (the femur's).
    let distance = (dir[0] * ey - dir[1] * ex) / len;
    assert!((at(q) - (distance - p.radius)).abs() < 1e-16);
}

/// At every equilibrium along the flexion, the forces on the tibia balance — ligament
/// tensions along their lines, the contact force along the plateau's normal, gravity and the
/// floor — computed here from the geometry, to 1e-9 N.
#[test]
fn sagittal_equilibria_balance() {
    let p = knee_sagittal::standing();
    let mut model = Erased::new(knee_sagittal::Model::new(p));
    let law = LigamentLaw::Published;
    for point in path(&mut model, &[0.0, 30.0, 60.0, 90.0]) {
        let [x, y, th] = [point.state.q[0], point.state.q[1], point.state.q[2]];
        let (s, c) = th.sin_cos();
        let rot = |v: [f64; 2]| [c * v[0] + s * v[1], -s * v[0] + c * v[1]];
        let mut force = [0.0, -p.m * p.g];
        for i in 0..10 {
            let t = rot([p.lig_tx[i], p.lig_ty[i]]);
            let d = [p.lig_fx[i] - x - t[0], p.lig_fy[i] - y - t[1]];
            let length = (d[0] * d[0] + d[1] * d[1] + p.lig_dz[i] * p.lig_dz[i]).sqrt();
            let tension = law.force((length - p.lig_l0[i]) / p.lig_l0[i], p.lig_k[i], p.toe);
            force[0] += tension * d[0] / length;
            force[1] += tension * d[1] / length;
        }
        let squeeze = (y - p.ankle * c) + p.ankle * point.value.cos();
        force[1] += p.stance_load - p.floor_k * squeeze;
        let norm = (1.0 + p.plateau_slope.powi(2)).sqrt();
        let n = rot([-p.plateau_slope / norm, 1.0 / norm]);
        let contact = point.multipliers[0];
        assert!(contact > 0.0, "compressive contact at {}", point.value);
        force[0] -= contact * n[0];
        force[1] -= contact * n[1];
        eprintln!(
            "knee-sagittal at {:.0}°: contact {contact:.3} N, unbalanced {:.1e} N",
            point.value.to_degrees(),
            force[0].abs().max(force[1].abs())
        );
        assert!(
            force[0].abs() < 1e-9 && force[1].abs() < 1e-9,
            "unbalanced {force:?} N at flexion {}",
            point.value
        );
    }
}

/// The same balance in three dimensions: two contact forces along the two plateaus' normals.
#[test]
fn three_dimensional_equilibria_balance() {
    let p = knee_3d::standing();
    let mut model = Erased::new(knee_3d::Model::new(p));
    let law = LigamentLaw::Published;
    for point in path(&mut model, &[0.0, 45.0, 90.0]) {
        let (r, t) = pose(&point.state.q);
        let mut force = Vector3::new(0.0, -p.m * p.g, 0.0);
        for i in 0..10 {
            let femur = Vector3::new(p.lig_fx[i], p.lig_fy[i], p.lig_fz[i]);
            let tibia = t + r * Vector3::new(p.lig_tx[i], p.lig_ty[i], p.lig_tz[i]);
            let d = femur - tibia;
            let tension = law.force((d.norm() - p.lig_l0[i]) / p.lig_l0[i], p.lig_k[i], p.toe);
            force += tension * d / d.norm();
        }
        let ankle_y = (t + r * Vector3::new(0.0, -p.ankle, 0.0)).y;
        force.y += p.stance_load - p.floor_k * (ankle_y + p.ankle * point.value.cos());
        for (k, plane) in [p.medial_plane, p.lateral_plane].into_iter().enumerate() {
            let n = r * Vector3::new(plane[0], plane[1], plane[2]);
            assert!(point.multipliers[k] > 0.0, "contact {k} at {}", point.value);
            force -= point.multipliers[k] * n;
        }
        eprintln!(
            "knee-3d at {:.0}°: contacts {:.3}, {:.3} N, unbalanced {:.1e} N",
            point.value.to_degrees(),
            point.multipliers[0],
            point.multipliers[1],
            force.amax()
        );
        assert!(
            force.amax() < 1e-9,
            "unbalanced {force:?} N at flexion {}",
            point.value
        );
    }
}

/// Seed §5.2 after Moeinzadeh & Engin (1988): "the extension of the knee causes the
/// elongation of the lateral ligaments and the anterior cruciate ligament … but not the
/// posterior cruciate"; in deep flexion the posterior cruciate carries load and the lateral
/// collateral is slack (as in the Lenhart et al. 2015 passive flexion). Both models, standing.
#[test]
fn extension_loads_the_acl_and_collaterals_flexion_the_pcl() {
    let mut sagittal = Erased::new(knee_sagittal::Model::with_preset("standing").unwrap());
    let mut three_d = Erased::new(knee_3d::Model::with_preset("standing").unwrap());
    for model in [
        &mut sagittal as &mut dyn DynModel,
        &mut three_d as &mut dyn DynModel,
    ] {
        let points = path(model, &[0.0, 90.0]);
        let f = |k: usize, b: &str| output(model, &points[k], &format!("{b}_force"));
        let acl = |k| f(k, "acl_am") + f(k, "acl_pl");
        let pcl = |k| f(k, "pcl_al") + f(k, "pcl_pm");
        // Extended: ACL and both collaterals taut, the PCL slack.
        assert!(acl(0) > 10.0, "ACL {}", acl(0));
        assert!(f(0, "lcl") > 10.0 && f(0, "mcl_s") > 10.0);
        assert_eq!(pcl(0), 0.0);
        // Flexed 90°: the PCL carries load, the ACL and the LCL are slack.
        assert!(pcl(1) > 10.0, "PCL {}", pcl(1));
        assert_eq!(acl(1), 0.0);
        assert_eq!(f(1, "lcl"), 0.0);
    }
}

/// Free vibration with the floor's damper removed: the constraints are ideal and fixed, so
/// T + V stays constant; the contact stays on its constraint.
#[test]
fn energy_is_kept_in_free_vibration() {
    let mut p = knee_sagittal::standing();
    p.floor_c = 0.0;
    let compiled = knee_sagittal::Model::new(p);
    let model = Erased::new(compiled);
    let eq = biovib_core::analysis::equilibrium(&model).unwrap();
    let options = Options {
        t_end: 0.3,
        dt_out: 1e-3,
        rtol: 1e-10,
        atol: 1e-14,
        method: Method::Tsit45,
        rk4_step: None,
        max_steps: None,
    };
    // A push along the gliding direction (the projection makes it tangent).
    let still = vec![Signal::parse("zero").unwrap(); 3];
    let run = simulate_dyn(&model, &still, &eq.q, &[0.05, 0.0, 0.0], &options).unwrap();
    let energy = |q: &[f64], v: &[f64]| {
        let (q, v) = ([q[0], q[1], q[2]], [v[0], v[1], v[2]]);
        let u = [0.0; 3];
        compiled.kinetic_energy(&q, &v, &u, &u, 0.0)
            + compiled.potential_energy(&q, &v, &u, &u, 0.0)
    };
    let e0 = energy(&run.q[0], &run.qd[0]);
    let kinetic0 = {
        let u = [0.0; 3];
        let (q, v) = (&run.q[0], &run.qd[0]);
        compiled.kinetic_energy(&[q[0], q[1], q[2]], &[v[0], v[1], v[2]], &u, &u, 0.0)
    };
    assert!(kinetic0 > 1e-3, "the push moves it: T = {kinetic0}");
    let worst = run
        .q
        .iter()
        .zip(&run.qd)
        .map(|(q, v)| (energy(q, v) - e0).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "energy drift {:.1e} of the motion's energy",
        worst / kinetic0
    );
    // Relative to the motion's energy: the integrator's tolerance.
    assert!(
        worst < 1e-7 * kinetic0,
        "energy drift {worst:e} J of {kinetic0:e} J"
    );
    assert!(
        run.constraints.residual_max < 1e-12,
        "{:?}",
        run.constraints
    );
}

/// `simulate` flags the samples where a contact would pull, and says none did when none did.
#[test]
fn simulate_flags_lift_off() {
    let run = |amplitude: &str| {
        biovib()
            .args([
                "simulate",
                "knee-sagittal",
                "--t-end",
                "0.3",
                "--dt-out",
                "0.001",
                "--excitation",
                &format!("floor=sine:amplitude={amplitude},frequency=17"),
                "--format",
                "json",
                "--columns",
                "lambda_0",
            ])
            .output()
            .unwrap()
    };
    let gentle = run("0.001");
    assert!(gentle.status.success());
    assert!(!String::from_utf8_lossy(&gentle.stderr).contains("negative"));
    let v: serde_json::Value = serde_json::from_slice(&gentle.stdout).unwrap();
    assert_eq!(v["statistics"]["lift_off"][0]["samples"], 0);
    assert!(v["statistics"]["multipliers"][0]["min"].as_f64().unwrap() > 0.0);
    let hard = run("0.006");
    assert!(hard.status.success());
    let stderr = String::from_utf8_lossy(&hard.stderr);
    assert!(stderr.contains("lambda_0 is negative"), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&hard.stdout).unwrap();
    let flagged = v["statistics"]["lift_off"][0]["samples"].as_u64().unwrap();
    let negative = v["columns"]["lambda_0"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| l.as_f64().unwrap() < 0.0)
        .count() as u64;
    assert!(flagged > 0);
    assert_eq!(flagged, negative);
}

/// `biovib sweep`: the passive flexion as a table, with the frequencies, and its errors.
#[test]
fn sweep_command() {
    let out = biovib()
        .args([
            "sweep", "knee-3d", "--param", "posture", "--from", "0", "--to", "1.5", "--points",
            "4", "--format", "json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let flexion = v["columns"]["flexion"].as_array().unwrap();
    assert_eq!(flexion.len(), 4);
    assert!(
        (flexion[3].as_f64().unwrap() - 1.5).abs() < 1e-12,
        "the last value is --to"
    );
    for name in ["lambda_0", "lambda_1", "pcl_al_force", "f1_hz", "f3_hz"] {
        assert_eq!(v["columns"][name].as_array().unwrap().len(), 4, "{name}");
    }
    assert_eq!(v["units"]["posture"], "rad");
    assert_eq!(v["units"]["lcl_force"], "N");
    // Flexed past the condyles' reach the contacts would pull: flagged, not hidden.
    let deep = biovib()
        .args([
            "sweep", "knee-3d", "--param", "posture", "--from", "0", "--to", "3.1", "--points", "3",
        ])
        .output()
        .unwrap();
    assert!(deep.status.success());
    let stderr = String::from_utf8_lossy(&deep.stderr);
    assert!(stderr.contains("lambda_0 is negative"), "{stderr}");
    assert!(!stderr.contains("posture = 0 "), "{stderr}");
    let bad = biovib()
        .args([
            "sweep", "knee-3d", "--param", "nope", "--from", "0", "--to", "1",
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(stderr.contains("unknown parameter 'nope'"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1);
}

/// A drawer test at 25° of flexion, standing: a 400 N anterior force on the tuberosity first
/// unloads the PCL (which the stance load has tensed), then the ACL takes it up, and the tibia
/// translates anteriorly. (Lenhart et al.'s strand model translates 6–7 mm per 100 N there
/// without the stance load; the lumped bundles here are compared, not fitted: measured
/// 6.6 mm sagittal and 9.0 mm in 3-D for the 400 N, i.e. three to four times stiffer.)
#[test]
fn the_acl_resists_an_anterior_drawer() {
    for id in ["knee-sagittal", "knee-3d"] {
        let info = models::catalog().find(id).unwrap().clone();
        let mut model = info.build("standing").unwrap();
        let mut p = model.parameter_values();
        let i = model
            .parameters()
            .iter()
            .position(|n| *n == "posture")
            .unwrap();
        p[i] = 25f64.to_radians();
        model.set_parameter_values(&p).unwrap();
        let model = model.as_ref();
        let names = model.outputs();
        let at = |load: f64| {
            let mut guess = biovib_core::analysis::DynState::at_rest(&model.rest_guess(), 3);
            guess.u[2] = load;
            let s = biovib_core::analysis::static_equilibrium(model, &guess).unwrap();
            let mut out = biovib_core::OutputValues::zeros(names.len());
            model
                .output_values(&s, &vec![0.0; model.dof()], &mut out)
                .unwrap();
            let get = |n: &str| out.y[names.iter().position(|o| *o == n).unwrap()];
            let forces: Vec<String> = BUNDLES
                .iter()
                .map(|b| format!("{b} {:.0}", get(&format!("{b}_force"))))
                .collect();
            eprintln!("{id} at {load} N: {}", forces.join(", "));
            (get("drawer"), get("acl_am_force") + get("acl_pl_force"))
        };
        let (x0, acl0) = at(0.0);
        let (x1, acl1) = at(400.0);
        eprintln!(
            "{id}: drawer {:.2} mm for 400 N, ACL {acl0:.1} N → {acl1:.1} N",
            1e3 * (x1 - x0)
        );
        assert!(x1 - x0 > 1e-4, "{id}: the tibia moves anteriorly");
        assert!(acl1 - acl0 > 100.0, "{id}: the ACL takes up the load");
        assert_eq!(acl0, 0.0, "{id}: slack at 25° under the stance load alone");
    }
}
