//! `deform fem` end to end on coarse levels: the documented JSON, the load's physics in sign
//! and size, the extrapolated estimate, one-line errors with exit code 2.
use std::process::Output;

use test_support::run;

const DEFORM: &str = env!("CARGO_BIN_EXE_deform");

fn workspace_file(rel: &str) -> String {
    format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"))
}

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

fn v3(v: &serde_json::Value) -> [f64; 3] {
    let a = v.as_array().expect("an array");
    assert_eq!(a.len(), 3, "{v}");
    std::array::from_fn(|i| a[i].as_f64().unwrap())
}

#[test]
fn sphere_on_the_ring_prints_every_documented_key() {
    let ring = workspace_file("scenes/ring.toml");
    let out = run(
        DEFORM,
        &[
            "fem",
            &ring,
            "--at",
            "0,0,0.141",
            "--sphere-radius",
            "0.01",
            "--depth",
            "0.001",
            "--levels",
            "2",
            "--query",
            "0.07,0,0.07",
            "--query",
            "-0.07,0.0,0.07",
            "--json",
        ],
    );
    let j = json(&out);
    let levels = j["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 2);
    for (k, l) in levels.iter().enumerate() {
        for key in [
            "level",
            "dofs",
            "elements",
            "assemble_s",
            "factor_s",
            "solve_s",
            "resolve_s",
            "load_point_u",
            "reaction_n",
            "query",
        ] {
            assert!(l.get(key).is_some(), "level {k} lacks {key}: {l}");
        }
        assert_eq!(l["level"].as_u64(), Some(k as u64));
        let r = v3(&l["reaction_n"]);
        // pressing down: the sphere pushes the ring down, by about 0.7 N at 1 mm (issue 10)
        assert!(r[2] < -0.3 && r[2] > -1.5, "reaction {r:?}");
        assert!(
            r[0].abs() < 1e-2 * r[2].abs() && r[1].abs() < 1e-2 * r[2].abs(),
            "{r:?}"
        );
        let u = v3(&l["load_point_u"]);
        assert!(
            (u[2] + 0.001).abs() < 1e-4,
            "the contact point follows the sphere: {u:?}"
        );
        let q = l["query"].as_array().unwrap();
        assert_eq!(q.len(), 2);
        for qi in q {
            let x = v3(&qi["x"]);
            // snapped to the torus (tube radius 10 mm about the 60 mm circle centred at z = 70 mm)
            let rho = (x[0] * x[0] + (x[2] - 0.07) * (x[2] - 0.07)).sqrt();
            let d = ((rho - 0.06).powi(2) + x[1] * x[1]).sqrt();
            assert!((d - 0.01).abs() < 1e-9, "{x:?}");
        }
        // the sides of the pressed ring bulge outwards (issue 10: about 2.7 mm at 5 N)
        let side = v3(&q[0]["u"]);
        assert!(side[0] > 0.0, "right side moves out: {side:?}");
        let other = v3(&q[1]["u"]);
        assert!(other[0] < 0.0, "left side moves out: {other:?}");
        assert!(l["dofs"].as_u64().unwrap() > 1000);
    }
    assert!(levels[1]["dofs"].as_u64() > levels[0]["dofs"].as_u64());
    let e = &j["estimate"];
    for key in ["load_point_u", "reaction_n", "query", "rel_err"] {
        assert!(e.get(key).is_some(), "estimate lacks {key}: {e}");
    }
    assert!(e["rel_err"].as_f64().unwrap() >= 0.0);
    assert_eq!(e["query"].as_array().unwrap().len(), 2);
}

#[test]
fn a_force_is_applied_exactly_and_moves_the_point_along_it() {
    let ell = workspace_file("scenes/ellipsoid.toml");
    let out = run(
        DEFORM,
        &[
            "fem", &ell, "--at", "0,0,0.08", "--force", "0.5,0,-2", "--levels", "1", "--json",
        ],
    );
    let j = json(&out);
    let l = &j["levels"][0];
    assert_eq!(v3(&l["reaction_n"]), [0.5, 0.0, -2.0]);
    let u = v3(&l["load_point_u"]);
    assert!(u[2] < 0.0 && u[0] > 0.0, "{u:?}");
    // a single level: the estimate is the level itself
    assert_eq!(v3(&j["estimate"]["load_point_u"]), u);
}

#[test]
fn bad_input_is_one_line_with_exit_code_2() {
    let ring = workspace_file("scenes/ring.toml");
    for args in [
        vec!["fem", ring.as_str(), "--at", "0,0,0.14"],
        vec![
            "fem",
            ring.as_str(),
            "--at",
            "0,0,0.14",
            "--indent",
            "-0.001",
        ],
        vec![
            "fem",
            ring.as_str(),
            "--at",
            "0,0,0.14",
            "--sphere-radius",
            "0.01",
            "--depth",
            "0.02",
        ],
        vec![
            "fem",
            ring.as_str(),
            "--at",
            "0,0,0.14",
            "--force",
            "0,0,-1",
            "--levels",
            "0",
        ],
        vec![
            "fem",
            ring.as_str(),
            "--at",
            "0,0,0.14",
            "--force",
            "0,0,-1",
            "--query",
            "1,2",
        ],
        vec![
            "fem",
            "no-such-scene.toml",
            "--at",
            "0,0,0.14",
            "--force",
            "0,0,-1",
        ],
    ] {
        let out = run(DEFORM, &args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(out.stdout.is_empty());
    }
}
