//! Seed §5.2: the sagittal tibio-femoral knee — femur fixed, tibia a planar rigid body in
//! contact with the femoral condyle and held by ligaments (id `knee-sagittal`).
//!
//! The model, its parameters and presets are documented on the module [`knee_sagittal`].

use biovib_macros::lagrangian;

/// Sagittal knee: the tibia on the femoral condyle, held by ten ligament bundles.
///
/// Seed §5.2 (id `knee-sagittal`): the 2-D models of Moeinzadeh & Engin and of Abdel-Rahman &
/// Hefzy are "two rigid bodies, the fixed femur and the mobile tibia connected by ligaments and
/// having a single point of contact". Here the femur is fixed; the tibia with the foot is a
/// rigid body moving in the sagittal plane; the posterior femoral condyle is a circle of radius
/// `radius` that rolls and slides on the tibial plateau, a straight line of slope
/// `plateau_slope` — the **contact constraint** (the condyle's centre stays one radius above the
/// plateau). The contact leaves two freedoms, flexion and anterior–posterior gliding; the
/// flexion is **prescribed** (a second constraint, `theta = posture + u.flexion`, as in
/// passive-flexion experiments), so one freedom remains: the tibia's gliding under the
/// condyle, with the vertical and the rotation it implies.
///
/// **Multipliers.** `lambda_0` is the contact force, N, along the plateau's normal: positive
/// when the condyle presses on the plateau, **negative when the contact would pull** (the
/// condyle would lift off; `simulate` flags it). `lambda_1` is the moment, N·m, that holds the
/// prescribed flexion (muscles), positive extending.
///
/// **Coordinates.** `x`, `y`: the tibia frame's origin in the femur frame, m (x anterior,
/// y superior); `theta`: flexion, rad, positive flexing (the tibia turns its distal end
/// posteriorly). A point `p` of the tibia is at `(x, y) + R(θ) p`, `R = [[cos θ, sin θ],
/// [−sin θ, cos θ]]`. At the reference pose (all zero) the frames coincide. **Inputs:** `floor`
/// — the floor's vertical displacement, m, acting on the ankle through a foot–floor
/// spring-damper; `flexion` — a prescribed change of flexion, rad; `load` — an anterior force
/// on the tibial tuberosity, N (a drawer test, or a pulse).
///
/// **Energies.** T: the shank-and-foot segment (mass `m`, centre `centre` below the knee on the
/// tibia's axis, inertia `inertia`). V: gravity; the ligament bundles (the published
/// Wismans/Blankevoort law, or the seed's printed form with `law = 1`, see
/// `biovib_core::analysis::LigamentLaw`; each bundle's length in 3-D with its constant
/// out-of-plane offset `lig_dz`); the foot–floor spring with the share of body weight the
/// foot carries (`stance_load`, a constant upward force at the ankle); the quadriceps' pull
/// `quadriceps` along the patellar tendon towards the patella's apex `patella_x`,
/// `patella_y` (fixed on the femur here); the load at the tuberosity. D: the foot–floor damper.
///
/// **Outputs.** Every bundle's strain and tension (`acl_am_strain`, `acl_am_force`, …);
/// `contact_ap`, the contact point on the plateau from its reference point, m (anterior
/// positive); `ankle_y`, the ankle's height, m; `drawer`, the tuberosity's anterior
/// position, m (its change is the clinical drawer).
///
/// **Sources.** Ligament bundles, plateau and tuberosity: the Lenhart et al. (2015) knee,
/// lumped and fitted as `crate::knee_data` documents (**derived here**; the seed prints no
/// insertion points or stiffnesses). Sagittal plateau: the mean of the medial and lateral
/// compartments' fitted sagittal slopes (0.132 and 0.029, i.e. 4.6°) through the mean of their
/// centroids (**derived here**). Condyle radius 20 mm: the mean of the seed's Table 4 K6, K7.
/// Segment: Winter (2009) Table 4.1 for a 75 kg, 1.75 m adult. Toe strain ε1 = 0.03: seed
/// §5.2. **Assumed, without a source:** the foot–floor stiffness 2·10⁵ N/m and damping
/// 500 N·s/m (of the order of a shod foot; vary them), the stance load (half the body weight,
/// two-legged stance), the patella's apex one mean tendon length above the tuberosity.
#[lagrangian]
pub mod knee_sagittal {
    /// Number of ligament bundles.
    pub const B: usize = 10;

