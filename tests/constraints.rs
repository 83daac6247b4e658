//! Holonomic constraints and massless coordinates against closed forms: a pendulum in
//! Cartesian coordinates against the angle pendulum (motion, frequency, rod tension), a disc
//! rolling down an incline, a slider-crank's rod force (static and driven), energy balance,
//! a Maxwell element's dynamic stiffness, massless nodes in time and frequency, the rigid
//! elbow against the compliant one, and the automatic-differentiation oracle for Φ_q, ν, γ
//! and the constraint forces' derivatives.

mod common;

use std::f64::consts::TAU;

use biovib_core::analysis::{
    DynModel, DynState, Erased, Method, Options, Response, Signal, Sine, accelerations,
    frequency_response, modal_analysis, project, simulate_dyn, static_equilibrium, sweep,
};
use biovib_core::{ConstraintForceJacobians, ConstraintValues, Energies, Lagrangian, State};
use common::constrained::{
    angle_pendulum, cartesian_pendulum, cubic_damper_mount, driven_rod, driven_slider_crank,
    maxwell_element, maxwell_mount, rolling_disc, slider_crank,
};
use models::{body_4dof_iso, body_4dof_iso_maxwell, elbow_2dof, elbow_2dof_rigid};
use nalgebra::Complex;
use num_dual::{Dual64, HyperDual64};

fn options(t_end: f64, dt_out: f64, method: Method) -> Options {
    Options {
        t_end,
        dt_out,
        rtol: 1e-10,
        atol: 1e-12,
        method,
        rk4_step: None,
        max_steps: None,
    }
}

fn sine(amplitude: f64, f: f64) -> Signal {
    Signal::Sines(vec![Sine {
        amplitude,
        frequency_hz: f,
        phase_rad: 0.0,
    }])
}

fn pendulum() -> (
    Erased<cartesian_pendulum::Model, 2, 0>,
    cartesian_pendulum::Params,
) {
    let m = cartesian_pendulum::Model::with_preset("unit").unwrap();
    (Erased::new(m), m.params)
}

/// At any state on the constraint, the KKT accelerations are the angle pendulum's and λ is
/// the rod tension over −2l.
#[test]
fn cartesian_pendulum_accelerations_and_tension() {
    let (model, p) = pendulum();
    for (theta, omega) in [(0.0, 0.0), (0.4, 1.3), (-1.2, -0.7), (2.5, 3.0)] {
        let (s, c) = f64::sin_cos(theta);
        let state = DynState {
            q: vec![p.l * s, p.l * c],
            qd: vec![p.l * c * omega, -p.l * s * omega],
            ..DynState::zeros(2, 0)
        };
        let a = accelerations(&model, &state).unwrap();
        let alpha = -(p.g / p.l) * s;
        let expect = [
            p.l * (c * alpha - s * omega * omega),
            -p.l * (s * alpha + c * omega * omega),
        ];
        for (got, want) in a.qdd.iter().zip(expect) {
            assert!(
                (got - want).abs() <= 1e-13 * (p.g + p.l * omega * omega),
                "{a:?}"
            );
        }
        // Φ_qᵀλ = 2λ (x, y) is the rod's pull −T (x, y)/l.
        let tension = p.m * p.g * c + p.m * p.l * omega * omega;
        let lambda = a.multipliers[0];
        assert!((lambda + tension / (2.0 * p.l)).abs() <= 1e-13 * tension.abs().max(1.0));
    }
}

/// One degree of freedom on the tangent space, at √(g/l).
#[test]
fn cartesian_pendulum_frequency() {
    let (model, p) = pendulum();
    let a = modal_analysis(&model).unwrap();
    assert_eq!(a.dof, 1);
    // The equilibrium is found from the rest guess (x = 0.1, off the constraint).
    assert!(a.equilibrium[0].abs() < 1e-14 && (a.equilibrium[1] - p.l).abs() < 1e-14);
    let w = (p.g / p.l).sqrt();
    assert_eq!(a.undamped.omega.len(), 1);
    assert!(
        (a.undamped.omega[0] - w).abs() < 1e-12 * w,
        "{:?}",
        a.undamped
    );
    // The mode moves x only.
    let shape = a.undamped.shapes.column(0);
    assert!(shape[1].abs() < 1e-12 * shape[0].abs());
}

