//! `deform` end to end: the real binary, its stdout, stderr and exit code.
use std::process::Output;

use test_support::run;

const DEFORM: &str = env!("CARGO_BIN_EXE_deform");

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert_eq!(text.lines().count(), 1, "exactly one JSON line: {text}");
    serde_json::from_str(&text).unwrap()
}

const QUARTER: &[&str] = &[
    "beam",
    "--inner-radius",
    "0.05",
    "--outer-radius",
    "0.06",
    "--span-rad",
    "1.5707963267948966",
    "--youngs",
    "3e6",
    "--poisson",
    "0.47",
];

#[test]
fn beam_json_has_exactly_the_documented_keys() {
    let mut args = QUARTER.to_vec();
    args.extend(["--radial", "1", "--json"]);
    let v = json(&run(DEFORM, &args));
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    keys.sort();
    assert_eq!(keys, ["clamp", "compliance", "model", "plane", "u", "v"]);
    assert_eq!(v["model"], "exact");
    assert_eq!(v["plane"], "stress");
    assert_eq!(v["clamp"], "radial");
    let c = v["compliance"].as_array().unwrap();
    assert_eq!(c.len(), 2);
    assert!(c.iter().all(|row| row.as_array().unwrap().len() == 2));
}

/// docs/model.md §4.2: quarter ring under F1: u = -pi F1 (a^2+b^2)/(E N), independent of mu
/// and of the clamp; per unit thickness (default thickness 1 m).
#[test]
fn beam_quarter_ring_matches_the_classical_result() {
    let (a, b, e) = (0.05f64, 0.06f64, 3e6f64);
    let n = a * a - b * b + (a * a + b * b) * (b / a).ln();
    let classical = -std::f64::consts::PI * (a * a + b * b) / (e * n);
    for clamp in ["radial", "axial", "mean"] {
        let mut args = QUARTER.to_vec();
        args.extend(["--radial", "1", "--clamp", clamp, "--json"]);
        let v = json(&run(DEFORM, &args));
        let u = v["u"].as_f64().unwrap();
        assert!(
            (u - classical).abs() < 1e-9 * classical.abs(),
            "{clamp}: {u} vs {classical}"
        );
        assert_eq!(v["compliance"][0][0].as_f64().unwrap(), u);
    }
}

#[test]
fn beam_loads_scale_with_thickness_and_superpose() {
    let run = |extra: &[&str]| {
        let mut args = QUARTER.to_vec();
        args.extend(extra);
        args.push("--json");
        let v = json(&run(DEFORM, &args));
        (v["u"].as_f64().unwrap(), v["v"].as_f64().unwrap())
    };
    let (u1, v1) = run(&["--radial", "2"]);
    let (u2, v2) = run(&["--tangential", "3"]);
    let (u3, v3) = run(&["--radial", "2", "--tangential", "3"]);
    assert!((u1 + u2 - u3).abs() <= 1e-12 * u3.abs().max(1e-30));
    assert!((v1 + v2 - v3).abs() <= 1e-12 * v3.abs().max(1e-30));
    // 2 N over 0.5 m of thickness is 4 N/m: twice the per-unit-thickness displacement.
    let (u4, _) = run(&["--radial", "2", "--thickness", "0.5"]);
    assert!((u4 - 2.0 * u1).abs() <= 1e-12 * u4.abs());
}

#[test]
fn beam_mid_radius_form_equals_radii_form() {
    let a = json(&run(
        DEFORM,
        &[
            "beam",
            "--inner-radius",
            "0.05",
            "--outer-radius",
            "0.06",
            "--span-rad",
            "2",
            "--youngs",
            "1e6",
            "--poisson",
            "0.3",
            "--tangential",
            "1",
            "--json",
        ],
    ));
    let b = json(&run(
        DEFORM,
        &[
            "beam",
            "--mid-radius",
            "0.055",
            "--width",
            "0.01",
            "--span-rad",
            "2",
            "--youngs",
            "1e6",
            "--poisson",
            "0.3",
            "--tangential",
            "1",
            "--json",
        ],
    ));
    for k in ["u", "v"] {
        let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
        assert!((x - y).abs() <= 1e-12 * x.abs(), "{k}: {x} vs {y}");
    }
}