    /// Parameters of the sagittal knee (SI units).
    pub struct Params {
        /// Mass of shank and foot, kg.
        pub m: f64,
        /// Moment of inertia of shank and foot about their centre of mass, kg·m².
        pub inertia: f64,
        /// Centre of mass below the tibia frame's origin, along the tibia's axis, m.
        pub centre: f64,
        /// Ankle (where the floor acts) below the tibia frame's origin, m.
        pub ankle: f64,
        /// Gravitational acceleration, m/s².
        pub g: f64,
        /// Radius of the femoral condyle's sagittal profile, m.
        pub radius: f64,
        /// Condyle centre, femur frame, anterior, m.
        pub condyle_x: f64,
        /// Condyle centre, femur frame, superior, m.
        pub condyle_y: f64,
        /// A point of the plateau line, tibia frame, anterior, m.
        pub plateau_x: f64,
        /// A point of the plateau line, tibia frame, superior, m.
        pub plateau_y: f64,
        /// Slope dy/dx of the plateau line (positive: tilted posteriorly-inferiorly), 1.
        pub plateau_slope: f64,
        /// Femoral insertions, anterior, m.
        pub lig_fx: [f64; B],
        /// Femoral insertions, superior, m.
        pub lig_fy: [f64; B],
        /// Tibial insertions, tibia frame, anterior, m.
        pub lig_tx: [f64; B],
        /// Tibial insertions, tibia frame, superior, m.
        pub lig_ty: [f64; B],
        /// Out-of-plane offset of each bundle (tibial minus femoral insertion), m.
        pub lig_dz: [f64; B],
        /// Linear stiffness of each bundle (force per unit strain), N.
        pub lig_k: [f64; B],
        /// Slack length of each bundle, m.
        pub lig_l0: [f64; B],
        /// Toe-region strain ε1 (the law is quadratic to 2ε1), 1.
        pub toe: f64,
        /// The law: 0 the published (linear beyond the toe), 1 the seed's printed form, 1.
        pub law: f64,
        /// Foot–floor stiffness, N/m.
        pub floor_k: f64,
        /// Foot–floor damping, N·s/m.
        pub floor_c: f64,
        /// Upward force of the floor on the foot at rest (body weight carried), N.
        pub stance_load: f64,
        /// Tension of the patellar tendon (quadriceps), N.
        pub quadriceps: f64,
        /// Tibial tuberosity, tibia frame, anterior, m.
        pub tuberosity_x: f64,
        /// Tibial tuberosity, tibia frame, superior, m.
        pub tuberosity_y: f64,
        /// Apex of the patella (the tendon's upper end), femur frame, anterior, m.
        pub patella_x: f64,
        /// Apex of the patella, femur frame, superior, m.
        pub patella_y: f64,
        /// The posture: the flexion prescribed when `u.flexion` is zero, rad.
        pub posture: f64,
    }

    /// Generalised coordinates: the tibia's pose in the femur frame.
    pub struct Coords {
        /// Tibia origin, anterior, m.
        pub x: f64,
        /// Tibia origin, superior, m.
        pub y: f64,
        /// Flexion, rad.
        pub theta: f64,
    }

    /// Prescribed inputs.
    pub struct Inputs {
        /// Vertical displacement of the floor, m.
        pub floor: f64,
        /// Change of the prescribed flexion, rad.
        pub flexion: f64,
        /// Anterior force on the tibial tuberosity, N.
        pub load: f64,
    }

    /// What the model reports: bundle strains (1) and tensions (N), the contact point and
    /// points of the tibia (m).
    pub struct Outputs {
        /// Strain of the anteromedial ACL, 1.
        pub acl_am_strain: f64,
        /// Strain of the posterolateral ACL, 1.
        pub acl_pl_strain: f64,
        /// Strain of the anterolateral PCL, 1.
        pub pcl_al_strain: f64,
        /// Strain of the posteromedial PCL, 1.
        pub pcl_pm_strain: f64,
        /// Strain of the superficial MCL, 1.
        pub mcl_s_strain: f64,
        /// Strain of the deep MCL, 1.
        pub mcl_d_strain: f64,
        /// Strain of the posterior MCL (posterior oblique), 1.
        pub mcl_p_strain: f64,
        /// Strain of the LCL, 1.
        pub lcl_strain: f64,
        /// Strain of the popliteofibular ligament, 1.
        pub pfl_strain: f64,
        /// Strain of the posterior capsule, 1.
        pub capsule_strain: f64,
        /// Tension of the anteromedial ACL, N.
        pub acl_am_force: f64,
        /// Tension of the posterolateral ACL, N.
        pub acl_pl_force: f64,
        /// Tension of the anterolateral PCL, N.
        pub pcl_al_force: f64,
        /// Tension of the posteromedial PCL, N.
        pub pcl_pm_force: f64,
        /// Tension of the superficial MCL, N.
        pub mcl_s_force: f64,
        /// Tension of the deep MCL, N.
        pub mcl_d_force: f64,
        /// Tension of the posterior MCL, N.
        pub mcl_p_force: f64,
        /// Tension of the LCL, N.
        pub lcl_force: f64,
        /// Tension of the popliteofibular ligament, N.
        pub pfl_force: f64,
        /// Tension of the posterior capsule, N.
        pub capsule_force: f64,
        /// Contact point on the plateau from the plateau's reference point, anterior, m.
        pub contact_ap: f64,
        /// Height of the ankle in the femur frame, m.
        pub ankle_y: f64,
        /// Anterior position of the tuberosity in the femur frame, m.
        pub drawer: f64,
    }

