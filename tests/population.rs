//! Population studies: every subject's frequencies equal a modal analysis of the model with
//! that subject's parameters (by the general path: equilibrium search, full decomposition),
//! for a linear, a nonlinear, a constrained and a massless model; the study is the same bit
//! for bit on one thread and on several; failing subjects are recorded, not fatal.

use biovib::analysis::{Distribution, Variation, modal_analysis, population};
use biovib::models::catalog;

fn vary(parameter: &str, distribution: &str) -> Variation {
    Variation {
        parameter: parameter.to_string(),
        distribution: distribution.parse().unwrap(),
    }
}

/// Compares subjects 0, 17 and the last with a modal analysis at their drawn values.
fn check_subjects(id: &str, variations: &[Variation], count: usize) {
    let info = catalog().find(id).unwrap().clone();
    let model = info.build(info.default_preset().unwrap()).unwrap();
    let pop = population(model.as_ref(), variations, count, 11, None, &mut |_| {}).unwrap();
    assert_eq!(pop.len(), count, "{id}");
    assert!(pop.failures.is_empty(), "{id}: {:?}", pop.failures.first());
    let names = model
        .parameters()
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>();
    let base = model.parameter_values();
    for i in [0, 17, count - 1] {
        let mut p = base.clone();
        for (v, &x) in variations.iter().zip(pop.subject_values(i)) {
            let k = names.iter().position(|n| *n == v.parameter).unwrap();
            p[k] = x;
        }
        let mut m = model.boxed_clone();
        m.set_parameter_values(&p).unwrap();
        let reference = modal_analysis(m.as_ref()).unwrap().undamped.freq_hz;
        let got = pop.subject_frequencies(i);
        assert_eq!(got.len(), reference.len(), "{id}");
        for (a, b) in got.iter().zip(&reference) {
            assert!(
                (a - b).abs() <= 1e-10 * b.abs().max(1e-6),
                "{id}, subject {i}: {a} vs {b} Hz"
            );
        }
    }
}

#[test]
fn subjects_match_a_modal_analysis_of_their_parameters() {
    // Linear (the equilibrium search skipped), nonlinear (the elbow's pendulum), constrained
    // (the rigid grip), massless (the Maxwell elements, condensed).
    check_subjects(
        "hand-arm-8dof",
        &[
            vary("k_16", "normal(41220,4000)"),
            vary("m_15", "lognormal(1.0,0.1)"),
        ],
        64,
    );
    check_subjects("elbow-2dof", &[vary("m2", "uniform(1.2,2.0)")], 40);
    check_subjects(
        "knee-sagittal",
        &[
            vary("posture", "uniform(0.2,1.2)"),
            vary("radius", "uniform(0.018,0.022)"),
        ],
        20,
    );
    check_subjects(
        "body-4dof-iso-maxwell",
        &[vary("k_2", "normal(88560,5000)")],
        40,
    );
}

#[test]
fn the_study_does_not_depend_on_the_thread_count() {
    let info = catalog().find("hand-arm-8dof").unwrap().clone();
    let model = info.build("published").unwrap();
    let v = [
        vary("k_16", "normal(41220,4000)"),
        vary("m_16", "uniform(1.4,1.8)"),
    ];
    // More subjects than one parallel block, so that blocks and threads split the work.
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| population(model.as_ref(), &v, 20_000, 5, None, &mut |_| {}).unwrap())
    };
    let one = run(1);
    let three = run(3);
    assert!(one.values == three.values);
    assert!(
        one.frequencies_hz
            .iter()
            .zip(&three.frequencies_hz)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
    // A different seed gives different subjects.
    let other = population(model.as_ref(), &v, 100, 6, None, &mut |_| {}).unwrap();
    assert_ne!(other.values[..200], one.values[..200]);
}

