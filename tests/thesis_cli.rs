//! The `simulate`, `fit-disturbance`, `sweep` and `step-test` subcommands end to end, and the
//! rejection of bad case files (file, JSON path and value named; exit code 2; nothing written).
use std::process::Command;

fn skyhook() -> Command {
    Command::new(env!("CARGO_BIN_EXE_skyhook"))
}

#[test]
fn simulate_prints_json_and_writes_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = skyhook()
        .args([
            "simulate",
            "models/cases/active-baseline.json",
            "--json",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let m = &v["metrics"];
    for key in [
        "rms_accel_g",
        "rms_stroke_in",
        "peak_accel_g",
        "peak_stroke_in",
        "air_flow_scfm",
    ] {
        assert!(
            m[key].as_f64().is_some_and(|x| x.is_finite() && x > 0.0),
            "{key}: {}",
            m[key]
        );
    }
    for f in [
        "acceleration.svg",
        "acceleration.png",
        "psd.svg",
        "psd.png",
        "stroke.svg",
        "force.png",
        "trace.csv",
        "metrics.json",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
}

fn bad_case(mutate: impl Fn(&mut serde_json::Value), expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("models/cases/active-baseline.json").unwrap(),
    )
    .unwrap();
    let cases = std::fs::canonicalize("models/cases").unwrap();
    v["vehicle"] = cases
        .join("../amcoach-lateral.json")
        .display()
        .to_string()
        .into();
    v["disturbance"] = cases
        .join("thesis-disturbance.json")
        .display()
        .to_string()
        .into();
    mutate(&mut v);
    let file = dir.path().join("bad.json");
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    let outdir = dir.path().join("out");
    let out = skyhook()
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(&outdir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.json"), "file not named: {err}");
    for e in expect {
        assert!(err.contains(e), "`{e}` not in: {err}");
    }
    assert!(!outdir.exists(), "output written for a bad case");
}

#[test]
fn rejects_negative_step() {
    bad_case(
        |v| v["run"]["step"]["value"] = (-1.0).into(),
        &["run.step.value", "-1"],
    );
}

#[test]
fn rejects_wrong_unit() {
    bad_case(
        |v| v["controller"]["k1"]["unit"] = "lbf*s^2/in".into(),
        &["controller.k1.unit", "lbf*s^2/in"],
    );
}

#[test]
fn rejects_unknown_field() {
    bad_case(|v| v["hardware"]["bor"] = 1.0.into(), &["hardware", "bor"]);
}

#[test]
fn rejects_unknown_controller() {
    bad_case(
        |v| v["controller"]["kind"] = "pid".into(),
        &["controller", "pid"],
    );
}

#[test]
fn rejects_on_off_without_hardware() {
    bad_case(
        |v| {
            v.as_object_mut().unwrap().remove("hardware");
        },
        &["hardware"],
    );
}

#[test]
fn step_test_writes_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = skyhook()
        .args(["step-test", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success());
    for f in [
        "filling.svg",
        "filling.png",
        "exhausting.svg",
        "step-test.csv",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
}

#[test]
fn sweep_one_study_runs() {
    // a small budget: the command's plumbing, not the optimum
    let dir = tempfile::tempdir().unwrap();
    let out = skyhook()
        .args([
            "sweep",
            "models/cases/active-baseline.json",
            "--study",
            "orifice-area",
            "--evaluations",
            "8",
            "--json",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pts = v["studies"][0]["points"].as_array().unwrap();
    assert_eq!(pts.len(), 5);
    assert!(dir.path().join("orifice-area.csv").is_file());
    assert!(dir.path().join("orifice-area-flow.png").is_file());
}
