//! `skyhook care` / `skyhook dare` end to end on the real binary.
use std::path::Path;
use std::process::Command;

fn run(sub: &str, input: &Path, output: Option<&Path>) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_skyhook"));
    c.arg(sub).arg("--input").arg(input);
    if let Some(o) = output {
        c.arg("--output").arg(o);
    }
    c.output().unwrap()
}

fn bad_case(sub: &str, name: &str, json: &str, must_mention: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join(format!("{name}.json"));
    std::fs::write(&input, json).unwrap();
    let out = dir.path().join("out.json");
    let o = run(sub, &input, Some(&out));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: {err}");
    assert!(
        err.contains(&format!("{name}.json")),
        "{name}: message does not name the file: {err}"
    );
    for m in must_mention {
        assert!(err.contains(m), "{name}: message lacks {m:?}: {err}");
    }
    assert!(!out.exists(), "{name}: output file created on failure");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "{name}: stray files"
    );
}

#[test]
fn bad_problem_files_exit_2_and_name_the_field() {
    let r = r#""R": [[1]]"#;
    bad_case(
        "care",
        "missing",
        &format!(r#"{{"A": [[0,1],[0,0]], "Q": [[1,0],[0,1]], {r}}}"#),
        &["B"],
    );
    bad_case(
        "care",
        "ragged",
        &format!(r#"{{"A": [[0,1],[0]], "B": [[0],[1]], "Q": [[1,0],[0,1]], {r}}}"#),
        &["A", "ragged"],
    );
    // JSON has no NaN: a literal NaN is a parse error at its position inside field Q
    bad_case(
        "care",
        "nan",
        &format!(r#"{{"A": [[0,1],[0,0]], "B": [[0],[1]], "Q": [[NaN,0],[0,1]], {r}}}"#),
        &["Q"],
    );
    bad_case(
        "care",
        "nonsquare",
        &format!(r#"{{"A": [[0,1,0],[0,0,1]], "B": [[0],[1]], "Q": [[1,0],[0,1]], {r}}}"#),
        &["A"],
    );
    bad_case(
        "dare",
        "brows",
        &format!(r#"{{"A": [[0,1],[0,0]], "B": [[0],[1],[2]], "Q": [[1,0],[0,1]], {r}}}"#),
        &["B", "3×1"],
    );
    bad_case(
        "care",
        "rindef",
        r#"{"A": [[0,1],[0,0]], "B": [[0],[1]], "Q": [[1,0],[0,1]], "R": [[-1]]}"#,
        &["R", "positive definite"],
    );
    bad_case(
        "care",
        "unstab",
        &format!(r#"{{"A": [[1,0],[0,-1]], "B": [[0],[1]], "Q": [[1,0],[0,1]], {r}}}"#),
        &["stabilisable", "λ = 1"],
    );
    bad_case(
        "care",
        "unknown",
        &format!(r#"{{"A": [[0,1],[0,0]], "B": [[0],[1]], "Q": [[1,0],[0,1]], "S": [[1]], {r}}}"#),
        &["S"],
    );
    bad_case("care", "notjson", "A = 1", &[]);
}

#[test]
fn good_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("p.json");
    std::fs::write(
        &input,
        r#"{"A": [[0,1],[0,0]], "B": [[0],[1]], "Q": [[1,0],[0,2]], "R": [[1]]}"#,
    )
    .unwrap();
    let out = dir.path().join("sub/out.json");
    let o = run("care", &input, Some(&out));
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    // CAREX 1: X = [[2, 1], [1, 2]], K = [1, 2]; condition ≈ 15, so 1e3·ε is generous yet honest
    let x = &v["X"];
    let xe = [[2.0, 1.0], [1.0, 2.0]];
    for i in 0..2 {
        for j in 0..2 {
            let got = x[i][j].as_f64().unwrap();
            assert!(
                (got - xe[i][j]).abs() <= 1e3 * f64::EPSILON,
                "X[{i}][{j}] = {got}"
            );
        }
    }
    assert!((v["K"][0][1].as_f64().unwrap() - 2.0).abs() <= 1e3 * f64::EPSILON);
    let ev = v["closed_loop_eigenvalues"].as_array().unwrap();
    assert_eq!(ev.len(), 2);
    for z in ev {
        assert!((z[0].as_f64().unwrap() + 1.0).abs() < 1e-7 && z[1].as_f64().unwrap().abs() < 1e-7);
    }
    assert!(v["residual"].as_f64().unwrap() <= 10.0 * 2.0 * f64::EPSILON);
    // stdout form is byte-identical to the file
    let o2 = run("care", &input, None);
    assert_eq!(o2.status.code(), Some(0));
    assert_eq!(
        String::from_utf8_lossy(&o2.stdout),
        std::fs::read_to_string(&out).unwrap()
    );
    // DARE on the same file
    let o3 = run("dare", &input, None);
    assert_eq!(
        o3.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o3.stderr)
    );
    let v3: serde_json::Value = serde_json::from_slice(&o3.stdout).unwrap();
    assert_eq!(v3["equation"], "dare");
}