/// Swinging: the Cartesian pendulum follows the angle pendulum, stays on its constraint and
/// keeps its energy (an ideal constraint does no work).
#[test]
fn cartesian_pendulum_motion_and_energy() {
    let (model, p) = pendulum();
    let angle = Erased::new(angle_pendulum::Model::with_preset("unit").unwrap());
    let theta0: f64 = 0.6;
    let o = options(3.0, 0.01, Method::Tsit45);
    // Started slightly off the rod: the run projects the state onto it first.
    let q0 = [p.l * theta0.sin() * (1.0 + 1e-3), p.l * theta0.cos()];
    let run = simulate_dyn(&model, &[], &q0, &[0.0, 0.0], &o).unwrap();
    assert!(run.constraints.initial.moved_q > 1e-5);
    assert!(run.constraints.initial.residual_after < 1e-14);
    // The angle pendulum starts where the projection put the mass.
    let theta0 = run.q[0][0].atan2(run.q[0][1]);
    let exact = simulate_dyn(&angle, &[], &[theta0], &[0.0], &o).unwrap();
    let mut worst: f64 = 0.0;
    for (q, th) in run.q.iter().zip(&exact.q) {
        let (x, y) = (p.l * th[0].sin(), p.l * th[0].cos());
        worst = worst.max((q[0] - x).abs()).max((q[1] - y).abs());
    }
    // Both integrations are held to rtol = 1e-10: their difference over 3 s of swinging is
    // the global error of either, well below 1e-7 of the length.
    assert!(worst < 1e-7 * p.l, "worst {worst:e}");
    // On the constraint to round-off at every sample (φ is in m²), and the drift the
    // integrator made between projections was small.
    assert!(
        run.constraints.residual_max < 1e-13 * p.l * p.l,
        "{:?}",
        run.constraints
    );
    assert!(
        run.constraints.drift_max < 1e-9 * p.l * p.l,
        "{:?}",
        run.constraints
    );
    let m = cartesian_pendulum::Model::with_preset("unit").unwrap();
    let energy = |q: &[f64], v: &[f64]| {
        let (q, v) = ([q[0], q[1]], [v[0], v[1]]);
        m.kinetic_energy(&q, &v, &[], &[], 0.0) + m.potential_energy(&q, &v, &[], &[], 0.0)
    };
    let e0 = energy(&run.q[0], &run.qd[0]);
    let scale = p.m * p.g * p.l;
    for (q, v) in run.q.iter().zip(&run.qd) {
        assert!((energy(q, v) - e0).abs() < 1e-8 * scale);
    }
    // λ is reported at every sample and is the tension over −2l.
    for ((q, v), lam) in run.q.iter().zip(&run.qd).zip(&run.multipliers) {
        let speed2 = v[0] * v[0] + v[1] * v[1];
        let tension = p.m * p.g * q[1] / p.l + p.m * speed2 / p.l;
        assert!((lam[0] + tension / (2.0 * p.l)).abs() < 1e-8 * p.m * p.g);
    }
}

/// Rolling without slipping: a = g sin α / (1 + I/(m r²)), friction λ, energy kept.
#[test]
fn rolling_disc_on_an_incline() {
    let m = rolling_disc::Model::with_preset("disc").unwrap();
    let p = m.params;
    let model = Erased::new(m);
    let a_expect = p.g * p.alpha.sin() / (1.0 + p.i / (p.m * p.r * p.r));
    let s = DynState::zeros(2, 0);
    let a = accelerations(&model, &s).unwrap();
    assert!((a.qdd[0] - a_expect).abs() < 1e-14 * a_expect);
    assert!((a.qdd[1] - a_expect / p.r).abs() < 1e-14 * a_expect / p.r);
    // The constraint force on x is the friction: m a = m g sin α + λ.
    let friction = p.m * (a_expect - p.g * p.alpha.sin());
    assert!((a.multipliers[0] - friction).abs() < 1e-13 * friction.abs());
    let run = simulate_dyn(
        &model,
        &[],
        &[0.0, 0.0],
        &[0.0, 0.0],
        &options(1.0, 0.05, Method::Tsit45),
    )
    .unwrap();
    for (t, q) in run.t.iter().zip(&run.q) {
        let x = 0.5 * a_expect * t * t;
        assert!(
            (q[0] - x).abs() < 1e-10 * (1.0 + x),
            "t = {t}: {} vs {x}",
            q[0]
        );
        assert!((q[0] - p.r * q[1]).abs() < 1e-14 * (1.0 + x));
    }
}

/// A slider-crank held by a torsion spring against a load on the slider: at equilibrium the
/// spring's moment balances the load by virtual work, and the rod carries P / cos β.
#[test]
fn slider_crank_equilibrium_and_rod_force() {
    let m = slider_crank::Model::with_preset("engine").unwrap();
    let p = m.params;
    let model = Erased::new(m);
    let guess = DynState::at_rest(&model.rest_guess(), 0);
    let eq = static_equilibrium(&model, &guess).unwrap();
    let (theta, x) = (eq.q[0], eq.q[1]);
    let (s, c) = theta.sin_cos();
    // On the rod.
    let root = (p.l * p.l - (p.r * s).powi(2)).sqrt();
    assert!((x - (p.r * c + root)).abs() < 1e-14);
    // Virtual work: k (θ − θ0) δθ + P δx = 0 with δx/δθ = −r sin θ − r² sin θ cos θ / root.
    let dx_dtheta = -p.r * s - p.r * p.r * s * c / root;
    let balance = p.k * (theta - p.theta0) + p.load * dx_dtheta;
    assert!(balance.abs() < 1e-12 * p.load * p.r, "{balance:e}");
    // The rod force: the slider's constraint force 2(x − r cos θ) λ balances the load.
    let a = accelerations(&model, &eq).unwrap();
    assert!(a.qdd.iter().all(|v| v.abs() < 1e-10));
    let lambda = a.multipliers[0];
    let cos_beta = root / p.l;
    let rod = (2.0 * lambda * p.l).abs();
    assert!(
        (rod - p.load / cos_beta).abs() < 1e-12 * p.load,
        "{rod} vs {}",
        p.load / cos_beta
    );
}

