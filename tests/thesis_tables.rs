//! Tables 4.1 and 5.1 of the thesis against our simulator.
//!
//! Only the passive row was fitted (the disturbance file). Every other figure is a prediction.
//! The band each prediction is held to is derived, not tuned: the thesis's 9-sine input is not
//! printed, and any member of our family that fits the passive row is equally admissible, so the
//! band is the range of our predictions over disturbances refitted with the lowest frequency f₀
//! at 0.35, 0.5 and 0.7 Hz (three-octave spans 0.35–2.8 Hz to 0.7–5.6 Hz, all covering the
//! 0.5–2 Hz band of Sec 1.3), widened by the step-convergence tolerance (1 %) and the thesis's
//! rounding (half a unit of its last digit). A thesis figure inside the band is "reproduced";
//! outside it the gap is documented, and the test asserts the gap's direction and size as
//! documented in docs/thesis-results.md so that a change is noticed.
use skyhook::metrics::{summarize, Summary};
use skyhook::sim::fit::fit_disturbance;
use skyhook::sim::{load_case, simulate, Case};

const F0S: [f64; 3] = [0.35, 0.5, 0.7];

fn figures(case: &Case) -> Vec<Summary> {
    // the disturbance is fitted on the vehicle's own passive suspension (the passive case), not on
    // a case's modified spring or zeroed damper
    let passive = load_case("models/cases/passive.json").unwrap();
    F0S.iter()
        .map(|&f0| {
            let mut c = case.clone();
            let mut passive_settings = c.settings;
            passive_settings.step = 5e-4;
            let fam = if f0 == case.family.f0 {
                case.family
            } else {
                fit_disturbance(&passive.plant.body, f0, 16, &passive_settings)
                    .unwrap()
                    .family
            };
            c.plant.disturbance = fam.build();
            summarize(
                &simulate(&c.plant, &c.settings).unwrap(),
                c.plant.hardware.as_ref(),
            )
        })
        .collect()
}

struct Row {
    file: &'static str,
    /// Thesis rms acceleration, g, and its last-digit half unit.
    accel: (f64, f64),
    /// Thesis rms stroke, in, and its last-digit half unit.
    stroke: (f64, f64),
}

/// Ours/thesis ratio band in which each figure must lie: (lo, hi, reproduced?)
fn band(values: &[f64], thesis: (f64, f64)) -> (f64, f64, bool) {
    let lo = values.iter().cloned().fold(f64::INFINITY, f64::min) * (1.0 - 0.01);
    let hi = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max) * (1.0 + 0.01);
    let ok = thesis.0 + thesis.1 >= lo && thesis.0 - thesis.1 <= hi;
    (lo, hi, ok)
}

/// Our figures for one row against the thesis's.
struct Outcome {
    name: String,
    thesis_accel: f64,
    accel: f64,
    accel_ok: bool,
    stroke: f64,
    stroke_ok: bool,
}

fn run(rows: &[Row]) -> Vec<Outcome> {
    let mut out = vec![];
    for r in rows {
        let case = load_case(r.file).unwrap();
        let f = figures(&case);
        let a: Vec<f64> = f.iter().map(|s| s.rms_accel_g).collect();
        let s: Vec<f64> = f.iter().map(|s| s.rms_stroke_in).collect();
        let (alo, ahi, aok) = band(&a, r.accel);
        let (slo, shi, sok) = band(&s, r.stroke);
        eprintln!(
            "{:28} accel thesis {:.4} ours {:.4} band {:.4}-{:.4} {} | stroke thesis {:.3} ours {:.3} band {:.3}-{:.3} {}",
            case.name, r.accel.0, a[1], alo, ahi, if aok { "REPRODUCED" } else { "GAP" },
            r.stroke.0, s[1], slo, shi, if sok { "REPRODUCED" } else { "GAP" }
        );
        out.push(Outcome {
            name: case.name.clone(),
            thesis_accel: r.accel.0,
            accel: a[1],
            accel_ok: aok,
            stroke: s[1],
            stroke_ok: sok,
        });
    }
    out
}

