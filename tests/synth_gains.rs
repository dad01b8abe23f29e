//! Issue 3: LQR synthesis from the shipped specs, gain files (determinism, hashes, C header) and
//! bad spec input.
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_skyhook"))
}

/// The 17-state Sasaki gains: CARE and DARE certificates meet the residual goal ≤ 1e-13 (issue 3),
/// the reported poles are stable (continuous: Re < 0; sampled: |z| < 1) and equal eig(A − BK).
#[test]
fn sasaki_gains_have_certificates() {
    for m in ["sasaki-pneumatic", "sasaki-hydraulic", "amcoach-lateral"] {
        let spec = skyhook::model::spec::load_spec(format!("models/{m}.spec.json")).unwrap();
        let s = skyhook::synth::synthesize(&spec).unwrap();
        let c = &s.care.certificate;
        assert!(
            c.relative_residual <= 1e-13,
            "{m}: CARE residual {}",
            c.relative_residual
        );
        assert!(s.care.closed_loop_eigenvalues.iter().all(|p| p.0 < 0.0));
        // poles = eig(A − BK), compared after sorting, to a tolerance from ‖A − BK‖·n·ε·cond
        let (a, b, k) = (&s.problem.ss.a, &s.problem.ss.b, &s.care.k);
        let acl = a - b * k;
        let mut ev: Vec<(f64, f64)> = acl
            .eigenvalues()
            .unwrap()
            .iter()
            .map(|z| (z.re, z.im))
            .collect();
        ev.sort_by(|x, y| x.partial_cmp(y).unwrap());
        let mut rep = s.care.closed_loop_eigenvalues.clone();
        rep.sort_by(|x, y| x.partial_cmp(y).unwrap());
        let scale = acl.norm_l2();
        for (x, y) in ev.iter().zip(&rep) {
            let d = ((x.0 - y.0).powi(2) + (x.1 - y.1).powi(2)).sqrt();
            assert!(d <= 1e-6 * scale, "{m}: pole {x:?} vs reported {y:?}");
        }
        if let Some(d) = &s.sampled {
            assert!(
                d.solution.certificate.relative_residual <= 1e-13,
                "{m}: DARE residual {}",
                d.solution.certificate.relative_residual
            );
            assert!(d
                .solution
                .closed_loop_eigenvalues
                .iter()
                .all(|&(re, im)| (re * re + im * im).sqrt() < 1.0));
        }
    }
}

/// Balancing is exact: solving in balanced coordinates and mapping back satisfies the CARE of
/// the original problem (residual measured on the unscaled matrices).
#[test]
fn balanced_solution_solves_the_original_care() {
    let spec = skyhook::model::spec::load_spec("models/sasaki-pneumatic.spec.json").unwrap();
    let s = skyhook::synth::synthesize(&spec).unwrap();
    let p = &s.problem;
    let r = skyhook::control::care_relative_residual(
        p.ss.a.as_ref(),
        p.ss.b.as_ref(),
        p.q.as_ref(),
        p.r.as_ref(),
        Some(p.n.as_ref()),
        s.care.x.as_ref(),
    );
    let r = r.unwrap();
    // balanced by powers of two: rounding only, so the residual stays at the level of ε·cond
    assert!(r < 1e-9, "unscaled relative residual {r}");
}

#[test]
fn gain_files_are_deterministic_and_carry_hashes() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.json");
    let b = dir.path().join("b.json");
    for out in [&a, &b] {
        let o = bin()
            .args(["synth", "models/sasaki-pneumatic.json", "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "same inputs must give the same bytes"
    );
    let g = skyhook::report::gains::GainFile::load(&a).unwrap();
    let want =
        skyhook::report::gains::sha256_hex(&std::fs::read("models/sasaki-pneumatic.json").unwrap());
    assert_eq!(g.model.sha256, want);
    assert_eq!(g.model.file, "sasaki-pneumatic.json");
    assert_eq!(g.spec.file, "sasaki-pneumatic.spec.json");
    assert_eq!((g.k.len(), g.k[0].len()), (3, 17));
    let d = g
        .discrete
        .as_ref()
        .expect("the pneumatic spec has a control period");
    assert!((d.period - 0.05 / 3.0).abs() < 1e-12);
    // the C header carries the same numbers
    let h = dir.path().join("g.h");
    let o = bin()
        .args([
            "synth",
            "models/sasaki-pneumatic.json",
            "--format",
            "c",
            "--out",
        ])
        .arg(&h)
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = std::fs::read_to_string(&h).unwrap();
    assert!(text.contains(&g.model.sha256));
    assert!(text.contains("static const double SKYHOOK_K[3][17]"));
    assert!(text.contains("static const double SKYHOOK_KD[3][17]"));
    let first = format!("{:.16e}", g.k[0][0]);
    assert!(text.contains(&first), "K[0][0] = {first} not in the header");
    // every number of K appears in the header and parses back to the same double
    let body =
        &text[text.find("SKYHOOK_K[3][17]").unwrap()..text.find("SKYHOOK_PERIOD_S").unwrap()];
    let nums: Vec<f64> = body
        .split(|c: char| c == '{' || c == '}' || c == ',' || c.is_whitespace())
        .filter_map(|t| t.parse::<f64>().ok())
        .collect();
    let flat: Vec<f64> = g.k.iter().flatten().copied().collect();
    assert_eq!(nums, flat, "header K differs from JSON K");
}

#[test]
fn bad_spec_unknown_signal_is_rejected_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("models/sasaki-pneumatic.spec.json").unwrap(),
    )
    .unwrap();
    v["outputs"][0]["signal"] = serde_json::json!("carbody.zz.vel");
    let spec = dir.path().join("bad.spec.json");
    std::fs::write(&spec, serde_json::to_string(&v).unwrap()).unwrap();
    let out = dir.path().join("gains.json");
    let o = bin()
        .args(["synth", "models/sasaki-pneumatic.json", "--spec"])
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.spec.json")
            && err.contains("outputs[0].signal")
            && err.contains("carbody.zz.vel"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn bad_spec_missing_input_weight() {
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("models/sasaki-pneumatic.spec.json").unwrap(),
    )
    .unwrap();
    v["inputs"].as_array_mut().unwrap().pop();
    let spec = dir.path().join("noinput.spec.json");
    std::fs::write(&spec, serde_json::to_string(&v).unwrap()).unwrap();
    let o = bin()
        .args(["synth", "models/sasaki-pneumatic.json", "--spec"])
        .arg(&spec)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("act.lateral.duty") && err.contains("positive definite"),
        "{err}"
    );
}