/// A driven crank (θ = u(t)) leaves no freedom: the motion is solved from the constraints,
/// and the rod force follows the slider's inertia in closed form.
#[test]
fn driven_slider_crank_is_kinematic() {
    let m = driven_slider_crank::Model::with_preset("engine").unwrap();
    let p = m.params;
    let model = Erased::new(m);
    let (amp, f) = (0.8, 3.0);
    let w = TAU * f;
    let o = options(1.0, 0.01, Method::Auto);
    let run = simulate_dyn(&model, &[sine(amp, f)], &[0.0, p.r + p.l], &[0.0, 0.0], &o).unwrap();
    assert_eq!(run.method, Method::Kinematic);
    for (i, &t) in run.t.iter().enumerate() {
        let th = amp * (w * t).sin();
        let thd = amp * w * (w * t).cos();
        let thdd = -amp * w * w * (w * t).sin();
        let (s, c) = th.sin_cos();
        let root = (p.l * p.l - (p.r * s).powi(2)).sqrt();
        let x = p.r * c + root;
        // x(θ), and its first two derivatives by the chain rule.
        let dx = -p.r * s - p.r * p.r * s * c / root;
        let d2x = -p.r * c
            - p.r * p.r * (c * c - s * s) / root
            - p.r.powi(4) * (s * c).powi(2) / root.powi(3);
        let xd = dx * thd;
        let xdd = d2x * thd * thd + dx * thdd;
        assert!((run.q[i][0] - th).abs() < 1e-14);
        assert!((run.q[i][1] - x).abs() < 1e-14, "t = {t}");
        assert!((run.qd[i][1] - xd).abs() < 1e-12 * (1.0 + xd.abs()));
        // Slider: m ẍ = 2 (x − r cos θ) λ0.
        let lambda = p.m * xdd / (2.0 * (x - p.r * c));
        let got = run.multipliers[i][0];
        assert!(
            (got - lambda).abs() < 1e-9 * (1.0 + lambda.abs()),
            "t = {t}: {got} vs {lambda}"
        );
    }
    // Asking for an integrator is refused with a reason.
    let e = simulate_dyn(
        &model,
        &[sine(amp, f)],
        &[0.0, p.r + p.l],
        &[0.0, 0.0],
        &options(1.0, 0.01, Method::Tsit45),
    )
    .unwrap_err();
    assert!(e.to_string().contains("no degrees of freedom"), "{e}");
}

/// The force driving a Maxwell element: (k + iωc k*/(k* + iωc)) U, to 1e-12.
#[test]
fn maxwell_element_dynamic_stiffness() {
    let m = maxwell_element::Model::with_preset("element").unwrap();
    let p = m.params;
    assert_eq!(maxwell_element::Model::MASSLESS, &[0]);
    let model = Erased::new(m);
    let lin = model.linearize(&DynState::zeros(1, 1), &[0.0]).unwrap();
    let f = sweep(0.01, 1e4, 200, true).unwrap();
    let z = frequency_response(&lin, 0, &Response::Impedance, &f).unwrap();
    for (fi, zi) in f.iter().zip(&z.values) {
        let w = TAU * fi;
        let iwc = Complex::new(0.0, w * p.c);
        let stiffness = Complex::new(p.k, 0.0) + iwc * p.ks / (iwc + p.ks);
        let force = zi * Complex::new(0.0, w);
        assert!(
            (force - stiffness).norm() <= 1e-12 * stiffness.norm(),
            "{fi} Hz"
        );
    }
}

