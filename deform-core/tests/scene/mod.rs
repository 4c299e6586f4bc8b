//! Scene files: every shipped scene loads; every malformed scene in `tests/data/bad-scenes/`
//! fails with its own message at its own place, and nothing panics.
use std::path::{Path, PathBuf};

use deform_core::scene::{MotionSpec, Scene, SceneProblem};

pub(crate) fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The shipped scene `scenes/<name>.toml`.
pub(crate) fn shipped(name: &str) -> Scene {
    Scene::load(workspace().join("scenes").join(format!("{name}.toml"))).unwrap()
}

/// The shipped scene `name` in the `paper` tier: the beam effects (`straight_beams`,
/// `circular_beams`, `tangential_load`, the contact-force law, the anchors' interpolation in
/// the model) belong to the paper's beam skeleton.
pub(crate) fn shipped_paper(name: &str) -> Scene {
    let mut scene = shipped(name);
    scene.model.kind = deform_core::scene::ModelKind::Paper;
    scene
}

/// `scene` played headless for `ticks` ticks of 2 ms.
pub(crate) fn run_ticks(scene: &Scene, ticks: usize) -> deform_core::scene::HeadlessRun {
    let mut r = deform_core::scene::HeadlessRun::new(scene, &workspace().join("scenes")).unwrap();
    for i in 1..=ticks {
        r.step_to(i as f64 * 2e-3);
    }
    r
}

fn toml_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_shipped_scene_loads() {
    let files = toml_files(&workspace().join("scenes"));
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for want in [
        "half-ellipse-shell",
        "ring",
        "holed-cylinder-grasp",
        "ellipsoid",
        "ring-two-contacts",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "scenes/{want}.toml missing"
        );
    }
    for f in files {
        let scene = Scene::load(&f).unwrap_or_else(|e| panic!("{e}"));
        // The file name is the scene name, so the shm namespace is predictable.
        assert_eq!(scene.name, f.file_stem().unwrap().to_string_lossy());
        // Every shipped scene is documented at its top.
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(
            text.starts_with("# "),
            "{} has no header comment",
            f.display()
        );
        // Table I material.
        assert_eq!(scene.material.youngs_pa, 3.0e6);
        assert_eq!(scene.material.poisson, 0.47);
    }
}

#[test]
fn paper_scenes_use_table_one_epsilon_and_effects() {
    let load = |n: &str| Scene::load(workspace().join("scenes").join(format!("{n}.toml"))).unwrap();
    // Table I: epsilon 0.5, 1, 0.5 mm for shell, ring, cylinder.
    assert_eq!(load("half-ellipse-shell").model.epsilon_m, 0.0005);
    assert_eq!(load("ring").model.epsilon_m, 0.001);
    assert_eq!(load("holed-cylinder-grasp").model.epsilon_m, 0.0005);
    // The shell has 5 outer + 5 inner anchors (Figs. 5 and 8).
    let shell = load("half-ellipse-shell");
    assert_eq!(
        (shell.anchors.outer, shell.anchors.inner),
        (Some(5), Some(5))
    );
    // The convex base model uses straight beams only.
    let e = load("ellipsoid").effects;
    assert!(e.straight_beams && !e.circular_beams && !e.tangential_load && !e.multi_contact);
    // The grasp has three tools and multi-contact; fingers close one after another.
    let g = load("holed-cylinder-grasp");
    assert_eq!(g.tools.len(), 3);
    assert!(g.effects.multi_contact);
    let starts: Vec<f64> = g.tools[1..]
        .iter()
        .map(|t| t.motion.as_ref().unwrap().start_s())
        .collect();
    assert!(starts[0] > 0.0 && starts[1] > starts[0]);
}

/// The expectations sit in each bad scene's header:
/// `# expect-key: K`, `# expect-line: N`, `# expect: substring of the message`.
fn expectation(text: &str, tag: &str) -> String {
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("# {tag}: ")))
        .unwrap_or_else(|| panic!("missing `# {tag}:` header"))
        .trim()
        .to_string()
}

