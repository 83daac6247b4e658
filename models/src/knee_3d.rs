//! Seed §5.2: the three-dimensional tibio-femoral knee of Hefzy & Abdel-Rahman — the tibia a
//! rigid body with six coordinates in the Grood & Suntay system, two spherical condyles on two
//! plateaus (id `knee-3d`).
//!
//! The model, its parameters and presets are documented on the module [`knee_3d`].

use biovib_macros::lagrangian;

/// Three-dimensional knee: two spherical condyles on two plane plateaus, ten ligament bundles.
///
/// Seed §5.2 (id `knee-3d`): "Hefzy and Abdel-Rahman (2000) describe a 3D version that adopts
/// the same coordinate system introduced by Grood and Suntay (1983)"; the femoral articular
/// surfaces are spheres and the tibial plateaus planes. Here the femur is fixed and the tibia
/// with the foot is a rigid body with six coordinates; each condyle — a sphere fixed on the
/// femur — touches its plateau — a plane fixed on the tibia — which is one **contact
/// constraint** each (the sphere's centre stays one radius above the plane). With the flexion
/// **prescribed** (a third constraint), three freedoms remain: anterior–posterior and
/// medio-lateral gliding, tibial rotation and ab/adduction as the contacts couple them.
///
/// **Coordinates** (the Grood & Suntay joint system as Lenhart et al.'s OpenSim knee
/// implements it): `tx`, `ty`, `tz` the tibia frame's origin in the femur frame, m (x anterior,
/// y superior, z lateral for this right knee); `flexion` (positive flexing, about the femur's
/// medio-lateral axis z), `adduction` (about the floating axis, x after the flexion), `rotation`
/// (internal–external, about the tibia's long axis y), rad — a body-fixed z–x–y sequence,
/// `R = Rz(−flexion) Rx(adduction) Ry(rotation)`; a tibia point p is at `t + R p`. At the
/// reference pose (all zero, full extension) the frames coincide.
///
/// **Multipliers.** `lambda_0`, `lambda_1`: the medial and lateral contact forces, N, along the
/// plateaus' normals — positive pressing, **negative when a condyle would lift off**
/// (`simulate` flags it); `lambda_2` the moment holding the prescribed flexion, N·m.
///
/// **Inputs** as `knee-sagittal`: `floor` (the floor's vertical displacement under the foot,
/// m), `flexion` (a change of the prescribed flexion, rad), `load` (an anterior force on the
/// tibial tuberosity, N). **Energies** as `knee-sagittal`, in three dimensions: the segment's
/// translational and rotational kinetic energy (principal inertias `inertia` transverse and
/// `inertia_long` about the long axis), gravity, the ligament bundles with the published or
/// the seed's printed law (`law`), the foot–floor spring with the stance load, the quadriceps
/// and the load; D the foot–floor damper.
///
/// **Outputs.** Every bundle's strain and tension; the contact points on the plateaus in the
/// tibia frame (`medial_contact_x`, `medial_contact_z`, `lateral_contact_x`,
/// `lateral_contact_z`, m); `ankle_y` (m) and `drawer`, the tuberosity's anterior position
/// (m).
///
/// **Sources.** Bundles, plateaus and tuberosity: the Lenhart et al. (2015) knee (see the
/// `standing` preset), **derived here**; plateaus: least-squares planes `y = a + b x + c z`
/// fitted to the upward-facing facets of its tibial cartilage mesh per compartment (medial
/// a, b, c = −19.5 mm, 0.132, 0.219; lateral −16.4 mm, 0.029, −0.216; rms 1.0 and 1.2 mm;
/// **derived here**). Condyle radii: seed Table 4 (lateral K6 = 19.2 mm, medial K7 = 20.8 mm),
/// each sphere placed tangent to its plane above the compartment's centroid in the reference
/// pose (**derived here**). The seed's own sphere and plane parameters (lateral r, h, k, l = 21,
/// 23.75, 18, 12 mm; medial 20, 2.3, 16, 11.5 mm; planes m, c = 0.358, 213 mm and −0.341,
/// 212.9 mm) are not used for the preset: their condyle centres are 21.5 mm apart where the
/// same seed's Table 4 gives K8 = 45.9 ± 3.4 mm, and their frames are not given, so they cannot
/// be placed against any ligament data; they test the contact geometry. Segment: Winter (2009)
/// Table 4.1 (transverse) and de Leva (1996) Table 4 for the long axis (male shank,
/// r = 0.103 of 434 mm, **assumed** for shank and foot together). **Assumed, without a source:**
/// the foot–floor spring and damper, the stance load, the patella's apex, as in `knee-sagittal`.
#[lagrangian]
pub mod knee_3d {
    /// Number of ligament bundles.
    pub const B: usize = 10;