/// A mass on a standard linear solid: the undamped mode (the arm condensed: with no damping
/// it carries no force), exact stepping against adaptive integration, and the steady state
/// against the transmissibility.
#[test]
fn maxwell_mount_in_time_and_frequency() {
    let m = maxwell_mount::Model::with_preset("mount").unwrap();
    let p = m.params;
    const { assert!(maxwell_mount::Model::STRUCTURE.linear) };
    let model = Erased::new(m);
    let a = modal_analysis(&model).unwrap();
    assert_eq!(a.condensed, vec![1]);
    let w = (p.k / p.m).sqrt();
    assert!((a.undamped.omega[0] - w).abs() < 1e-12 * w);
    let (amp, f) = (1e-3, 4.0);
    let t_end = 6.0;
    let exact = simulate_dyn(
        &model,
        &[sine(amp, f)],
        &[0.0, 0.0],
        &[0.0, 0.0],
        &options(t_end, 1e-3, Method::Auto),
    )
    .unwrap();
    assert_eq!(exact.method, Method::Exact);
    let adaptive = simulate_dyn(
        &model,
        &[sine(amp, f)],
        &[0.0, 0.0],
        &[0.0, 0.0],
        &options(t_end, 1e-3, Method::Tsit45),
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for (a, b) in exact.q.iter().zip(&adaptive.q) {
        worst = worst.max((a[0] - b[0]).abs()).max((a[1] - b[1]).abs());
    }
    assert!(worst < 1e-8 * amp, "worst {worst:e}");
    // The node's velocity in every sample satisfies its equation: c (ż − u̇) = k* (x − z).
    for (i, t) in exact.t.iter().enumerate() {
        let ud = amp * TAU * f * (TAU * f * t).cos();
        let (q, qd) = (&exact.q[i], &exact.qd[i]);
        let residual = p.c * (qd[1] - ud) - p.ks * (q[0] - q[1]);
        assert!(residual.abs() < 1e-12 * p.ks * amp, "{residual:e}");
    }
    // After the transient (decay ≥ 1.2/s for 6 s), the mass moves with |X/U| of the FRF.
    let lin = model
        .linearize(&DynState::zeros(2, 1), &[0.0, 0.0])
        .unwrap();
    let h = frequency_response(&lin, 0, &Response::Transmissibility(0), &[f]).unwrap();
    let tail: Vec<f64> = exact
        .t
        .iter()
        .zip(&exact.q)
        .filter(|(t, _)| **t > 5.0)
        .map(|(_, q)| q[0].abs())
        .collect();
    let peak = tail.iter().copied().fold(0.0, f64::max);
    assert!(
        (peak - amp * h.values[0].norm()).abs() < 2e-3 * amp * h.values[0].norm(),
        "{peak} vs {}",
        amp * h.values[0].norm()
    );
}

/// A nonlinear damper in series with a spring: integrators of different kinds agree, and the
/// node's velocity solves its (cubic) equation at every sample.
#[test]
fn nonlinear_massless_node() {
    let m = cubic_damper_mount::Model::with_preset("mount").unwrap();
    let p = m.params;
    const { assert!(!cubic_damper_mount::Model::STRUCTURE.linear) };
    let model = Erased::new(m);
    let input = [sine(0.02, 3.0)];
    let a = simulate_dyn(
        &model,
        &input,
        &[0.0, 0.0],
        &[0.0, 0.0],
        &options(2.0, 1e-3, Method::Tsit45),
    )
    .unwrap();
    let b = simulate_dyn(
        &model,
        &input,
        &[0.0, 0.0],
        &[0.0, 0.0],
        &options(2.0, 1e-3, Method::Esdirk34),
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for (x, y) in a.q.iter().zip(&b.q) {
        worst = worst.max((x[0] - y[0]).abs());
    }
    assert!(worst < 1e-7 * 0.02, "worst {worst:e}");
    for (i, t) in a.t.iter().enumerate() {
        let w = TAU * 3.0;
        let ud = 0.02 * w * (w * t).cos();
        let r = a.qd[i][1] - ud;
        let residual = p.c * r + p.c3 * r.powi(3) - p.ks * (a.q[i][0] - a.q[i][1]);
        assert!(residual.abs() < 1e-10 * p.ks * 0.02, "{residual:e}");
    }
}

/// The rigid grip is the compliant elbow's limit: as the grip stiffness grows, the compliant
/// model's angles approach the rigid model's (the gap shrinking like 1/kg) and its grip force
/// approaches λ; the rigid model's hand follows the handle to 1e-12 m.
#[test]
fn rigid_elbow_is_the_stiff_grip_limit() {
    let rigid_model = elbow_2dof_rigid::Model::with_preset("reference").unwrap();
    let rp = rigid_model.params;
    let rigid = Erased::new(rigid_model);
    let (amp, f) = (2e-3, 5.0);
    let t_end = 0.6;
    let o = Options {
        rtol: 1e-9,
        atol: 1e-13,
        ..options(t_end, 2e-3, Method::Auto)
    };
    let r = simulate_dyn(
        &rigid,
        &[sine(amp, f)],
        &[rp.theta10, rp.theta20],
        &[0.0, 0.0],
        &o,
    )
    .unwrap();
    assert_eq!(r.method, Method::Kinematic);
    // C2 on the handle.
    for (t, q) in r.t.iter().zip(&r.q) {
        let u = amp * (TAU * f * t).sin();
        let zc = rp.l1 * q[0].cos() + rp.l2 * q[1].cos();
        let yc = rp.l1 * q[0].sin() + rp.l2 * q[1].sin();
        let zh = rp.l1 * rp.theta10.cos() + rp.l2 * rp.theta20.cos() + u * rp.alpha.cos();
        let yh = rp.l1 * rp.theta10.sin() + rp.l2 * rp.theta20.sin() + u * rp.alpha.sin();
        assert!((zc - zh).abs() < 1e-12 && (yc - yh).abs() < 1e-12);
    }
    let mut gaps = Vec::new();
    for kg in [1e5, 1e6, 1e7] {
        let mut cm = elbow_2dof::Model::with_preset("reference").unwrap();
        cm.params.kg = kg;
        // Damping near critical for the grip's own (fast) mode, so that its transient dies.
        cm.params.cg = 2.0 * (kg * cm.params.m2).sqrt();
        let cp = cm.params;
        let compliant = Erased::new(cm);
        // From its equilibrium, moving with the handle as the rigid arm does at t = 0.
        let eq = biovib_core::analysis::equilibrium(&compliant).unwrap();
        let c = simulate_dyn(&compliant, &[sine(amp, f)], &eq.q, &r.qd[0], &o).unwrap();
        let mut gap: f64 = 0.0;
        let mut force_gap: f64 = 0.0;
        for i in 0..c.t.len() {
            gap = gap
                .max((c.q[i][0] - r.q[i][0]).abs())
                .max((c.q[i][1] - r.q[i][1]).abs());
            // The compliant grip force on the hand, kg (H − C2) + cg (Ḣ − Ċ2), against λ.
            let (t, q, v) = (c.t[i], &c.q[i], &c.qd[i]);
            let u = amp * (TAU * f * t).sin();
            let ud = amp * TAU * f * (TAU * f * t).cos();
            let zc = cp.l1 * q[0].cos() + cp.l2 * q[1].cos();
            let zh = cp.l1 * cp.theta10.cos() + cp.l2 * cp.theta20.cos() + u * cp.alpha.cos();
            let vz = -cp.l1 * v[0] * q[0].sin() - cp.l2 * v[1] * q[1].sin();
            let fz = kg * (zh - zc) + cp.cg * (ud * cp.alpha.cos() - vz);
            // After the grip's own transient (the rigid arm starts accelerating at once).
            if t > 0.1 {
                force_gap = force_gap.max((fz - r.multipliers[i][0]).abs());
            }
        }
        gaps.push((gap, force_gap));
    }
    // The gap shrinks by about ten for each tenfold stiffness.
    assert!(
        gaps[1].0 < 0.2 * gaps[0].0 && gaps[2].0 < 0.2 * gaps[1].0,
        "{gaps:?}"
    );
    assert!(gaps[2].0 < 1e-5, "{gaps:?}");
    assert!(gaps[2].1 < 0.2 * gaps[1].1 && gaps[2].1 < 0.05, "{gaps:?}");
}

/// Projection reports what it did, and a state it cannot reach is a typed error.
#[test]
fn projection_moves_and_fails_clearly() {
    let (model, p) = pendulum();
    let s = DynState {
        q: vec![0.3, 0.5],
        qd: vec![1.0, 1.0],
        ..DynState::zeros(2, 0)
    };
    let (on, moved) = project(&model, &s).unwrap();
    assert!((on.q[0].hypot(on.q[1]) - p.l).abs() < 1e-15);
    assert!((on.q[0] * on.qd[0] + on.q[1] * on.qd[1]).abs() < 1e-15);
    assert!(moved.moved_q > 0.1 && moved.moved_qd > 0.1 && moved.residual_after < 1e-14);
    // At the origin Φ_q = 0: the constraint gives no direction to move in.
    let e = project(&model, &DynState::zeros(2, 0)).unwrap_err();
    assert!(e.to_string().contains("rank 0, not 1"), "{e}");
    // A state of the wrong size is an error, not a panic.
    let short = DynState {
        q: vec![0.3],
        ..s.clone()
    };
    let e = project(&model, &short).unwrap_err();
    assert!(e.to_string().contains("expected 2"), "{e}");
}

// ----- the automatic-differentiation oracle ------------------------------------------------

/// Φ_q, Φ_u, ν, γ and the constraint forces' derivatives from dual numbers on the generic
/// twin of the constraints, against the generated code.
// Index loops mirror the matrices' entries.
#[allow(clippy::needless_range_loop)]
fn oracle_check<M, const N: usize, const NU: usize>(model: &M, s: &State<N, NU>, lambda: &[f64])
where
    M: Lagrangian<N, NU> + Energies<N, NU>,
{
    let k = M::CONSTRAINT_COUNT;
    let mut values = ConstraintValues::zeros(k, N, NU);
    model.constraints(s, &mut values).unwrap();
    let mut forces = ConstraintForceJacobians::zeros(N, NU);
    model
        .constraint_force_jacobians(s, lambda, &mut forces)
        .unwrap();
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
            "{what}: {a} vs {b}"
        );
    };
    let q: [f64; N] = s.q.into();
    let u: [f64; NU] = s.u.into();
    // φ itself.
    let phi = model.constraint_residuals(&q, &u, s.t);
    for i in 0..k {
        close(values.phi[i], phi[i], "φ");
    }
    // Φ_q and Φ_u: one dual direction per coordinate or input.
    for j in 0..N + NU {
        let qd: [Dual64; N] =
            std::array::from_fn(|i| Dual64::new(q[i], if i == j { 1.0 } else { 0.0 }));
        let ud: [Dual64; NU] =
            std::array::from_fn(|i| Dual64::new(u[i], if N + i == j { 1.0 } else { 0.0 }));
        let d = model.constraint_residuals(&qd, &ud, Dual64::from(s.t));
        for i in 0..k {
            let want = d[i].eps;
            let got = if j < N {
                values.jac_q[(i, j)]
            } else {
                values.jac_u[(i, j - N)]
            };
            close(got, want, "Φ_q / Φ_u");
        }
    }
    // ν and γ along the path q + q̇τ, u + u̇τ + ½üτ², t + τ: φ̇ = Φ_q q̇ − ν, φ̈|q̈=0 = −γ.
    let path: [HyperDual64; N] =
        std::array::from_fn(|i| HyperDual64::new(q[i], s.qd[i], s.qd[i], 0.0));
    let upath: [HyperDual64; NU] =
        std::array::from_fn(|i| HyperDual64::new(u[i], s.ud[i], s.ud[i], s.udd[i]));
    let d = model.constraint_residuals(&path, &upath, HyperDual64::new(s.t, 1.0, 1.0, 0.0));
    for i in 0..k {
        let jq: f64 = (0..N).map(|j| values.jac_q[(i, j)] * s.qd[j]).sum();
        close(jq - values.rate[i], d[i].eps1, "ν");
        close(-values.gamma[i], d[i].eps1eps2, "γ");
    }
    // ∂(Φ_qᵀλ)/∂q_a and ∂(Φ_qᵀλ)/∂u_a: second derivatives of λᵀφ.
    for a in 0..N + NU {
        for b in 0..N + NU {
            let seed = |x: f64, idx: usize| {
                HyperDual64::new(
                    x,
                    if idx == a { 1.0 } else { 0.0 },
                    if idx == b { 1.0 } else { 0.0 },
                    0.0,
                )
            };
            let qh: [HyperDual64; N] = std::array::from_fn(|i| seed(q[i], i));
            let uh: [HyperDual64; NU] = std::array::from_fn(|i| seed(u[i], N + i));
            let d = model.constraint_residuals(&qh, &uh, HyperDual64::from(s.t));
            let want: f64 = (0..k).map(|i| lambda[i] * d[i].eps1eps2).sum();
            // Row a is the generalised force on a (coordinate or input), column b the variable.
            let got = match (a < N, b < N) {
                (true, true) => forces.force_q[(a, b)],
                (true, false) => forces.force_u[(a, b - N)],
                (false, true) => forces.input_q[(a - N, b)],
                (false, false) => forces.input_u[(a - N, b - N)],
            };
            close(got, want, "constraint-force derivative");
        }
    }
}