/// docs/model.md §4.5 item 3: L = 1, h = 0.1, F1 = 1, E = 3e6, mu = 0.47; as R grows the radial clamp
/// tends to -FL^3/(3EI) - 3F(1+mu)L/(Eh) = -1.3480333e-3 and the axial clamp to exactly
/// Euler-Bernoulli -1.3333333e-3. At R = 1e10 only the (R, h) form keeps the width.
#[test]
fn beam_large_radius_tends_to_the_straight_cantilever() {
    let (l, h, e, mu) = (1.0f64, 0.1f64, 3e6f64, 0.47f64);
    let eb = -l.powi(3) / (3.0 * e * h.powi(3) / 12.0);
    let shear = -3.0 * (1.0 + mu) * l / (e * h);
    for (clamp, want) in [("radial", eb + shear), ("axial", eb)] {
        let r = "1e10";
        let span = format!("{}", l / 1e10);
        let v = json(&run(
            DEFORM,
            &[
                "beam",
                "--mid-radius",
                r,
                "--width",
                "0.1",
                "--span-rad",
                &span,
                "--youngs",
                "3e6",
                "--poisson",
                "0.47",
                "--radial",
                "1",
                "--clamp",
                clamp,
                "--json",
            ],
        ));
        let u = v["u"].as_f64().unwrap();
        assert!(
            (u - want).abs() < 1e-6 * want.abs(),
            "{clamp}: {u} vs {want}"
        );
    }
}

#[test]
fn beam_thin_model_approaches_exact_for_a_thin_bar() {
    let run = |model: &str| {
        json(&run(
            DEFORM,
            &[
                "beam",
                "--mid-radius",
                "0.1",
                "--width",
                "0.001",
                "--span-rad",
                "1.5",
                "--youngs",
                "3e6",
                "--poisson",
                "0.47",
                "--radial",
                "1",
                "--model",
                model,
                "--json",
            ],
        ))["u"]
            .as_f64()
            .unwrap()
    };
    let (exact, thin) = (run("exact"), run("thin"));
    // h/R = 0.01: the exact/thin ratio differs from 1 by O((h/R)^2) (docs/model.md §4.3).
    assert!((exact / thin - 1.0).abs() < 1e-3, "{exact} vs {thin}");
}

#[test]
fn beam_bad_input_is_one_line_on_stderr_exit_2_nothing_on_stdout() {
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "beam",
                "--inner-radius",
                "0.06",
                "--outer-radius",
                "0.05",
                "--span-rad",
                "1",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
            ],
            "outer-radius",
        ),
        (
            &[
                "beam",
                "--inner-radius",
                "-1",
                "--outer-radius",
                "0.05",
                "--span-rad",
                "1",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
            ],
            "inner-radius",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--span-rad",
                "7",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
            ],
            "span-rad",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--span-rad",
                "0",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
            ],
            "span-rad",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--span-rad",
                "1",
                "--youngs",
                "1",
                "--poisson",
                "0.5",
            ],
            "poisson",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--span-rad",
                "1",
                "--youngs",
                "1",
                "--poisson",
                "-1",
            ],
            "poisson",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--span-rad",
                "1",
                "--youngs",
                "nan",
                "--poisson",
                "0.3",
            ],
            "youngs",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--span-rad",
                "1",
                "--youngs",
                "0",
                "--poisson",
                "0.3",
            ],
            "youngs",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "2",
                "--span-rad",
                "1",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
            ],
            "width",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--span-rad",
                "1",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
                "--thickness",
                "0",
            ],
            "thickness",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--span-rad",
                "1",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
                "--radial",
                "inf",
            ],
            "radial",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--span-rad",
                "1",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
            ],
            "width",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--inner-radius",
                "1",
                "--outer-radius",
                "2",
                "--span-rad",
                "1",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
            ],
            "one way only",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--span-rad",
                "x",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
            ],
            "span-rad",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--span-rad",
                "1",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
                "--clamp",
                "glued",
            ],
            "clamp",
        ),
        (
            &[
                "beam",
                "--mid-radius",
                "1",
                "--width",
                "0.1",
                "--youngs",
                "1",
                "--poisson",
                "0.3",
            ],
            "span-rad",
        ),
    ];
    for (args, names) in cases {
        let out = run(DEFORM, args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: stdout not empty");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains(names),
            "{args:?}: `{err}` does not name {names}"
        );
    }
}

#[test]
fn help_answers_the_conventions() {
    let out = run(DEFORM, &["beam", "--help"]);
    assert!(out.status.success());
    // clap wraps the help to the terminal width: compare with whitespace folded.
    let text = String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    for needle in [
        "theta = 0",
        "towards the clamp",
        "per unit thickness",
        "--tangential-arm",
        "--json",
    ] {
        assert!(text.contains(needle), "help lacks `{needle}`");
    }
}