#[test]
fn each_bad_scene_fails_with_its_own_message() {
    let files = toml_files(&workspace().join("tests/data/bad-scenes"));
    assert!(files.len() >= 12, "a dozen malformed scenes expected");
    let mut messages = Vec::new();
    let mut mismatches = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let label = f.file_name().unwrap().to_string_lossy().into_owned();
        let err = match std::panic::catch_unwind(|| Scene::from_toml_str(&text, &label)) {
            Ok(Ok(_)) => panic!("{label}: loaded, but it is malformed"),
            Ok(Err(e)) => e,
            Err(_) => panic!("{label}: the loader panicked"),
        };
        let msg = err.to_string();
        assert!(
            msg.starts_with(&format!("{label}:{}:{}: ", err.line, err.column)),
            "{msg}"
        );
        let want = expectation(&text, "expect");
        if err.key != expectation(&text, "expect-key")
            || err.line.to_string() != expectation(&text, "expect-line")
            || !msg.contains(&want)
        {
            mismatches.push(format!(
                "{label}: got `{msg}`, expected key {} line {} containing `{want}`",
                expectation(&text, "expect-key"),
                expectation(&text, "expect-line")
            ));
        }
        messages.push(msg);
    }
    assert!(mismatches.is_empty(), "{}", mismatches.join("\n"));
    // Specific: no two files produce the same message.
    let mut sorted = messages.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), messages.len(), "{messages:#?}");
}

#[test]
fn a_missing_file_is_an_io_error_naming_the_path() {
    let e = Scene::load("/nonexistent/scene.toml").unwrap_err();
    assert!(matches!(e.problem, SceneProblem::Io(_)));
    assert!(
        e.to_string()
            .starts_with("/nonexistent/scene.toml:1:1: <file>: cannot read")
    );
}

#[test]
fn motions_are_continuous_and_repeat() {
    let s = Scene::load(workspace().join("scenes/ring.toml")).unwrap();
    let m = s.device.motion.unwrap();
    let MotionSpec::PressHoldRelease {
        travel_m, press_s, ..
    } = m
    else {
        panic!("ring.toml presses and holds");
    };
    let p0 = m.position(0.0);
    // continuity: no jump larger than the press speed allows over 1 ms steps, over two cycles
    let mut prev = p0;
    for i in 1..8000 {
        let p = m.position(i as f64 * 1e-3);
        let d =
            ((p[0] - prev[0]).powi(2) + (p[1] - prev[1]).powi(2) + (p[2] - prev[2]).powi(2)).sqrt();
        assert!(
            d <= travel_m / press_s * 1e-3 + 1e-12,
            "jump {d} at step {i}"
        );
        prev = p;
    }
    // the cycle is 3.5 s: it repeats
    for t in [0.3, 1.2, 2.4, 3.1] {
        let (a, b) = (m.position(t), m.position(t + 3.5));
        assert!((a[2] - b[2]).abs() < 1e-12);
    }
}

/// Every shipped scene runs headless through its scripted press (3 s at 200 Hz) with finite,
/// bounded forces and displacements, and actually touches the object.
#[test]
fn every_shipped_scene_runs_headless() {
    use deform_core::scene::HeadlessRun;
    let dir = workspace().join("scenes");
    for f in toml_files(&dir) {
        let scene = Scene::load(&f).unwrap();
        let mut run =
            HeadlessRun::new(&scene, &dir).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let size = {
            let p = run.model().object().mesh().positions();
            let (mut lo, mut hi) = (p[0], p[0]);
            for q in p {
                lo = lo.inf(q);
                hi = hi.sup(q);
            }
            (hi - lo).norm()
        };
        let (mut max_force, mut max_disp, mut touched) = (0.0f64, 0.0f64, false);
        for i in 1..=600 {
            run.step_to(i as f64 / 200.0);
            let out = run.output();
            touched |= !out.regions.is_empty();
            for f in &out.tool_forces {
                assert!(
                    f.iter().all(|x| x.is_finite()),
                    "{}: non-finite force",
                    scene.name
                );
                max_force = max_force.max(f.norm());
            }
            if i % 50 == 0 {
                for d in run.interpolate() {
                    assert!(
                        d.iter().all(|x| x.is_finite()),
                        "{}: non-finite displacement",
                        scene.name
                    );
                    max_disp = max_disp.max(d.norm());
                }
            }
        }
        eprintln!(
            "{}: max tool force {max_force:.3} N, max vertex displacement {max_disp:.3e} m",
            scene.name
        );
        assert!(
            touched,
            "{}: the scripted motion never touches the object",
            scene.name
        );
        assert!(
            max_force > 0.0 && max_force < 1e3,
            "{}: max force {max_force} N",
            scene.name
        );
        assert!(
            max_disp > 0.0 && max_disp < 0.1 * size,
            "{}: max displacement {max_disp} m",
            scene.name
        );
    }
}
mod effects;
mod pipeline;
mod scene_format;