#[test]
fn constraint_derivatives_match_automatic_differentiation() {
    let rod = driven_rod::Model::with_preset("rod").unwrap();
    for (i, t) in [0.0, 0.37, 1.9].into_iter().enumerate() {
        let s = State::<2, 1> {
            t,
            q: [0.3 + 0.1 * i as f64, 0.5].into(),
            qd: [0.7, -1.1 + i as f64].into(),
            u: [0.05 * i as f64].into(),
            ud: [0.4].into(),
            udd: [-2.0 + i as f64].into(),
        };
        oracle_check(&rod, &s, &[1.3 - i as f64]);
    }
    let elbow = elbow_2dof_rigid::Model::with_preset("reference").unwrap();
    let s = State::<2, 1> {
        t: 0.2,
        q: [0.1, 1.4].into(),
        qd: [0.5, -0.8].into(),
        u: [3e-3].into(),
        ud: [0.1].into(),
        udd: [5.0].into(),
    };
    oracle_check(&elbow, &s, &[-8.0, 2.5]);
    let crank = driven_slider_crank::Model::with_preset("engine").unwrap();
    let s = State::<2, 1> {
        t: 0.0,
        q: [0.4, 0.23].into(),
        qd: [2.0, -0.1].into(),
        u: [0.4].into(),
        ud: [2.0].into(),
        udd: [-3.0].into(),
    };
    oracle_check(&crank, &s, &[3.0, -0.2]);
    // The knees' contacts (condyle on plateau, two spheres on two planes) and the prescribed
    // flexion, at flexed, glided and rotated poses.
    let knee = models::knee_sagittal::Model::with_preset("standing").unwrap();
    let s = State::<3, 3> {
        t: 0.0,
        q: [2e-3, -1e-3, 0.7].into(),
        qd: [0.1, -0.05, 2.0].into(),
        u: [1e-3, 0.05, 30.0].into(),
        ud: [0.02, 0.3, 100.0].into(),
        udd: [4.0, -2.0, 0.0].into(),
    };
    oracle_check(&knee, &s, &[450.0, -20.0]);
    let knee = models::knee_3d::Model::with_preset("standing").unwrap();
    let s = State::<6, 3> {
        t: 0.0,
        q: [2e-3, -1e-3, 1.5e-3, 0.7, -0.03, 0.15].into(),
        qd: [0.1, -0.05, 0.08, 2.0, -0.4, 1.1].into(),
        u: [1e-3, 0.05, 30.0].into(),
        ud: [0.02, 0.3, 100.0].into(),
        udd: [4.0, -2.0, 0.0].into(),
    };
    oracle_check(&knee, &s, &[260.0, 190.0, -20.0]);
}