    /// Parameters of the three-dimensional knee (SI units).
    pub struct Params {
        /// Mass of shank and foot, kg.
        pub m: f64,
        /// Moment of inertia about transverse axes through the centre of mass, kg·m².
        pub inertia: f64,
        /// Moment of inertia about the long axis, kg·m².
        pub inertia_long: f64,
        /// Centre of mass below the tibia frame's origin, along the tibia's axis, m.
        pub centre: f64,
        /// Ankle (where the floor acts) below the tibia frame's origin, m.
        pub ankle: f64,
        /// Gravitational acceleration, m/s².
        pub g: f64,
        /// Medial condyle: the sphere's centre, femur frame (x, y, z), m.
        pub medial_centre: [f64; 3],
        /// Medial condyle: the sphere's radius, m.
        pub medial_radius: f64,
        /// Medial plateau, tibia frame: unit normal (x, y, z, upward) and offset d (n·p = d on
        /// the plane), m.
        pub medial_plane: [f64; 4],
        /// Lateral condyle: the sphere's centre, femur frame, m.
        pub lateral_centre: [f64; 3],
        /// Lateral condyle: the sphere's radius, m.
        pub lateral_radius: f64,
        /// Lateral plateau, tibia frame: unit normal and offset, m.
        pub lateral_plane: [f64; 4],
        /// Femoral insertions, anterior, m.
        pub lig_fx: [f64; B],
        /// Femoral insertions, superior, m.
        pub lig_fy: [f64; B],
        /// Femoral insertions, lateral, m.
        pub lig_fz: [f64; B],
        /// Tibial insertions, tibia frame, anterior, m.
        pub lig_tx: [f64; B],
        /// Tibial insertions, tibia frame, superior, m.
        pub lig_ty: [f64; B],
        /// Tibial insertions, tibia frame, lateral, m.
        pub lig_tz: [f64; B],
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
        /// Tibial tuberosity, tibia frame (x, y, z), m.
        pub tuberosity: [f64; 3],
        /// Apex of the patella (the tendon's upper end), femur frame (x, y, z), m.
        pub patella: [f64; 3],
        /// The posture: the flexion prescribed when `u.flexion` is zero, rad.
        pub posture: f64,
    }

    /// Generalised coordinates: the tibia's pose in the femur frame (Grood & Suntay).
    pub struct Coords {
        /// Tibia origin, anterior, m.
        pub tx: f64,
        /// Tibia origin, superior, m.
        pub ty: f64,
        /// Tibia origin, lateral, m.
        pub tz: f64,
        /// Flexion, rad.
        pub flexion: f64,
        /// Adduction (varus), rad.
        pub adduction: f64,
        /// Internal rotation of the tibia, rad.
        pub rotation: f64,
    }

    /// Prescribed inputs.
    pub struct Inputs {
        /// Vertical displacement of the floor, m.
        pub floor: f64,
        /// Change of the prescribed flexion, rad.
        pub bend: f64,
        /// Anterior force on the tibial tuberosity, N.
        pub load: f64,
    }