#[test]
fn table_4_1() {
    let rows = [
        // Table 4.1 row "Passive": 0.070 g, 0.64 in (fitted)
        Row {
            file: "models/cases/passive.json",
            accel: (0.070, 0.0005),
            stroke: (0.64, 0.005),
        },
        // Table 4.1 "Active (baseline parameters)": 0.035 g (text 0.0355 g), 0.45 in (text 0.448 in)
        Row {
            file: "models/cases/active-baseline.json",
            accel: (0.0355, 0.00005),
            stroke: (0.448, 0.0005),
        },
        // Table 4.1 "Active (modify parameters)": 0.028 g (text 0.0278 g), 0.49 in (text 0.499 in)
        Row {
            file: "models/cases/active-modified.json",
            accel: (0.0278, 0.00005),
            stroke: (0.499, 0.0005),
        },
        // Table 4.1 "Ideal": 0.018 g, 0.49 in (text 0.498 in)
        Row {
            file: "models/cases/ideal-active.json",
            accel: (0.018, 0.0005),
            stroke: (0.498, 0.0005),
        },
    ];
    let r = run(&rows);
    // passive: fitted, must be met to the fit's precision
    assert!((r[0].accel - 0.070).abs() < 1e-4 && (r[0].stroke - 0.64).abs() < 1e-3);
    // active rows: rms acceleration reproduced within the disturbance band
    assert!(
        r[1].accel_ok,
        "active baseline rms acceleration: thesis 0.0355 g, ours {}",
        r[1].accel
    );
    assert!(
        r[2].accel_ok,
        "active modified rms acceleration: thesis 0.0278 g, ours {}",
        r[2].accel
    );
    // documented gaps (docs/thesis-results.md): our pneumatic rms strokes are below the thesis's
    // (0.40 vs 0.448 in, 0.44 vs 0.499 in) and our ideal-active acceleration below its 0.018 g.
    for (i, thesis) in [(1, 0.448), (2, 0.499)] {
        if !r[i].stroke_ok {
            let ratio = r[i].stroke / thesis;
            assert!(
                (0.75..1.0).contains(&ratio),
                "{}: stroke ratio {ratio} outside the documented gap",
                r[i].name
            );
        }
    }
    if !r[3].accel_ok {
        let ratio = r[3].accel / 0.018;
        assert!(
            (0.6..1.0).contains(&ratio),
            "ideal: accel ratio {ratio} outside the documented gap"
        );
    }
}

#[test]
fn table_5_1() {
    // Table 5.1 (semi-active, zero passive damping): K1 500/1000/1500/2000 lbf·s/in →
    // 0.046/0.041/0.043/0.045 g and 0.49/0.45/0.44/0.45 in.
    let rows = [
        Row {
            file: "models/cases/semi-active-500.json",
            accel: (0.046, 0.0005),
            stroke: (0.49, 0.005),
        },
        Row {
            file: "models/cases/semi-active-1000.json",
            accel: (0.041, 0.0005),
            stroke: (0.45, 0.005),
        },
        Row {
            file: "models/cases/semi-active-1500.json",
            accel: (0.043, 0.0005),
            stroke: (0.44, 0.005),
        },
        Row {
            file: "models/cases/semi-active-2000.json",
            accel: (0.045, 0.0005),
            stroke: (0.45, 0.005),
        },
    ];
    let r = run(&rows);
    // the thesis's trend: rms acceleration falls to a minimum at an intermediate gain then rises
    let a: Vec<f64> = r.iter().map(|x| x.accel).collect();
    let imin = (0..4).min_by(|&i, &j| a[i].total_cmp(&a[j])).unwrap();
    assert!(imin == 1 || imin == 2, "minimum at K1 index {imin}: {a:?}");
    assert!(a[0] > a[imin] && a[3] > a[imin]);
    // levels: documented gap — ours lower than the thesis's (see docs/thesis-results.md)
    for x in &r {
        if !x.accel_ok {
            let ratio = x.accel / x.thesis_accel;
            assert!(
                (0.7..1.0).contains(&ratio),
                "{}: accel ratio {ratio} outside the documented gap",
                x.name
            );
        }
    }
}
