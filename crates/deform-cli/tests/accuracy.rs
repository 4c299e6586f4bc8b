//! `deform accuracy` end to end on a coarse configuration: the JSON has every row and key the
//! report needs, the FEM estimate lies beyond the finest level on the side the levels move to,
//! the thin curved beam keeps the elasticity kernel's promise, bad input is one line and exit 2.
//! Timing is reported, never asserted (only that it is there).
use std::sync::OnceLock;

use deform_core::beam::{CurvedBeam, CurvedBeamParameters, CurvedModel, EndLoad, Material, Plane};
use serde_json::Value;
use test_support::run;

const DEFORM: &str = env!("CARGO_BIN_EXE_deform");

fn workspace_file(rel: &str) -> String {
    format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// One quick study of the ellipsoid (the cheapest FEM object), shared by the tests: three coarse
/// levels (so the Richardson estimate is exercised), the quick configurations.
fn quick() -> &'static Value {
    static V: OnceLock<Value> = OnceLock::new();
    V.get_or_init(|| {
        let scene = workspace_file("scenes/ellipsoid.toml");
        let out = run(
            DEFORM,
            &[
                "accuracy",
                &scene,
                "--quick",
                "--levels",
                "3",
                "--ticks",
                "40",
                "--surface-samples",
                "30",
                "--json",
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        assert_eq!(text.lines().count(), 1, "exactly one JSON line");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("FEM level"), "progress on stderr: {stderr}");
        serde_json::from_str(&text).unwrap()
    })
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

#[test]
fn json_has_every_row_and_key_the_report_needs() {
    let v = quick();
    for key in [
        "schema",
        "quick",
        "fem_levels",
        "depths_m",
        "phantom_max_n",
        "oblique_deg",
        "global_depth_m",
        "anchor_share",
        "precision",
        "beam_check",
        "objects",
        "rows",
    ] {
        assert!(!v[key].is_null(), "missing `{key}`");
    }
    assert_eq!(v["precision"]["f32_exposed"], false);
    let objects = v["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 1);
    let o = &objects[0];
    for key in [
        "name",
        "kind",
        "vertices",
        "triangles",
        "probe_radius_m",
        "press_point",
        "normal",
        "cases",
        "fem",
    ] {
        assert!(!o[key].is_null(), "object lacks `{key}`");
    }
    // the ellipsoid's top, outward normal up
    assert!((o["press_point"][2].as_f64().unwrap() - 0.08).abs() < 1e-3);
    assert!(o["normal"][2].as_f64().unwrap() > 0.99);
    let levels = o["fem"]["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 3);
    for l in levels {
        for key in [
            "level",
            "dofs",
            "elements",
            "mesh_s",
            "assemble_s",
            "factor_s",
            "peak_bytes",
        ] {
            assert!(num(l, key) >= 0.0, "level lacks `{key}`");
        }
        for c in l["cases"].as_array().unwrap() {
            for key in [
                "force_solve_s",
                "force_resolve_s",
                "felt_err",
                "surface_err",
            ] {
                assert!(num(c, key) >= 0.0, "level case lacks `{key}`: {c}");
            }
            for s in c["sphere"].as_array().unwrap() {
                assert!(num(s, "solve_s") >= 0.0 && num(s, "resolve_s") >= 0.0);
            }
        }
    }
    // every row: object x case x configuration, with every key the tables and plots read
    let rows = v["rows"].as_array().unwrap();
    let configs = ["baseline", "tier=skeleton", "curved=thin", "law=linear"];
    for case in ["normal", "oblique"] {
        for config in configs {
            let n = rows
                .iter()
                .filter(|r| r["case"] == case && r["config"] == config)
                .count();
            assert_eq!(n, 1, "row {case}/{config}");
        }
    }
    assert_eq!(rows.len(), 2 * configs.len());
    // the skeleton tier against the paper tier, both against the same coarse two-level FEM of
    // the ellipsoid (too coarse for the tier's 20 % goal, which deform-core's tests check
    // against the converged reference): closer to the FEM in force at every depth, anchors in
    // the FEM's directions
    let worst = |config: &str, case: &str| {
        let r = rows
            .iter()
            .find(|r| r["config"] == config && r["case"] == case)
            .unwrap();
        let w = r["felt"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (num(p, "ratio") - 1.0).abs())
            .fold(0.0, f64::max);
        (w, num(&r["global"], "cos_min"))
    };
    for case in ["normal", "oblique"] {
        let (skeleton, cos) = worst("tier=skeleton", case);
        let (paper, _) = worst("baseline", case);
        assert!(
            skeleton < 0.5 && skeleton < paper,
            "{case}: {skeleton} vs paper {paper}"
        );
        assert!(cos >= 0.9, "{case}: cos {cos}");
    }
    let depths = v["depths_m"].as_array().unwrap().len();
    for r in rows {
        for key in [
            "object",
            "case",
            "config",
            "sweep",
            "knobs",
            "felt",
            "max_force",
            "global",
            "time",
            "beams",
            "faults",
        ] {
            assert!(!r[key].is_null(), "row lacks `{key}`: {}", r["config"]);
        }
        for key in [
            "anchors",
            "circular_beams",
            "curved_model",
            "tangential_load",
            "anchor_rule",
            "rebuild_tolerance_m",
            "interp_k",
            "falloff",
            "contact_distance",
            "force_law",
            "precision",
            "tier",
        ] {
            assert!(!r["knobs"][key].is_null(), "knobs lack `{key}`");
        }
        let felt = r["felt"].as_array().unwrap();
        assert_eq!(felt.len(), depths);
        for p in felt {
            for key in ["depth_m", "model_n", "fem_n", "ratio", "cos"] {
                assert!(num(p, key).is_finite(), "felt lacks `{key}`: {p}");
            }
            assert!(num(p, "fem_n") > 0.0 && num(p, "model_n") > 0.0);
        }
        // a solid ellipsoid under a 10 mm sphere: the local law is within a few times the solid
        let ratio_1mm = num(&felt[2], "ratio");
        assert!((0.2..20.0).contains(&ratio_1mm), "{ratio_1mm}");
        let g = &r["global"];
        for key in [
            "force_magnitude_n",
            "compared",
            "ratio_median",
            "cos_min",
            "cos_mean",
            "cos_max",
            "surface_rel_l2",
            "surface_same_depth_rel_l2",
            "surface_max_rel",
        ] {
            assert!(num(g, key).is_finite(), "global lacks `{key}`: {g}");
        }
        assert!(num(g, "compared") >= 1.0);
        assert!(num(g, "cos_min") <= num(g, "cos_mean") + 1e-12);
        assert!(num(g, "cos_mean") <= num(g, "cos_max") + 1e-12);
        assert_eq!(
            g["anchors"].as_array().unwrap().len() as f64,
            num(&r["knobs"], "anchors")
        );
        assert_eq!(r["tilted"].is_null(), r["case"] == "normal");
        let t = &r["time"];
        for key in [
            "tick_median_s",
            "tick_p99_s",
            "build_median_s",
            "frame_median_s",
            "precompute_s",
        ] {
            // reported, never compared with a budget
            assert!(num(t, key) >= 0.0, "time lacks `{key}`");
        }
    }
}

/// The estimate extrapolates the levels: it lies on the far side of the finest level from the
/// coarser ones (or is the finest level itself), so the levels move towards it.
#[test]
fn fem_estimate_moves_towards_the_finest_level() {
    let v = quick();
    let o = &v["objects"][0];
    let levels = o["fem"]["levels"].as_array().unwrap();
    let last = levels.len() - 1;
    for (ci, e) in o["fem"]["estimate"].as_array().unwrap().iter().enumerate() {
        for (si, s) in e["sphere"].as_array().unwrap().iter().enumerate() {
            let mag = |l: &Value| {
                let f = &l["cases"][ci]["sphere"][si]["force_n"];
                (0..3)
                    .map(|k| f[k].as_f64().unwrap().powi(2))
                    .sum::<f64>()
                    .sqrt()
            };
            let est = num(s, "magnitude_n");
            let fine = mag(&levels[last]);
            let coarse = mag(&levels[0]);
            assert!(
                (est - fine).abs() <= (est - coarse).abs() + 1e-12 * est,
                "depth {si}: estimate {est}, finest {fine}, coarsest {coarse}"
            );
            if s["method"] == "richardson" {
                let prev = mag(&levels[last - 1]);
                assert!(
                    (est - fine) * (fine - prev) >= 0.0,
                    "the extrapolation continues the trend: {prev} -> {fine} -> {est}"
                );
                assert!(num(s, "rel_err") <= (fine - prev).abs() / fine * 10.0 + 1e-12);
            }
        }
    }
    // the level errors shrink towards the finest level
    let err = |l: &Value| num(&l["cases"][0], "felt_err");
    assert!(err(&levels[last]) <= err(&levels[0]) + 1e-12);
}

/// docs/model.md §4.3: for a quarter circle under a radial tip load the exact and the thin
/// curved beam differ by exact/thin - 1 = (3/20)(h/R)^2 + O(h^4); the kernel and the study's
/// beam rows agree with it.
#[test]
fn thin_curved_beam_error_is_what_the_kernel_promises() {
    let mat = Material::new(3.0e6, 0.47, Plane::Stress).unwrap();
    let span = std::f64::consts::FRAC_PI_2;
    let load = EndLoad {
        radial: 1.0,
        tangential: 0.0,
        couple: 0.0,
    };
    let tip = |hr: f64, model| {
        let mut p = CurvedBeamParameters::new(0.05, hr * 0.05, span, 1.0, mat);
        p.model = model;
        CurvedBeam::new(&p).unwrap().tip_displacement(&load).x
    };
    let v = quick();
    let rows = v["beam_check"].as_array().unwrap();
    assert!(rows.len() >= 4);
    for row in rows {
        let hr = num(row, "h_over_r");
        let e = tip(hr, CurvedModel::Exact) / tip(hr, CurvedModel::Thin) - 1.0;
        let promise = 0.15 * hr * hr;
        assert!(
            (e - promise).abs() <= 0.05 * hr.powi(4) + 1e-12,
            "h/R = {hr}: exact/thin - 1 = {e}, promised {promise}"
        );
        assert!((num(row, "exact_over_thin_minus_1") - e).abs() <= 1e-12 * e.abs().max(1e-9));
        assert!((num(row, "promised") - promise).abs() <= 1e-15);
    }
}

#[test]
fn bad_input_is_one_line_exit_2() {
    let dir = std::env::temp_dir().join(format!("deform-accuracy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mesh_scene = dir.join("mesh.toml");
    std::fs::write(
        &mesh_scene,
        std::fs::read_to_string(workspace_file("scenes/ellipsoid.toml"))
            .unwrap()
            .replace(
                "kind = \"ellipsoid\"\nsemi_axes_m = [0.060, 0.060, 0.040]",
                "kind = \"mesh\"\npath = \"x.obj\"",
            ),
    )
    .unwrap();
    let ring = workspace_file("scenes/ring.toml");
    let mesh = mesh_scene.to_string_lossy().into_owned();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["accuracy", "no/such/scene.toml"], "scene.toml"),
        (vec!["accuracy", &ring, "--levels", "0"], "--levels"),
        (vec!["accuracy", &ring, "--ticks", "0"], "--ticks"),
        (vec!["accuracy", &mesh], "mesh"),
    ];
    for (args, needle) in cases {
        let out = run(DEFORM, &args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--resume` keeps the objects an earlier run with the same settings wrote and studies only
/// the others: given the quick study's report, nothing is recomputed (no FEM level on stderr)
/// and the rows come back unchanged; a report of other settings is refused in one line.
#[test]
fn resume_keeps_the_finished_objects_and_refuses_other_settings() {
    let v = quick();
    let dir = std::env::temp_dir().join(format!("deform-accuracy-resume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("accuracy.json"), v.to_string()).unwrap();
    let scene = workspace_file("scenes/ellipsoid.toml");
    let out_dir = dir.to_string_lossy().into_owned();
    let args = |levels: &'static str| {
        vec![
            "accuracy".to_owned(),
            scene.clone(),
            "--quick".into(),
            "--levels".into(),
            levels.into(),
            "--out".into(),
            out_dir.clone(),
            "--resume".into(),
            "--json".into(),
        ]
    };
    let a = args("3");
    let out = run(DEFORM, &a.iter().map(String::as_str).collect::<Vec<_>>());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("kept from the earlier run"), "{stderr}");
    assert!(
        !stderr.contains("FEM level"),
        "nothing recomputed: {stderr}"
    );
    let back: Value = serde_json::from_slice(&out.stdout).unwrap();
    // the same report, up to the last bit of a decimal float read back twice
    assert_close(&back["rows"], &v["rows"], "rows");
    assert_close(&back["objects"], &v["objects"], "objects");
    let a = args("2");
    let out = run(DEFORM, &a.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("other settings"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `a` and `b` are the same JSON, numbers equal to 1e-12 relative.
fn assert_close(a: &Value, b: &Value, at: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
                "{at}: {x} vs {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: lengths");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                assert_close(x, y, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: keys");
            for (k, x) in x {
                assert_close(x, &y[k], &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}