/// The linearisation of a constrained model at its equilibrium includes the constraint
/// forces' stiffness: for the Cartesian pendulum, Zᵀ(K − ∂(Φ_qᵀλ)/∂q)Z = m g / l on the
/// tangent (the tension's geometric stiffness), though the Lagrangian K is zero.
#[test]
fn geometric_stiffness_of_the_rod() {
    let (model, p) = pendulum();
    let s = DynState::at_rest(&[0.0, p.l], 0);
    let lin = model.linearize(&s, &[0.0, 0.0]).unwrap();
    assert_eq!(lin.constraint_count(), 1);
    assert!((lin.k[(0, 0)] - p.m * p.g / p.l).abs() < 1e-13 * p.m * p.g / p.l);
    let raw = cartesian_pendulum::Model::with_preset("unit")
        .unwrap()
        .linearize(&State::at_rest([0.0, p.l]), &nalgebra::SVector::zeros());
    assert_eq!(raw.k[(0, 0)], 0.0);
}

/// The Maxwell reading of the ISO 7962 model: its undamped modes are the pure-damper
/// reading's, with stiff series springs its head transmissibility becomes the pure-damper
/// one, and at the printed k* it is what the model's documentation states.
#[test]
fn maxwell_reading_of_the_iso_model() {
    let iso = Erased::new(body_4dof_iso::Model::with_preset("published").unwrap());
    let maxwell_model = body_4dof_iso_maxwell::Model::with_preset("published").unwrap();
    let maxwell = Erased::new(maxwell_model);
    let a = modal_analysis(&iso).unwrap();
    let b = modal_analysis(&maxwell).unwrap();
    assert_eq!(b.condensed, vec![4, 5, 6, 7]);
    for (x, y) in a.undamped.omega.iter().zip(&b.undamped.omega) {
        assert!((x - y).abs() < 1e-12 * x, "{x} vs {y}");
    }
    let head = |m: &dyn DynModel, f: &[f64]| {
        let lin = m
            .linearize(&DynState::zeros(m.dof(), 1), &vec![0.0; m.dof()])
            .unwrap();
        frequency_response(&lin, 0, &Response::Transmissibility(3), f).unwrap()
    };
    // Independently: the chain of four masses with each level's complex stiffness
    // sᵢ = kᵢ + iωcᵢk*ᵢ/(k*ᵢ + iωcᵢ), solved as a 4 × 4 complex system.
    let band = sweep(0.5, 31.5, 60, true).unwrap();
    let h = head(&maxwell, &band);
    let p = maxwell_model.params;
    for (f, hm) in band.iter().zip(&h.values) {
        let w = TAU * f;
        let level: Vec<Complex<f64>> = (0..4)
            .map(|i| {
                let iwc = Complex::new(0.0, w * p.c[i]);
                Complex::new(p.k[i], 0.0) + iwc * p.k_star[i] / (iwc + p.k_star[i])
            })
            .collect();
        let mut a = nalgebra::DMatrix::from_element(4, 4, Complex::new(0.0, 0.0));
        for i in 0..4 {
            let above = if i < 3 {
                level[i + 1]
            } else {
                Complex::new(0.0, 0.0)
            };
            a[(i, i)] = Complex::new(-w * w * p.m[i], 0.0) + level[i] + above;
            if i < 3 {
                a[(i, i + 1)] = -level[i + 1];
                a[(i + 1, i)] = -level[i + 1];
            }
        }
        let mut b = nalgebra::DVector::from_element(4, Complex::new(0.0, 0.0));
        b[0] = level[0];
        let z = a.lu().solve(&b).unwrap();
        // The published k* span 10⁴ to 10¹⁰ N/m: elimination keeps about 10⁻¹⁰ of it.
        assert!(
            (z[3] - hm).norm() < 1e-9 * hm.norm(),
            "{f} Hz: {} vs {hm}",
            z[3]
        );
    }
    // As documented: 1.19 against 0.82 at 10 Hz, the peak 2.81 at 5.58 Hz against 2.34 at
    // 5.07 Hz.
    let at10 = (
        head(&maxwell, &[10.0]).values[0].norm(),
        head(&iso, &[10.0]).values[0].norm(),
    );
    assert!(
        (at10.0 - 1.19).abs() < 0.005 && (at10.1 - 0.82).abs() < 0.005,
        "{at10:?}"
    );
    let fine = sweep(4.0, 7.0, 3001, false).unwrap();
    let peak = |h: &biovib_core::analysis::FrequencyResponse| {
        let m = h.magnitude();
        let i = (0..m.len()).max_by(|&a, &b| m[a].total_cmp(&m[b])).unwrap();
        (h.freq_hz[i], m[i])
    };
    let (pm, pi) = (peak(&head(&maxwell, &fine)), peak(&head(&iso, &fine)));
    assert!(
        (pm.0 - 5.58).abs() < 0.01 && (pm.1 - 2.81).abs() < 0.005,
        "{pm:?}"
    );
    assert!(
        (pi.0 - 5.07).abs() < 0.01 && (pi.1 - 2.34).abs() < 0.005,
        "{pi:?}"
    );
}