    /// Kinetic energy of shank and foot, J.
    pub fn kinetic(p: &Params, q: &Coords, v: &Coords) -> f64 {
        let (s, c) = q.theta.sin_cos();
        let vx = v.x - p.centre * c * v.theta;
        let vy = v.y + p.centre * s * v.theta;
        0.5 * p.m * (vx * vx + vy * vy) + 0.5 * p.inertia * v.theta.powi(2)
    }

    /// Potential energy, J: gravity, ligaments, the foot–floor spring with the stance load,
    /// the quadriceps and the tuberosity load.
    pub fn potential(p: &Params, q: &Coords, u: &Inputs) -> f64 {
        let (s, c) = q.theta.sin_cos();
        let gravity = p.m * p.g * (q.y - p.centre * c);
        let mut ligaments = 0.0;
        for i in 0..B {
            let dx = p.lig_fx[i] - (q.x + c * p.lig_tx[i] + s * p.lig_ty[i]);
            let dy = p.lig_fy[i] - (q.y - s * p.lig_tx[i] + c * p.lig_ty[i]);
            let length = (dx * dx + dy * dy + p.lig_dz[i] * p.lig_dz[i]).sqrt();
            let strain = (length - p.lig_l0[i]) / p.lig_l0[i];
            let k1 = p.lig_k[i] / (4.0 * p.toe);
            let toe_end = k1 * (2.0 * p.toe).powi(3) / 3.0;
            let linear = toe_end + 0.5 * p.lig_k[i] * ((strain - p.toe).powi(2) - p.toe.powi(2));
            let literal = toe_end + 4.0 * k1 * ((strain - p.toe).powi(3) - p.toe.powi(3)) / 3.0;
            let beyond = if p.law > 0.5 { literal } else { linear };
            let per_length = if strain <= 0.0 {
                0.0
            } else if strain <= 2.0 * p.toe {
                k1 * strain.powi(3) / 3.0
            } else {
                beyond
            };
            ligaments += p.lig_l0[i] * per_length;
        }
        let ankle_y = q.y - p.ankle * c;
        let ankle_rest = -p.ankle * p.posture.cos();
        let squeeze = ankle_y - ankle_rest - u.floor;
        let floor = 0.5 * p.floor_k * squeeze * squeeze - p.stance_load * ankle_y;
        let tx = q.x + c * p.tuberosity_x + s * p.tuberosity_y;
        let ty = q.y - s * p.tuberosity_x + c * p.tuberosity_y;
        let tendon = ((p.patella_x - tx).powi(2) + (p.patella_y - ty).powi(2)).sqrt();
        gravity + ligaments + floor + p.quadriceps * tendon - u.load * tx
    }

    /// Rayleigh dissipation, W: the foot–floor damper.
    pub fn dissipation(p: &Params, q: &Coords, v: &Coords, du: &Inputs) -> f64 {
        let ankle_vy = v.y + p.ankle * q.theta.sin() * v.theta;
        0.5 * p.floor_c * (ankle_vy - du.floor).powi(2)
    }

    /// The condyle on the plateau (m) and the prescribed flexion (rad).
    pub fn constraints(p: &Params, q: &Coords, u: &Inputs) -> [f64; 2] {
        let (s, c) = q.theta.sin_cos();
        let (ex, ey) = (p.condyle_x - q.x, p.condyle_y - q.y);
        // The condyle's centre in the tibia frame: Rᵀ (C − origin).
        let cx = c * ex - s * ey;
        let cy = s * ex + c * ey;
        let norm = (1.0 + p.plateau_slope * p.plateau_slope).sqrt();
        let height = (-p.plateau_slope * (cx - p.plateau_x) + (cy - p.plateau_y)) / norm;
        [height - p.radius, q.theta - p.posture - u.flexion]
    }