    /// What the model reports: bundle strains (1) and tensions (N), contact points and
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
        /// Medial contact point on its plateau, tibia frame, anterior, m.
        pub medial_contact_x: f64,
        /// Medial contact point on its plateau, tibia frame, lateral, m.
        pub medial_contact_z: f64,
        /// Lateral contact point on its plateau, tibia frame, anterior, m.
        pub lateral_contact_x: f64,
        /// Lateral contact point on its plateau, tibia frame, lateral, m.
        pub lateral_contact_z: f64,
        /// Height of the ankle in the femur frame, m.
        pub ankle_y: f64,
        /// Anterior position of the tuberosity in the femur frame, m.
        pub drawer: f64,
    }

    /// Kinetic energy of shank and foot, J.
    pub fn kinetic(p: &Params, q: &Coords, v: &Coords) -> f64 {
        let (sf, cf) = q.flexion.sin_cos();
        let (sa, ca) = q.adduction.sin_cos();
        let (sr, cr) = q.rotation.sin_cos();
        // The centre of mass −centre ŷ of the tibia is at t − centre (sf ca, cf ca, sa).
        let vx = v.tx - p.centre * (cf * ca * v.flexion - sf * sa * v.adduction);
        let vy = v.ty + p.centre * (sf * ca * v.flexion + cf * sa * v.adduction);
        let vz = v.tz - p.centre * ca * v.adduction;
        // Angular velocity in the tibia frame for the z–x–y sequence.
        let wx = cr * v.adduction + sr * ca * v.flexion;
        let wy = v.rotation - sa * v.flexion;
        let wz = sr * v.adduction - cr * ca * v.flexion;
        0.5 * p.m * (vx * vx + vy * vy + vz * vz)
            + 0.5 * p.inertia * (wx * wx + wz * wz)
            + 0.5 * p.inertia_long * wy * wy
    }

    /// Potential energy, J: gravity, ligaments, the foot–floor spring with the stance load,
    /// the quadriceps and the tuberosity load.
    pub fn potential(p: &Params, q: &Coords, u: &Inputs) -> f64 {
        let (sf, cf) = q.flexion.sin_cos();
        let (sa, ca) = q.adduction.sin_cos();
        let (sr, cr) = q.rotation.sin_cos();
        // R = Rz(−flexion) Rx(adduction) Ry(rotation), row by row.
        let r = [
            cf * cr + sf * sa * sr,
            sf * ca,
            cf * sr - sf * sa * cr,
            -sf * cr + cf * sa * sr,
            cf * ca,
            -sf * sr - cf * sa * cr,
            -ca * sr,
            sa,
            ca * cr,
        ];
        let t = [q.tx, q.ty, q.tz];
        let gravity = p.m * p.g * (q.ty - p.centre * cf * ca);
        let mut ligaments = 0.0;
        for i in 0..B {
            let pt = [p.lig_tx[i], p.lig_ty[i], p.lig_tz[i]];
            let dx = p.lig_fx[i] - (t[0] + r[0] * pt[0] + r[1] * pt[1] + r[2] * pt[2]);
            let dy = p.lig_fy[i] - (t[1] + r[3] * pt[0] + r[4] * pt[1] + r[5] * pt[2]);
            let dz = p.lig_fz[i] - (t[2] + r[6] * pt[0] + r[7] * pt[1] + r[8] * pt[2]);
            let length = (dx * dx + dy * dy + dz * dz).sqrt();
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
        let ankle_y = q.ty - p.ankle * cf * ca;
        let squeeze = ankle_y + p.ankle * p.posture.cos() - u.floor;
        let floor = 0.5 * p.floor_k * squeeze * squeeze - p.stance_load * ankle_y;
        let b = p.tuberosity;
        let mut tendon2 = 0.0;
        for i in 0..3 {
            let xi = t[i] + r[3 * i] * b[0] + r[3 * i + 1] * b[1] + r[3 * i + 2] * b[2];
            tendon2 += (p.patella[i] - xi).powi(2);
        }
        let drawer = t[0] + r[0] * b[0] + r[1] * b[1] + r[2] * b[2];
        gravity + ligaments + floor + p.quadriceps * tendon2.sqrt() - u.load * drawer
    }

    /// Rayleigh dissipation, W: the foot–floor damper.
    pub fn dissipation(p: &Params, q: &Coords, v: &Coords, du: &Inputs) -> f64 {
        let (sf, cf) = q.flexion.sin_cos();
        let (sa, ca) = q.adduction.sin_cos();
        let ankle_vy = v.ty + p.ankle * (sf * ca * v.flexion + cf * sa * v.adduction);
        0.5 * p.floor_c * (ankle_vy - du.floor).powi(2)
    }

    /// The medial and the lateral condyle on their plateaus (m), the prescribed flexion (rad).
    pub fn constraints(p: &Params, q: &Coords, u: &Inputs) -> [f64; 3] {
        let (sf, cf) = q.flexion.sin_cos();
        let (sa, ca) = q.adduction.sin_cos();
        let (sr, cr) = q.rotation.sin_cos();
        // R = Rz(−flexion) Rx(adduction) Ry(rotation), row by row.
        let r = [
            cf * cr + sf * sa * sr,
            sf * ca,
            cf * sr - sf * sa * cr,
            -sf * cr + cf * sa * sr,
            cf * ca,
            -sf * sr - cf * sa * cr,
            -ca * sr,
            sa,
            ca * cr,
        ];
        let t = [q.tx, q.ty, q.tz];
        let mut medial = -p.medial_plane[3] - p.medial_radius;
        let mut lateral = -p.lateral_plane[3] - p.lateral_radius;
        for j in 0..3 {
            // The sphere's centre in the tibia frame, Rᵀ (c − t), component j.
            let mj = r[j] * (p.medial_centre[0] - t[0])
                + r[3 + j] * (p.medial_centre[1] - t[1])
                + r[6 + j] * (p.medial_centre[2] - t[2]);
            let lj = r[j] * (p.lateral_centre[0] - t[0])
                + r[3 + j] * (p.lateral_centre[1] - t[1])
                + r[6 + j] * (p.lateral_centre[2] - t[2]);
            medial += p.medial_plane[j] * mj;
            lateral += p.lateral_plane[j] * lj;
        }
        [medial, lateral, q.flexion - p.posture - u.bend]
    }

    /// Ligament strains and tensions, the contact points and points of the tibia.
    pub fn outputs(p: &Params, q: &Coords) -> Outputs {
        let (sf, cf) = q.flexion.sin_cos();
        let (sa, ca) = q.adduction.sin_cos();
        let (sr, cr) = q.rotation.sin_cos();
        // R = Rz(−flexion) Rx(adduction) Ry(rotation), row by row.
        let r = [
            cf * cr + sf * sa * sr,
            sf * ca,
            cf * sr - sf * sa * cr,
            -sf * cr + cf * sa * sr,
            cf * ca,
            -sf * sr - cf * sa * cr,
            -ca * sr,
            sa,
            ca * cr,
        ];
        let t = [q.tx, q.ty, q.tz];
        let mut strain = [0.0; B];
        let mut force = [0.0; B];
        for i in 0..B {
            let pt = [p.lig_tx[i], p.lig_ty[i], p.lig_tz[i]];
            let dx = p.lig_fx[i] - (t[0] + r[0] * pt[0] + r[1] * pt[1] + r[2] * pt[2]);
            let dy = p.lig_fy[i] - (t[1] + r[3] * pt[0] + r[4] * pt[1] + r[5] * pt[2]);
            let dz = p.lig_fz[i] - (t[2] + r[6] * pt[0] + r[7] * pt[1] + r[8] * pt[2]);
            let length = (dx * dx + dy * dy + dz * dz).sqrt();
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
        // Contact points: each sphere's centre in the tibia frame less a radius along the
        // plane's normal.
        let mut medial = [0.0; 3];
        let mut lateral = [0.0; 3];
        for j in 0..3 {
            medial[j] = r[j] * (p.medial_centre[0] - t[0])
                + r[3 + j] * (p.medial_centre[1] - t[1])
                + r[6 + j] * (p.medial_centre[2] - t[2])
                - p.medial_radius * p.medial_plane[j];
            lateral[j] = r[j] * (p.lateral_centre[0] - t[0])
                + r[3 + j] * (p.lateral_centre[1] - t[1])
                + r[6 + j] * (p.lateral_centre[2] - t[2])
                - p.lateral_radius * p.lateral_plane[j];
        }
        let b = p.tuberosity;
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
            medial_contact_x: medial[0],
            medial_contact_z: medial[2],
            lateral_contact_x: lateral[0],
            lateral_contact_z: lateral[2],
            ankle_y: q.ty - p.ankle * cf * ca,
            drawer: t[0] + r[0] * b[0] + r[1] * b[1] + r[2] * b[2],
        }
    }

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
        let mut lig_fz = [0.0_f64; B];
        let mut lig_tx = [0.0_f64; B];
        let mut lig_ty = [0.0_f64; B];
        let mut lig_tz = [0.0_f64; B];
        let mut lig_l0 = [0.0_f64; B];
        for i in 0..B {
            lig_fx[i] = 1e-3 * femur_x[i];
            lig_fy[i] = 1e-3 * femur_y[i];
            lig_fz[i] = 1e-3 * femur_z[i];
            lig_tx[i] = 1e-3 * tibia_x[i];
            lig_ty[i] = 1e-3 * tibia_y[i];
            lig_tz[i] = 1e-3 * tibia_z[i];
            let d = (lig_fx[i] - lig_tx[i]).powi(2)
                + (lig_fy[i] - lig_ty[i]).powi(2)
                + (lig_fz[i] - lig_tz[i]).powi(2);
            lig_l0[i] = d.sqrt() / (1.0 + reference_strain[i]);
        }
        // Shank and foot: Winter (2009) Table 4.1, "foot and leg" of a 75 kg, 1.75 m adult;
        // the long axis after de Leva (1996), male shank, r = 0.103 × 434 mm (assumed).
        let (body_mass, stature, g) = (75.0, 1.75, 9.81);
        let leg: f64 = 0.246 * stature;
        let m = 0.061 * body_mass;
        // Plateaus y = a + b x + c z (mm, fitted to the source's cartilage mesh), their
        // compartments' centroids (mm), the condyles' radii (seed Table 4, K7 medial, K6
        // lateral), each sphere tangent to its plane above the centroid.
        let (ma, mb, mc) = (-19.5e-3, 0.132_f64, 0.219_f64);
        let (la, lb, lc) = (-16.4e-3, 0.029_f64, -0.216_f64);
        let medial_point = [2.6e-3, -22.8e-3, -16.6e-3];
        let lateral_point = [1.6e-3, -20.8e-3, 20.7e-3];
        let (medial_radius, lateral_radius) = (20.8e-3, 19.2e-3);
        let mn: f64 = (1.0 + mb * mb + mc * mc).sqrt();
        let ln: f64 = (1.0 + lb * lb + lc * lc).sqrt();
        let medial_plane = [-mb / mn, 1.0 / mn, -mc / mn, ma / mn];
        let lateral_plane = [-lb / ln, 1.0 / ln, -lc / ln, la / ln];
        let mut medial_centre = [0.0_f64; 3];
        let mut lateral_centre = [0.0_f64; 3];
        for j in 0..3 {
            medial_centre[j] = medial_point[j] + medial_radius * medial_plane[j];
            lateral_centre[j] = lateral_point[j] + lateral_radius * lateral_plane[j];
        }
        // Tuberosity: the centroid of the source's six patellar-tendon insertions; the
        // patella's apex one mean tendon slack length (46 mm) above it (assumed).
        let tuberosity = [34.9e-3, -48.2e-3, 13.4e-3];
        Params {
            m,
            inertia: m * (0.416 * leg).powi(2),
            inertia_long: m * (0.103 * 0.434_f64).powi(2),
            centre: 0.606 * leg,
            ankle: leg,
            g,
            medial_centre,
            medial_radius,
            medial_plane,
            lateral_centre,
            lateral_radius,
            lateral_plane,
            lig_fx,
            lig_fy,
            lig_fz,
            lig_tx,
            lig_ty,
            lig_tz,
            lig_k: stiffness,
            lig_l0,
            toe: 0.03,
            law: 0.0,
            floor_k: 2.0e5,
            floor_c: 500.0,
            stance_load: 0.5 * body_mass * g,
            quadriceps: 0.0,
            tuberosity,
            patella: [tuberosity[0], tuberosity[1] + 46.0e-3, tuberosity[2]],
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

    /// The posture at the prescribed flexion: the tibia turned about the line through the
    /// condyles' centres' midpoint, parallel to z.
    pub fn rest(p: &Params) -> Coords {
        let (s, c) = p.posture.sin_cos();
        let mx = 0.5 * (p.medial_centre[0] + p.lateral_centre[0]);
        let my = 0.5 * (p.medial_centre[1] + p.lateral_centre[1]);
        Coords {
            tx: mx - (c * mx + s * my),
            ty: my - (-s * mx + c * my),
            tz: 0.0,
            flexion: p.posture,
            adduction: 0.0,
            rotation: 0.0,
        }
    }
}

pub use knee_3d::*;