/// The 8-link chain in Cartesian coordinates (16 coordinates, 8 rods) moves as the chain in
/// its angles: the KKT accelerations are the minimal-coordinate ones mapped to the points.
#[test]
fn cartesian_chain_matches_the_angle_chain() {
    use common::chain8::chain8;
    use common::chain8_cartesian::chain8_cartesian;
    let (m, l, g) = (
        [1.0, 0.8, 1.2, 0.5, 0.9, 1.1, 0.7, 0.6],
        [0.3, 0.25, 0.2, 0.35, 0.15, 0.3, 0.2, 0.25],
        9.81,
    );
    let angles = chain8::Model::new(chain8::Params {
        m,
        l,
        k: [0.0; 8],
        c: [0.0; 8],
        g,
    });
    let cartesian = Erased::new(chain8_cartesian::Model::new(chain8_cartesian::Params {
        m,
        l,
        g,
    }));
    let theta: [f64; 8] = std::array::from_fn(|i| 0.3 * (i as f64 + 1.0).sin());
    let omega: [f64; 8] = std::array::from_fn(|i| 0.8 * (2.0 * i as f64).cos());
    let alpha = angles.accelerations(&State::new(theta, omega)).unwrap();
    let mut s = DynState::zeros(16, 0);
    let (mut x, mut y, mut vx, mut vy, mut ax, mut ay) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut expect = vec![0.0; 16];
    for i in 0..8 {
        let (sn, cs) = theta[i].sin_cos();
        x += l[i] * sn;
        y += l[i] * cs;
        vx += l[i] * cs * omega[i];
        vy -= l[i] * sn * omega[i];
        ax += l[i] * (cs * alpha[i] - sn * omega[i] * omega[i]);
        ay -= l[i] * (sn * alpha[i] + cs * omega[i] * omega[i]);
        s.q[i] = x;
        s.q[8 + i] = y;
        s.qd[i] = vx;
        s.qd[8 + i] = vy;
        expect[i] = ax;
        expect[8 + i] = ay;
    }
    let a = accelerations(&cartesian, &s).unwrap();
    let scale = expect.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (got, want) in a.qdd.iter().zip(&expect) {
        assert!((got - want).abs() < 1e-12 * scale, "{got} vs {want}");
    }
}

