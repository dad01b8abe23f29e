//! Issue 2: `skyhook model` end to end — export dimensions, and bad model files (one test per
//! rejection rule): clear error naming the file and the JSON path, exit code 2, no output file.
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_skyhook"))
}

fn base() -> Value {
    serde_json::from_str(&std::fs::read_to_string("models/sasaki-pneumatic.json").unwrap()).unwrap()
}

struct Run {
    code: i32,
    stderr: String,
    export: PathBuf,
    file: PathBuf,
    _dir: tempfile::TempDir,
}

fn run_text(text: &str) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad-vehicle.json");
    std::fs::write(&file, text).unwrap();
    let export = dir.path().join("out").join("ss.json");
    let o = bin()
        .arg("model")
        .arg(&file)
        .arg("--export")
        .arg(&export)
        .output()
        .unwrap();
    Run {
        code: o.status.code().unwrap_or(-1),
        stderr: String::from_utf8_lossy(&o.stderr).into(),
        export,
        file,
        _dir: dir,
    }
}

fn run_value(v: &Value) -> Run {
    run_text(&serde_json::to_string_pretty(v).unwrap())
}

/// Exit code 2, no export written, and the message names the file and the JSON path.
fn assert_rejected(r: &Run, path_fragment: &str, what: &str) {
    assert_eq!(r.code, 2, "exit code; stderr: {}", r.stderr);
    assert!(
        !r.export.exists(),
        "an output file was written despite the error"
    );
    assert!(
        !Path::new(&r.export).parent().unwrap().exists()
            || std::fs::read_dir(r.export.parent().unwrap())
                .unwrap()
                .next()
                .is_none()
    );
    let name = r.file.file_name().unwrap().to_string_lossy().to_string();
    assert!(
        r.stderr.contains(&name),
        "message does not name the file: {}",
        r.stderr
    );
    assert!(
        r.stderr.contains(path_fragment),
        "message does not name `{path_fragment}`: {}",
        r.stderr
    );
    assert!(
        r.stderr.to_lowercase().contains(what),
        "message does not say `{what}`: {}",
        r.stderr
    );
}

#[test]
fn export_has_the_papers_dimensions() {
    let dir = tempfile::tempdir().unwrap();
    for (file, act, b_cols) in [
        ("models/sasaki-pneumatic.json", "6", 6),
        ("models/sasaki-pneumatic.json", "3", 3),
        ("models/sasaki-hydraulic.json", "6", 3),
    ] {
        let out = dir.path().join(format!("ss-{act}-{b_cols}.json"));
        let o = bin()
            .args(["model", file, "--actuators", act, "--export"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let shape = |k: &str| {
            let rows = v[k].as_array().unwrap();
            (rows.len(), rows[0].as_array().unwrap().len())
        };
        assert_eq!(shape("A"), (17, 17), "{file}");
        assert_eq!(shape("B"), (17, b_cols), "{file} --actuators {act}");
        assert_eq!(shape("D"), (17, 5), "{file}");
        assert_eq!(v["states"].as_array().unwrap().len(), 17);
        assert_eq!(v["disturbances"][2]["name"], "track.y0");
        // deterministic: a second export is byte-identical
        let out2 = dir.path().join("again.json");
        bin()
            .args(["model", file, "--actuators", act, "--export"])
            .arg(&out2)
            .output()
            .unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&out2).unwrap());
    }
}

#[test]
fn missing_field() {
    let mut v = base();
    v["bodies"][0].as_object_mut().unwrap().remove("cog");
    assert_rejected(&run_value(&v), "bodies[0]", "missing field `cog`");
}

#[test]
fn unknown_field() {
    let mut v = base();
    v["elements"][1]["stifness"] = serde_json::json!(1.0);
    assert_rejected(&run_value(&v), "elements[1]", "unknown field `stifness`");
}

#[test]
fn wrong_type() {
    let mut v = base();
    v["bodies"][1]["dofs"][0]["inertia"]["value"] = serde_json::json!("2615 kg");
    assert_rejected(
        &run_value(&v),
        "bodies[1].dofs[0].inertia.value",
        "invalid type",
    );
}

#[test]
fn non_positive_mass() {
    let mut v = base();
    v["bodies"][0]["dofs"][0]["inertia"]["value"] = serde_json::json!(0.0);
    assert_rejected(
        &run_value(&v),
        "bodies[0].dofs[0].inertia",
        "must be positive",
    );
}

#[test]
fn negative_inertia() {
    let mut v = base();
    v["bodies"][1]["dofs"][3]["inertia"]["value"] = serde_json::json!(-11248.0);
    assert_rejected(
        &run_value(&v),
        "bodies[1].dofs[3].inertia",
        "must be positive",
    );
}

#[test]
fn nan_value() {
    // JSON has no NaN; a file that writes one is malformed at that value.
    let text = std::fs::read_to_string("models/sasaki-pneumatic.json")
        .unwrap()
        .replacen("430000.0", "NaN", 1);
    let r = run_text(&text);
    assert_rejected(&r, "elements[0].stiffness", "expected value");
}

#[test]
fn overflowing_number() {
    let text = std::fs::read_to_string("models/sasaki-pneumatic.json")
        .unwrap()
        .replacen("430000.0", "1e999", 1);
    assert_rejected(&run_text(&text), "elements[0].stiffness", "out of range");
}

#[test]
fn zero_speed() {
    let mut v = base();
    v["speed"]["design"]["value"] = serde_json::json!(0.0);
    assert_rejected(&run_value(&v), "speed.design", "must be positive");
}

#[test]
fn negative_speed() {
    let mut v = base();
    v["speed"]["min"]["value"] = serde_json::json!(-5.0);
    assert_rejected(&run_value(&v), "speed.min", "must be positive");
}

#[test]
fn element_on_unknown_body() {
    let mut v = base();
    v["elements"][0]["body_b"] = serde_json::json!("carbodyy");
    assert_rejected(
        &run_value(&v),
        "elements[0].body_b",
        "unknown body \"carbodyy\"",
    );
}

#[test]
fn duplicate_name() {
    let mut v = base();
    let name = v["elements"][0]["name"].clone();
    v["elements"][1]["name"] = name;
    assert_rejected(&run_value(&v), "elements[1].name", "duplicate element name");
}

#[test]
fn wrong_unit() {
    let mut v = base();
    v["elements"][0]["stiffness"]["unit"] = serde_json::json!("lb/ft");
    assert_rejected(
        &run_value(&v),
        "elements[0].stiffness.unit",
        "\"n/m\" (si) expected",
    );
}

#[test]
fn missing_file() {
    let o = bin()
        .args(["model", "models/no-such-vehicle.json"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-vehicle.json"));
}

#[test]
fn bad_speed_argument() {
    let o = bin()
        .args(["model", "models/sasaki-pneumatic.json", "--speed", "-3"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("speed"));
}