    /// Ligament strains and tensions, the contact point and points of the tibia.
    pub fn outputs(p: &Params, q: &Coords) -> Outputs {
        let (s, c) = q.theta.sin_cos();
        let mut strain = [0.0; B];
        let mut force = [0.0; B];
        for i in 0..B {
            let dx = p.lig_fx[i] - (q.x + c * p.lig_tx[i] + s * p.lig_ty[i]);
            let dy = p.lig_fy[i] - (q.y - s * p.lig_tx[i] + c * p.lig_ty[i]);
            let length = (dx * dx + dy * dy + p.lig_dz[i] * p.lig_dz[i]).sqrt();
            let e = (length - p.lig_l0[i]) / p.lig_l0[i];
            let k1 = p.lig_k[i] / (4.0 * p.toe);
            let beyond = if p.law > 0.5 {
                4.0 * k1 * (e - p.toe).powi(2)
            } else {
                p.lig_k[i] * (e - p.toe)
            };
            strain[i] = e;
            force[i] = if e <= 0.0 {
                0.0
            } else if e <= 2.0 * p.toe {
                k1 * e * e
            } else {
                beyond
            };
        }
        let (ex, ey) = (p.condyle_x - q.x, p.condyle_y - q.y);
        let cx = c * ex - s * ey;
        let cy = s * ex + c * ey;
        let norm = (1.0 + p.plateau_slope * p.plateau_slope).sqrt();
        Outputs {
            acl_am_strain: strain[0],
            acl_pl_strain: strain[1],
            pcl_al_strain: strain[2],
            pcl_pm_strain: strain[3],
            mcl_s_strain: strain[4],
            mcl_d_strain: strain[5],
            mcl_p_strain: strain[6],
            lcl_strain: strain[7],
            pfl_strain: strain[8],
            capsule_strain: strain[9],
            acl_am_force: force[0],
            acl_pl_force: force[1],
            pcl_al_force: force[2],
            pcl_pm_force: force[3],
            mcl_s_force: force[4],
            mcl_d_force: force[5],
            mcl_p_force: force[6],
            lcl_force: force[7],
            pfl_force: force[8],
            capsule_force: force[9],
            contact_ap: ((cx - p.plateau_x) + p.plateau_slope * (cy - p.plateau_y)) / norm,
            ankle_y: q.y - p.ankle * c,
            drawer: q.x + c * p.tuberosity_x + s * p.tuberosity_y,
        }
    }