/// A point mass held on the line x + y = l, by that constraint written twice: the
/// constraints are dependent.
#[biovib_macros::lagrangian]
#[allow(dead_code)]
mod doubled_line {
    pub struct Params {
        pub m: f64,
        pub l: f64,
    }
    pub struct Coords {
        pub x: f64,
        pub y: f64,
    }
    pub fn kinetic(p: &Params, v: &Coords) -> f64 {
        0.5 * p.m * (v.x * v.x + v.y * v.y)
    }
    pub fn constraints(p: &Params, q: &Coords) -> [f64; 2] {
        [q.x + q.y - p.l, 2.0 * (q.x + q.y - p.l)]
    }
}

/// Dependent constraints leave the multipliers undetermined: the accelerations and a
/// simulation from a state on the constraints report it, with the Jacobian's rank.
#[test]
fn dependent_constraints_are_reported_with_their_rank() {
    let model = Erased::new(doubled_line::Model::new(doubled_line::Params {
        m: 0.7,
        l: 0.9,
    }));
    let mut s = DynState::zeros(2, 0);
    s.q.copy_from_slice(&[0.25, 0.65]);
    match accelerations(&model, &s) {
        Err(biovib_core::ModelError::DependentConstraints {
            rank: 1, count: 2, ..
        }) => {}
        other => panic!("{other:?}"),
    }
    let err = simulate_dyn(&model, &[], &s.q, &s.qd, &options(1.0, 0.1, Method::Tsit45))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("dependent") && err.contains("rank 1, not 2"),
        "{err}"
    );
}