#[test]
fn failing_subjects_are_recorded() {
    // A normal mass with sd twice the mean: about a third of the subjects get a negative
    // mass, which has no modes; the others are computed.
    let info = catalog().find("hand-arm-8dof").unwrap().clone();
    let model = info.build("published").unwrap();
    let pop = population(
        model.as_ref(),
        &[vary("m_16", "normal(1.58,3.16)")],
        300,
        1,
        None,
        &mut |_| {},
    )
    .unwrap();
    let failed = pop.failures.len();
    assert!((60..140).contains(&failed), "{failed} failures");
    for (i, _) in &pop.failures {
        assert!(pop.subject_values(*i)[0] <= 0.0);
        assert!(pop.subject_frequencies(*i).iter().all(|f| f.is_nan()));
    }
    assert_eq!(pop.mode(0).len(), 300 - failed);
    // All failing is an error naming why.
    let all = population(
        model.as_ref(),
        &[vary("m_16", "uniform(-2,-1)")],
        10,
        1,
        None,
        &mut |_| {},
    );
    assert!(all.is_err());
    // A model without freedom has no modes to study.
    let rigid = catalog().find("elbow-2dof-rigid").unwrap().clone();
    let rigid = rigid.build("reference").unwrap();
    assert_eq!(
        population(
            rigid.as_ref(),
            &[vary("m2", "uniform(1,2)")],
            10,
            1,
            None,
            &mut |_| {}
        ),
        Err(biovib::analysis::PopulationError::NoModes)
    );
    assert!(matches!(
        "uniform(1,1)".parse::<Distribution>(),
        Err(biovib::analysis::PopulationError::Range(_))
    ));
}

#[test]
fn peaks_are_the_maxima_of_each_subjects_response() {
    use biovib::analysis::{
        PeakSearch, PeakTarget, Response, frequency_response_direct, linearize_at_equilibrium,
        output_response, sweep,
    };
    // The head transmissibility of the ISO body (coupled damping) and the elbow's hand motion
    // along the handle (an output, linearised about each subject's own equilibrium).
    for (id, target, parameter, dist) in [
        (
            "body-4dof-iso",
            PeakTarget::Coordinate(3),
            "k_1",
            "normal(201300,20000)",
        ),
        (
            "elbow-2dof",
            PeakTarget::Output(2),
            "m2",
            "uniform(1.2,2.0)",
        ),
    ] {
        let info = catalog().find(id).unwrap().clone();
        let model = info.build(info.default_preset().unwrap()).unwrap();
        let search = PeakSearch {
            input: 0,
            target,
            freq_hz: sweep(0.5, 60.0, 120, true).unwrap(),
        };
        let v = [vary(parameter, dist)];
        let pop = population(model.as_ref(), &v, 6, 3, Some(&search), &mut |_| {}).unwrap();
        assert_eq!(pop.peaks.len(), 6);
        let k = model
            .parameters()
            .iter()
            .position(|p| *p == parameter)
            .unwrap();
        for i in 0..6 {
            let (f, h) = pop.peaks[i];
            let mut p = model.parameter_values();
            p[k] = pop.subject_values(i)[0];
            let mut m = model.boxed_clone();
            m.set_parameter_values(&p).unwrap();
            let (s, lin) = linearize_at_equilibrium(m.as_ref()).unwrap();
            let response = match target {
                PeakTarget::Coordinate(j) => Response::Transmissibility(j),
                PeakTarget::Output(j) => output_response(m.as_ref(), &s, j, 0).unwrap(),
                _ => unreachable!(),
            };
            // No frequency within ±1 % (2001 points) has a larger response, and the best of
            // them is within a grid step of the peak found.
            let grid: Vec<f64> = (0..=2000)
                .map(|j| f * (0.99 + 0.02 * j as f64 / 2000.0))
                .collect();
            let dense = frequency_response_direct(&lin, 0, &response, &grid).unwrap();
            let mags = dense.magnitude();
            let (jbest, best) =
                mags.iter().enumerate().fold(
                    (0, 0.0f64),
                    |(jb, b), (j, &x)| if x > b { (j, x) } else { (jb, b) },
                );
            assert!(best <= h * (1.0 + 1e-12), "{id} subject {i}: {best} > {h}");
            assert!(
                (grid[jbest] / f - 1.0).abs() <= 2e-5,
                "{id} subject {i}: {} vs {f}",
                grid[jbest]
            );
            assert!(f > 0.5 && f < 60.0, "{id}: a peak inside the grid, {f} Hz");
        }
    }
}
