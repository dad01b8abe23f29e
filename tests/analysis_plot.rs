//! Plot and data-file layer: a passive versus skyhook-damped base-excited mass (Bode figure,
//! CSV, JSON), written atomically; data round-trips and output is deterministic.
use faer::Mat;
use skyhook::analysis::{frequency_response, FrequencyResponse};
use skyhook::report::bode::{
    bode_csv, bode_json, bode_plot, write_bode_csv, write_bode_json, BodeCurve,
};
use skyhook::report::plot::{Figure, Panel, PlotError, Series, XScale, YScale};

/// X/Y = (c s + k) / (m s² + (c + c_sky) s + k).
fn quarter(c_sky: f64, omegas: &[f64]) -> FrequencyResponse {
    let (m, k, c) = (32_000.0, 1.2e6, 4.0e4);
    let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 1) => 1.0,
        (1, 0) => -k / m,
        (1, 1) => -(c + c_sky) / m,
        _ => 0.0,
    });
    let b = Mat::from_fn(2, 1, |i, _| f64::from(i == 1));
    let cm = Mat::from_fn(1, 2, |_, j| if j == 0 { k / m } else { c / m });
    frequency_response(&a, &b, &cm, &Mat::zeros(1, 1), omegas).unwrap()
}

fn grid() -> Vec<f64> {
    (0..300)
        .map(|i| 10f64.powf(-0.5 + 2.5 * i as f64 / 299.0))
        .collect()
}

#[test]
fn bode_figure_and_data_files_are_written_atomically_and_deterministically() {
    let w = grid();
    let (passive, active) = (quarter(0.0, &w), quarter(3.0e5, &w));
    let curves = [
        BodeCurve {
            name: "passive",
            response: &passive,
            output: 0,
            input: 0,
        },
        BodeCurve {
            name: "skyhook",
            response: &active,
            output: 0,
            input: 0,
        },
    ];
    let dir = tempfile::tempdir().unwrap();
    let out = std::env::var_os("SKYHOOK_PLOT_DIR").map_or(dir.path().to_path_buf(), Into::into);
    let (svg, png) = bode_plot(
        &out.join("transmissibility"),
        "carbody transmissibility",
        "|z / z0|",
        &curves,
    )
    .unwrap();
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        svg_text.starts_with("<svg")
            && svg_text.contains("passive")
            && svg_text.contains("skyhook")
    );
    assert!(
        svg_text.contains("frequency ω (rad/s)"),
        "axis label missing"
    );
    let png_bytes = std::fs::read(&png).unwrap();
    assert_eq!(&png_bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    // Only the two figures are left in the directory: no temporary files.
    if std::env::var_os("SKYHOOK_PLOT_DIR").is_none() {
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    let csv1 = bode_csv(&curves).unwrap();
    let csv2 = bode_csv(&curves).unwrap();
    assert!(csv1 == csv2, "CSV not deterministic");
    assert_eq!(csv1.lines().count(), 1 + 2 * w.len());
    // Round trip: the printed magnitude (13 significant digits) equals the response to 1e-12.
    let mag = passive.magnitude(0, 0);
    for (k, line) in csv1.lines().skip(1).take(w.len()).enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let m: f64 = f[4].parse().unwrap();
        assert!(
            (m - mag[k]).abs() <= 1e-12 * mag[k],
            "row {k}: {m} vs {}",
            mag[k]
        );
    }
    let p = dir.path().join("bode.csv");
    write_bode_csv(&p, &curves).unwrap();
    assert!(std::fs::read_to_string(&p).unwrap() == csv1);
    let j = dir.path().join("bode.json");
    write_bode_json(&j, &curves).unwrap();
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    assert_eq!(v["curves"][1]["name"], "skyhook");
    assert_eq!(
        v["curves"][0]["phase_deg"].as_array().unwrap().len(),
        w.len()
    );
    assert!(bode_json(&curves).unwrap() == bode_json(&curves).unwrap());
    // Skyhook damping lowers the resonance peak: a physics sanity check on the data itself.
    let peak = |r: &FrequencyResponse| r.magnitude(0, 0).into_iter().fold(0.0, f64::max);
    assert!(peak(&active) < peak(&passive));
}

#[test]
fn bad_channels_and_empty_panels_are_errors() {
    let w = grid();
    let r = quarter(0.0, &w);
    let bad = [BodeCurve {
        name: "x",
        response: &r,
        output: 1,
        input: 0,
    }];
    assert!(bode_csv(&bad).is_err());
    let fig = Figure::new(vec![Panel {
        title: "empty".into(),
        x_label: "t (s)".into(),
        y_label: "y (m)".into(),
        x_scale: XScale::Log,
        y_scale: YScale::Decibel,
        series: vec![Series {
            name: "neg".into(),
            x: vec![-1.0, 0.0],
            y: vec![1.0, 2.0],
            markers: true,
        }],
    }]);
    assert!(matches!(fig.render_svg(), Err(PlotError::Empty { .. })));
    assert!(matches!(
        Figure::new(vec![]).render_png(),
        Err(PlotError::Empty { .. })
    ));
}

#[test]
fn linear_axes_with_markers_render() {
    let fig = Figure::new(vec![Panel {
        title: "lin".into(),
        x_label: "t (s)".into(),
        y_label: "y (m)".into(),
        x_scale: XScale::Linear,
        y_scale: YScale::Linear,
        series: vec![Series {
            name: "ramp".into(),
            x: vec![0.0, 1.0, 2.0],
            y: vec![0.0, 0.5, 0.25],
            markers: true,
        }],
    }]);
    let svg = fig.render_svg().unwrap();
    assert!(svg.contains("<circle"), "markers missing");
    assert!(fig.render_png().unwrap().len() > 100);
}
