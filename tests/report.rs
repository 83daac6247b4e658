//! `biovib report`: the page's structure — every model's section, every image present and
//! non-empty, every published value shown with its comparison — and whole replacement.

use std::process::Command;

use serde_json::Value;

fn report(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_biovib"))
        .args(["report", "--out", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn the_report_covers_every_model() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path();
    let out = base.join("report");
    let run = report(&out, &[]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let line = String::from_utf8(run.stdout).unwrap();
    assert_eq!(line.lines().count(), 1);
    assert!(line.contains("index.html"));
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for info in models::catalog().iter() {
        assert!(
            html.contains(&format!("<section id=\"{}\">", info.id)),
            "{}",
            info.id
        );
    }
    // Every image referenced is there and non-empty, and every file is referenced.
    let images: Vec<&str> = html
        .split("<img src=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap())
        .collect();
    // Five per model (modes, transmissibility, apparent mass, time history, the weighted
    // exposure path); a model without freedom has no modes but its multipliers; a comparison
    // adds one.
    let per_model = |id: &str| {
        let count = |name: &str| {
            images
                .iter()
                .filter(|i| **i == format!("{id}-{name}.svg"))
                .count()
        };
        [
            "modes",
            "transmissibility",
            "apparent-mass",
            "time",
            "weighted",
            "multipliers",
            "compared",
            "path-forces",
            "path-pose",
            "path-rotations",
            "path-frequencies",
            "path-response",
            "ligament-law",
        ]
        .map(count)
    };
    assert_eq!(
        per_model("elbow-2dof"),
        [1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0]
    );
    assert_eq!(
        per_model("elbow-2dof-rigid"),
        [0, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0]
    );
    assert_eq!(
        per_model("body-4dof-iso-maxwell"),
        [1, 1, 1, 1, 1, 0, 1, 0, 0, 0, 0, 0, 0]
    );
    // The knees: no exposure (no standard weights a knee's vibration), their contacts'
    // multipliers, and the passive flexion (the sagittal knee's only rotation is the
    // prescribed flexion).
    assert_eq!(
        per_model("knee-sagittal"),
        [1, 1, 1, 1, 0, 1, 0, 1, 1, 0, 1, 1, 1]
    );
    assert_eq!(
        per_model("knee-3d"),
        [1, 1, 1, 1, 0, 1, 0, 1, 1, 1, 1, 1, 1]
    );
    assert_eq!(
        images.len(),
        5 * (models::catalog().len() - 2) + 1 + 10 + 11
    );
    // The knees' tables along the flexion, with the contact forces.
    assert!(html.contains("Equilibria along posture"));
    // Every model's exposure: the simulated history's a_w within 1 % of the steady state's
    // |W·H| × 1 m/s² (the weighting filter starts from rest).
    for info in models::catalog().iter().filter(|i| i.exposure.is_some()) {
        let section = html
            .split(&format!("<section id=\"{}\">", info.id))
            .nth(1)
            .unwrap()
            .split("</section>")
            .next()
            .unwrap();
        let value = |label: &str| -> f64 {
            let after = section
                .split(label)
                .nth(1)
                .unwrap_or_else(|| panic!("{}: {label}", info.id));
            let cell = after.split("<td>").nth(1).unwrap();
            cell.split(' ').next().unwrap().parse().unwrap()
        };
        let (steady, simulated) = (
            value("weighted r.m.s. in steady state"),
            value("a_w of the simulated history"),
        );
        assert!(
            (simulated - steady).abs() < 0.01 * steady,
            "{}: {simulated} against {steady}",
            info.id
        );
    }
    for img in &images {
        let svg = std::fs::read_to_string(out.join(img)).unwrap();
        assert!(svg.starts_with("<svg") && svg.len() > 1000, "{img}");
    }
    // The images, the page and the manifest that marks the directory as a report.
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), images.len() + 2);
    assert!(out.join("biovib-report.json").is_file());
    // Every published value is shown, with its comparison.
    let tables: Value = serde_json::from_str(models::SEED_TABLES_JSON).unwrap();
    for (id, t) in tables["models"].as_object().unwrap() {
        let section = html
            .split(&format!("<section id=\"{id}\">"))
            .nth(1)
            .unwrap()
            .split("</section>")
            .next()
            .unwrap();
        for key in ["omega_rad_s", "freq_hz"] {
            for v in t[key].as_array().unwrap() {
                assert!(section.contains(&format!("<td>{v}</td>")), "{id} {key} {v}");
            }
        }
        assert!(
            !section.contains("NO ("),
            "{id}: a published value is not reproduced"
        );
    }
    assert_eq!(html.matches("reproduced digit for digit").count(), 3);
    // A file the report did not write is never destroyed: the run is refused, nothing changes.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let run = report(&out, &["--models", "elbow-2dof,body-4dof-iso"]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("notes.txt"));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(out.join("index.html").exists());
    std::fs::remove_file(out.join("notes.txt")).unwrap();
    // An earlier report is replaced whole, leaving nothing else behind.
    let run = report(&out, &["--models", "elbow-2dof,body-4dof-iso"]);
    assert!(run.status.success());
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 2 * 5 + 2);
    assert_eq!(
        std::fs::read_dir(base).unwrap().count(),
        1,
        "no temporary directories left"
    );
    let bad = report(&out, &["--models", "nope"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        out.join("index.html").exists(),
        "a failed run keeps the old report"
    );
}