    /// The `standing` preset: the extended knee of a 75 kg, 1.75 m adult standing on both
    /// feet (half the body weight through this foot), quadriceps relaxed, the published law.
    ///
    /// Ligament bundles from the Lenhart et al. (2015) knee (*Annals of Biomedical
    /// Engineering* 43, 2675–2685; public as `lenhart2015.osim` in `opensim-jam-org/
    /// jam-resources`, `models/knee_healthy/lenhart2015/`, commit 73306a0f, with the strands'
    /// reference strains in `SIMM/JKRLfbkid.msl`), **lumped here**: each ligament's 4–8
    /// strands become one bundle between the centroids of their insertions (femur frame
    /// `femur_distal_r`, tibia frame `tibia_proximal_r`, mm), with the sum of their
    /// stiffnesses (N per unit strain) and a slack length that gives the mean of their
    /// reference strains at the reference pose, `L0 = |d| / (1 + ε_r)`. A lumped bundle
    /// engages at its mean strain, not strand by strand; the MCLs and the capsule, which wrap
    /// around bone in the source, are straight here.
    #[preset]
    pub fn standing() -> Params {
        // acl_am, acl_pl, pcl_al, pcl_pm, mcl_s, mcl_d, mcl_p, lcl, pfl, capsule.
        let femur_x = [0.0, -2.3, 4.5, 4.0, 2.1, 1.0, -6.4, -1.2, 1.4, -9.7];
        let femur_y = [2.2, -2.3, -3.2, -7.1, 12.2, 1.7, -8.2, 4.7, -4.5, 16.7];
        let femur_z = [4.0, 6.6, -7.6, -9.6, -40.1, -38.2, -34.8, 36.0, 34.9, 0.1];
        let tibia_x = [
            15.7, 12.2, -12.3, -15.0, 10.1, 2.5, -15.1, -12.9, -22.4, -18.3,
        ];
        let tibia_y = [
            -21.1, -21.4, -29.2, -31.9, -64.9, -32.3, -36.1, -50.7, -40.4, -34.4,
        ];
        let tibia_z = [-2.8, 2.6, 1.5, -4.6, -16.9, -31.4, -25.8, 45.1, 37.0, 2.0];
        let stiffness = [
            4920.0, 4920.0, 4500.0, 1500.0, 3000.0, 2500.0, 2500.0, 2400.0, 2200.0, 4000.0,
        ];
        let reference_strain = [
            -0.11, -0.03, -0.02, -0.09, 0.05, 0.02, 0.03, 0.06, -0.08, 0.04,
        ];
        let mut lig_fx = [0.0_f64; B];
        let mut lig_fy = [0.0_f64; B];
        let mut lig_tx = [0.0_f64; B];
        let mut lig_ty = [0.0_f64; B];
        let mut lig_dz = [0.0_f64; B];
        let mut lig_l0 = [0.0_f64; B];
        for i in 0..B {
            lig_fx[i] = 1e-3 * femur_x[i];
            lig_fy[i] = 1e-3 * femur_y[i];
            lig_tx[i] = 1e-3 * tibia_x[i];
            lig_ty[i] = 1e-3 * tibia_y[i];
            lig_dz[i] = 1e-3 * (tibia_z[i] - femur_z[i]);
            let d = (lig_fx[i] - lig_tx[i]).powi(2) + (lig_fy[i] - lig_ty[i]).powi(2);
            lig_l0[i] = (d + lig_dz[i].powi(2)).sqrt() / (1.0 + reference_strain[i]);
        }
        // Shank and foot: Winter (2009) Table 4.1, "foot and leg" of a 75 kg, 1.75 m adult.
        let (body_mass, stature, g) = (75.0, 1.75, 9.81);
        let leg: f64 = 0.246 * stature;
        let m = 0.061 * body_mass;
        // Sagittal plateau: the mean of the medial and lateral compartments' centroids
        // ((2.6, −22.8) and (1.6, −20.8) mm) and sagittal slopes (0.132 and 0.029), from a
        // least-squares fit to the source's tibial cartilage mesh (derived here).
        let plateau_x = 0.5e-3 * (2.6 + 1.6);
        let plateau_y = 0.5e-3 * (-22.8 - 20.8);
        let slope: f64 = 0.5 * (0.132 + 0.029);
        // Condyle: the mean of the seed's Table 4 radii K6, K7 (19.2, 20.8 mm), touching the
        // plateau at its reference point in the reference pose.
        let radius = 0.5e-3 * (19.2 + 20.8);
        let norm = (1.0 + slope * slope).sqrt();
        // Tuberosity: the centroid of the source's six patellar-tendon insertions, mm; the
        // patella's apex one mean tendon slack length (46 mm) above it (assumed).
        let (tub_x, tub_y) = (34.9e-3, -48.2e-3);
        Params {
            m,
            inertia: m * (0.416 * leg).powi(2),
            centre: 0.606 * leg,
            ankle: leg,
            g,
            radius,
            condyle_x: plateau_x - radius * slope / norm,
            condyle_y: plateau_y + radius / norm,
            plateau_x,
            plateau_y,
            plateau_slope: slope,
            lig_fx,
            lig_fy,
            lig_tx,
            lig_ty,
            lig_dz,
            lig_k: stiffness,
            lig_l0,
            toe: 0.03,
            law: 0.0,
            floor_k: 2.0e5,
            floor_c: 500.0,
            stance_load: 0.5 * body_mass * g,
            quadriceps: 0.0,
            tuberosity_x: tub_x,
            tuberosity_y: tub_y,
            patella_x: tub_x,
            patella_y: tub_y + 46.0e-3,
            posture: 0.0,
        }
    }

    /// The `seed_law` preset: `standing` with the seed's printed ligament law.
    #[preset]
    pub fn seed_law() -> Params {
        Params {
            law: 1.0,
            ..standing()
        }
    }

    /// The posture at the prescribed flexion, on the contact: the tibia turned by `posture`
    /// about the condyle's centre (rolling without gliding starts there).
    pub fn rest(p: &Params) -> Coords {
        let (s, c) = p.posture.sin_cos();
        // origin = C − R(θ) C_t0, with C_t0 = C (the frames coincide at the reference pose).
        Coords {
            x: p.condyle_x - (c * p.condyle_x + s * p.condyle_y),
            y: p.condyle_y - (-s * p.condyle_x + c * p.condyle_y),
            theta: p.posture,
        }
    }
}

pub use knee_sagittal::*;
