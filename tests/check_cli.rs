//! Issue 4: `skyhook check` on the shipped specs (exit 0) and on a spec whose thresholds its gains
//! cannot meet (exit 1, naming the margin, the channel and the speed); the LQR guarantee on the
//! vehicle models; `skyhook bode` output files.
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_skyhook"))
}

#[test]
fn shipped_specs_pass_their_checks() {
    for m in ["sasaki-pneumatic", "sasaki-hydraulic", "amcoach-lateral"] {
        let o = bin()
            .args(["check", &format!("models/{m}.json")])
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{m}:\n{out}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.contains("PASS"), "{out}");
    }
}

#[test]
fn impossible_thresholds_fail_with_margin_channel_and_speed() {
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("models/sasaki-pneumatic.spec.json").unwrap(),
    )
    .unwrap();
    // a phase margin of 89.9° cannot be met by these gains (their worst channel has about 68°)
    v["check"]["phase_margin"]["value"] = serde_json::json!(89.9);
    v["model"] = serde_json::json!(std::fs::canonicalize("models/sasaki-pneumatic.json").unwrap());
    let spec = dir.path().join("strict.spec.json");
    std::fs::write(&spec, serde_json::to_string(&v).unwrap()).unwrap();
    let o = bin()
        .args(["check", "models/sasaki-pneumatic.json", "--spec"])
        .arg(&spec)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("FAIL") && out.contains("phase_margin in channel act.left.duty at 10.00 m/s"),
        "{out}"
    );
    let j = bin()
        .args(["check", "models/sasaki-pneumatic.json", "--json", "--spec"])
        .arg(&spec)
        .output()
        .unwrap();
    assert_eq!(j.status.code(), Some(1));
    let r: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap();
    assert_eq!(r["passed"], false);
    let f = &r["report"]["failures"][0];
    assert_eq!(f["margin"], "phase_margin");
    assert!(f["channel"].as_str().unwrap().starts_with("act."));
    assert!(f["speed"].as_f64().unwrap() > 0.0);
}

/// The LQR guarantee (Safonov & Athans 1977) on the 17-state vehicle models: state feedback with
/// diagonal R and no added delay gives every channel a phase margin ≥ 60°, an infinite upward gain
/// margin and a downward gain margin of at least 1/2 (6.02 dB) — at the design speed, where the
/// gain is optimal. (R is diagonal in these specs: no weighted output has input feedthrough in
/// the pneumatic model; the hydraulic model's acceleration outputs are not weighted.)
#[test]
fn lqr_guarantee_holds_on_the_vehicles() {
    for m in ["sasaki-pneumatic", "sasaki-hydraulic"] {
        let spec = skyhook::model::spec::load_spec(format!("models/{m}.spec.json")).unwrap();
        let s = skyhook::synth::synthesize(&spec).unwrap();
        let r = &s.problem.r;
        for i in 0..r.nrows() {
            for j in 0..r.ncols() {
                if i != j {
                    assert_eq!(r[(i, j)], 0.0, "{m}: R not diagonal");
                }
            }
        }
        let res = skyhook::analysis::vehicle::evaluate(
            &s.problem.ss,
            &s.care.k,
            None,
            &Default::default(),
        )
        .unwrap();
        for c in &res.channel_summary {
            // margins are refined to near machine precision; 1e-6 deg / dB absorbs the refinement
            assert!(
                c.phase_deg.is_none_or(|p| p >= 60.0 - 1e-6),
                "{m} {}: PM {:?}",
                c.channel,
                c.phase_deg
            );
            assert!(
                c.gain_up_db.is_none(),
                "{m} {}: finite upward GM {:?}",
                c.channel,
                c.gain_up_db
            );
            assert!(
                c.gain_down_db
                    .is_none_or(|g| g >= 20.0 * 2f64.log10() - 1e-6),
                "{m} {}: GM down {:?}",
                c.channel,
                c.gain_down_db
            );
        }
        assert!(
            res.min_return_difference.unwrap() >= 1.0 - 1e-3,
            "{m}: σmin(I+L) = {:?}",
            res.min_return_difference
        );
    }
}

#[test]
fn bode_writes_the_five_figures() {
    let dir = tempfile::tempdir().unwrap();
    let o = bin()
        .args([
            "bode",
            "models/sasaki-pneumatic.json",
            "--points",
            "120",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    for fig in ["fig09", "fig10", "fig11", "fig12", "fig13"] {
        for ext in ["svg", "png", "csv", "json"] {
            assert!(
                names.iter().any(|n| n.starts_with(fig) && n.ends_with(ext)),
                "{fig}.{ext} missing in {names:?}"
            );
        }
    }
}