fn workspace_file(rel: &str) -> String {
    format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn scene_check_prints_only_the_called_for_stages() {
    let v = json(&run(
        DEFORM,
        &[
            "scene",
            "check",
            &workspace_file("scenes/ellipsoid.toml"),
            "--json",
        ],
    ));
    assert_eq!(v["object"]["kind"], "ellipsoid");
    assert_eq!(v["object"]["triangles"], 2016);
    let stages: Vec<String> = v["servo_stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    // the default tier on a solid: its load path, none of the paper's beams
    assert!(
        stages.iter().any(|s| s == "model tier: skeleton"),
        "{stages:?}"
    );
    assert!(
        stages.iter().any(|s| s.contains("solid load paths")),
        "{stages:?}"
    );
    assert!(
        !stages.iter().any(|s| s.contains("beams only")),
        "{stages:?}"
    );
    assert!(
        !stages
            .iter()
            .any(|s| s.contains("damping") || s.contains("friction") || s.contains("torque"))
    );
    assert!(v["memory_bytes"]["total"].as_u64().unwrap() > 0);

    let g = json(&run(
        DEFORM,
        &[
            "scene",
            "check",
            &workspace_file("scenes/holed-cylinder-grasp.toml"),
            "--json",
        ],
    ));
    assert_eq!(g["object"]["triangles"], 3024);
    assert_eq!(g["capacities"]["tools"], 3);
    assert!(
        g["effects"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e == "multi_contact")
    );
}

#[test]
fn scene_check_of_a_bad_scene_is_one_located_line_exit_2() {
    let file = workspace_file("tests/data/bad-scenes/poisson-out-of-range.toml");
    let out = run(DEFORM, &["scene", "check", &file]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("poisson-out-of-range.toml:9:11: material.poisson"),
        "{err}"
    );
}

#[test]
fn scene_run_prints_a_force_table() {
    let out = run(
        DEFORM,
        &[
            "scene",
            "run",
            &workspace_file("scenes/ring.toml"),
            "--seconds",
            "2",
            "--rows-per-s",
            "10",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time_s");
    assert_eq!(header[1], "probe_force_n");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 20);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    // The probe touches and presses: the force is zero first, then positive and below the
    // PHANTOM's 8.5 N peak.
    assert_eq!(rows[0][1], 0.0);
    let peak = rows.iter().map(|r| r[1]).fold(0.0, f64::max);
    assert!(peak > 1.0 && peak < 8.5, "{peak}");
}

/// The columns of a figures CSV, by name: (header, rows).
fn csv_columns(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn scene_figures_show_anchor_motion_in_the_default_tier_and_anchor_forces_in_the_paper_tier() {
    let dir = std::env::temp_dir().join(format!("deform-figures-{}", std::process::id()));
    let out_dir = dir.to_str().unwrap();
    let ring = workspace_file("scenes/ring.toml");
    let common = [
        "scene",
        "figures",
        ring.as_str(),
        "--out-dir",
        out_dir,
        "--times",
        "1.5",
        "--forces-seconds",
        "1.5",
    ];
    let out = run(DEFORM, &common);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join("ring-t1.50s.png").is_file());
    // the default tier: every anchor moves during the press (millimetres, the ring is
    // compliant), the probe feels a few newtons
    let (header, rows) = csv_columns(&dir.join("ring-anchor-motion.csv"));
    let last = rows.last().unwrap();
    assert!((2.0..8.5).contains(&last[1]), "{header:?}: {last:?}");
    assert!(
        last[2..].iter().all(|u| *u > 0.1),
        "anchor motion [mm]: {last:?}"
    );
    // the paper tier at its shallow press: the beams carry the force to the anchors, none more
    // than the contact force (their vectors sum to it: deform-core's tests)
    let mut paper = common.to_vec();
    paper.extend(["--tier", "paper", "--travel-m", "0.0024"]);
    let out = run(DEFORM, &paper);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join("ring-paper-t1.50s.png").is_file());
    let (_, rows) = csv_columns(&dir.join("ring-paper-anchor-forces.csv"));
    let last = rows.last().unwrap();
    assert!(last[1] > 5.0, "the paper's law at 0.4 mm: {last:?}");
    let largest = last[2..].iter().fold(0.0, |a: f64, b| a.max(*b));
    assert!(largest > 0.0 && largest < last[1], "{last:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
