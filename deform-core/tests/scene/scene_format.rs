//! `docs/scene-format.md` documents every key of the scene format and every name a key can
//! take (`kind = "ring"`, `shape = "capsule"`, ...), each in backticks.
//!
//! The keys come from serde itself, not from a list kept here: every scene type denies unknown
//! fields, so deserializing a table with an unknown key fails with serde's list of the valid
//! ones, and an unknown enum name fails with the list of the valid names. A key added to a type
//! in `deform_core::scene` is therefore missing from the page until the page says it. On top, the
//! shipped scenes (`scenes/`, `scenes/*/`) and a scene filled with every optional key, every
//! object and every motion are serialized and walked, so a key of a table this test does not
//! name by type is caught too.
use std::collections::BTreeSet;
use std::fmt::Debug;

use deform_core::scene::*;
use serde::de::DeserializeOwned;

use super::{toml_files, workspace};

const UNKNOWN: &str = "__not_a_scene_key__";

fn doc() -> String {
    let path = workspace().join("docs/scene-format.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The names serde lists after "expected" in an unknown-field or unknown-variant message.
fn expected_names(message: &str) -> Vec<String> {
    let (_, after) = message
        .split_once("expected")
        .unwrap_or_else(|| panic!("not serde's list of valid names: {message}"));
    let names: Vec<String> = after
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    assert!(!names.is_empty(), "no names in: {message}");
    names
}

/// The keys of the table type `T` (for an internally tagged enum, of its variant `kind`).
fn fields<T: DeserializeOwned + Debug>(kind: Option<&str>) -> Vec<String> {
    let mut t = toml::Table::new();
    if let Some(k) = kind {
        t.insert("kind".into(), toml::Value::String(k.into()));
    }
    t.insert(UNKNOWN.into(), toml::Value::Integer(0));
    let e = toml::Value::Table(t)
        .try_into::<T>()
        .expect_err("an unknown key must be rejected");
    let message = e.message().to_string();
    assert!(
        message.contains("unknown field") && message.contains(UNKNOWN),
        "{message}"
    );
    let mut names = expected_names(&message);
    if kind.is_some() {
        names.push("kind".into());
    }
    names
}

/// The names a value of the enum `T` can take (a unit enum's strings, or a tagged enum's kinds).
fn variants<T: DeserializeOwned + Debug>(tagged: bool) -> Vec<String> {
    let value = if tagged {
        let mut t = toml::Table::new();
        t.insert("kind".into(), toml::Value::String(UNKNOWN.into()));
        toml::Value::Table(t)
    } else {
        toml::Value::String(UNKNOWN.into())
    };
    let e = value
        .try_into::<T>()
        .expect_err("an unknown name must be rejected");
    let message = e.message().to_string();
    assert!(message.contains("unknown variant"), "{message}");
    expected_names(&message)
}

/// Every key and every name of the scene types, as serde spells them.
fn serde_names() -> BTreeSet<String> {
    let mut all = Vec::new();
    all.extend(fields::<Scene>(None));
    all.extend(fields::<MaterialSpec>(None));
    all.extend(fields::<AnchorSpec>(None));
    all.extend(fields::<SupportSpec>(None));
    all.extend(fields::<ToolSpec>(None));
    all.extend(fields::<DeviceSpec>(None));
    all.extend(fields::<RateSpec>(None));
    all.extend(fields::<ModelSpec>(None));
    all.extend(fields::<EffectSpec>(None));
    all.extend(fields::<deform_core::scene::FaultSpec>(None));
    // the fault kinds are string values the parser checks, named like variants
    all.extend(
        deform_core::scene::FAULT_KINDS
            .iter()
            .map(|k| (*k).to_owned()),
    );
    let objects = variants::<ObjectSpec>(true);
    for kind in &objects {
        all.extend(fields::<ObjectSpec>(Some(kind)));
    }
    all.extend(objects);
    let motions = variants::<MotionSpec>(true);
    for kind in &motions {
        all.extend(fields::<MotionSpec>(Some(kind)));
    }
    all.extend(motions);
    all.extend(variants::<ToolShape>(false));
    all.extend(variants::<DrivenBy>(false));
    all.extend(variants::<DriverKind>(false));
    all.extend(variants::<ModelKind>(false));
    all.extend(variants::<AnchorMotion>(false));
    all.extend(variants::<ContactForceLaw>(false));
    all.into_iter().collect()
}

/// Every motion, with every key set.
fn every_motion() -> Vec<MotionSpec> {
    vec![
        MotionSpec::PressHoldRelease {
            from: [0.0, 0.0, 0.1],
            direction: [0.0, 0.0, -1.0],
            travel_m: 0.01,
            start_s: 0.1,
            press_s: 1.0,
            hold_s: 1.0,
            release_s: 1.0,
            pause_s: 0.5,
            repeat: true,
        },
        MotionSpec::Keyframes {
            keys: vec![[0.0, 0.0, 0.0, 0.1], [1.0, 0.0, 0.0, 0.09]],
            start_s: 0.1,
            repeat: true,
        },
        MotionSpec::Sweep {
            from: [0.0, 0.0, 0.1],
            to: [0.0, 0.0, 0.09],
            period_s: 2.0,
            start_s: 0.1,
        },
        MotionSpec::Sinusoid {
            centre: [0.0, 0.0, 0.1],
            direction: [0.0, 0.0, 1.0],
            amplitude_m: 0.001,
            frequency_hz: 2.0,
            start_s: 0.1,
        },
    ]
}

/// Every object, with every key set.
fn every_object() -> Vec<ObjectSpec> {
    vec![
        ObjectSpec::Ring {
            major_radius_m: 0.06,
            tube_radius_m: 0.01,
        },
        ObjectSpec::HalfEllipseShell {
            semi_axis_xy_m: 0.13,
            semi_axis_z_m: 0.1,
            wall_m: 0.01,
        },
        ObjectSpec::HoledCylinder {
            outer_radius_m: 0.04,
            inner_radius_m: 0.03,
            height_m: 0.1,
        },
        ObjectSpec::Ellipsoid {
            semi_axes_m: [0.06, 0.06, 0.04],
        },
        ObjectSpec::Mesh {
            path: "object.obj".into(),
            has_hole: true,
        },
    ]
}

/// The shipped scenes, and scenes with every optional key, object and motion (serialization
/// does not validate, so one scene may hold what a valid one could not).
fn example_scenes() -> Vec<Scene> {
    let root = workspace().join("scenes");
    let mut files = toml_files(&root);
    for entry in std::fs::read_dir(&root).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            files.extend(toml_files(&p));
        }
    }
    assert!(files.len() >= 5, "{files:?}");
    let mut scenes: Vec<Scene> = files
        .iter()
        .map(|f| Scene::load(f).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    let mut full = scenes[0].clone();
    full.material.density_kg_m3 = Some(1100.0);
    full.faults = deform_core::scene::FAULT_KINDS
        .iter()
        .map(|k| deform_core::scene::FaultSpec {
            kind: (*k).to_owned(),
            start_s: 0.5,
            end_s: Some(0.7),
        })
        .collect();
    full.anchors = AnchorSpec {
        outer: Some(6),
        inner: Some(4),
        points: Some(vec![[0.0, 0.0, 0.0]]),
    };
    let tool = ToolSpec {
        name: "finger".into(),
        shape: ToolShape::Capsule,
        radius_m: 0.008,
        half_length_m: Some(0.01),
        driven_by: DrivenBy::Script,
        motion: None,
    };
    full.tools = every_motion()
        .into_iter()
        .map(|m| ToolSpec {
            motion: Some(m),
            ..tool.clone()
        })
        .collect();
    full.device.motion = Some(every_motion()[0].clone());
    for object in every_object() {
        scenes.push(Scene {
            object,
            ..full.clone()
        });
    }
    scenes
}

/// Every key of `v`, and every string value except free text (names, descriptions, paths).
fn walk(v: &toml::Value, key: Option<&str>, out: &mut BTreeSet<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                out.insert(k.clone());
                walk(v, Some(k), out);
            }
        }
        toml::Value::Array(a) => a.iter().for_each(|v| walk(v, key, out)),
        toml::Value::String(s) if !matches!(key, Some("name" | "description" | "path")) => {
            out.insert(s.clone());
        }
        _ => {}
    }
}

fn serialized_names() -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for s in example_scenes() {
        let v = toml::Value::try_from(&s).unwrap_or_else(|e| panic!("{}: {e}", s.name));
        walk(&v, None, &mut out);
    }
    out
}

/// The names `doc` does not mention in backticks.
fn undocumented<'a>(doc: &str, names: impl IntoIterator<Item = &'a String>) -> Vec<String> {
    names
        .into_iter()
        .filter(|n| !doc.contains(&format!("`{n}`")))
        .cloned()
        .collect()
}

#[test]
fn serde_lists_every_key_of_the_scene_types() {
    let names = serde_names();
    // The derivation found what the types are known to have (a sanity check of the method,
    // not the list: a new key is found without being named here).
    for known in [
        "name",
        "effects",
        "youngs_pa",
        "density_kg_m3",
        "points",
        "bottom_height_m",
        "half_length_m",
        "quantisation_m",
        "graphics_hz",
        "precompute_level",
        "torque",
        "major_radius_m",
        "semi_axes_m",
        "has_hole",
        "press_hold_release",
        "keys",
        "frequency_hz",
        "kind",
        "capsule",
        "script",
        "openhaptics",
        "skeleton",
        "precomputed",
        "released_end",
        "duffing",
    ] {
        assert!(names.contains(known), "`{known}` not derived: {names:?}");
    }
    assert!(!names.contains(UNKNOWN));
    assert!(names.len() >= 90, "{} names: {names:?}", names.len());
    // Whatever the serialized scenes hold, serde lists (no table escapes the derivation).
    let serialized = serialized_names();
    let extra: Vec<&String> = serialized.difference(&names).collect();
    assert!(
        extra.is_empty(),
        "keys or names of a type this test does not ask serde about: {extra:?}"
    );
}

#[test]
fn every_scene_key_and_name_is_in_docs_scene_format_md() {
    let doc = doc();
    let mut names = serde_names();
    names.extend(serialized_names());
    let missing = undocumented(&doc, &names);
    assert!(
        missing.is_empty(),
        "docs/scene-format.md does not mention, in backticks: {missing:?}"
    );
    // The check can fail: the page without one of its keys misses exactly that key.
    let without = doc.replace("`poisson`", "poisson");
    assert_eq!(undocumented(&without, &names), vec!["poisson".to_string()]);
}

#[test]
fn the_minimal_scene_of_docs_scene_format_md_loads_and_touches() {
    let doc = doc();
    let (_, rest) = doc
        .split_once("## A minimal scene")
        .expect("the page has a minimal scene");
    let (_, rest) = rest.split_once("```toml\n").expect("in a toml block");
    let (text, _) = rest.split_once("```").unwrap();
    let scene =
        Scene::from_toml_str(text, "docs/scene-format.md").unwrap_or_else(|e| panic!("{e}"));
    // What the page says the defaults are.
    assert_eq!(scene.anchors, AnchorSpec::default());
    assert_eq!(scene.anchors.outer, Some(6));
    assert_eq!(scene.support.bottom_height_m, 0.002);
    assert_eq!(
        (scene.rates.servo_hz, scene.rates.graphics_hz),
        (1000.0, 60.0)
    );
    assert_eq!(scene.model.kind, ModelKind::Skeleton);
    assert_eq!(scene.model.precompute_level, 1);
    assert_eq!(scene.model.anchor_motion, AnchorMotion::DepthShare);
    assert_eq!(scene.model.depth_share_gamma, 1.0);
    assert_eq!(scene.model.rebuild_tolerance_m, 0.0005);
    assert_eq!(scene.model.beam_width_fraction, 0.2);
    assert_eq!(scene.model.epsilon_m, 0.0005);
    assert_eq!(scene.model.damping_ns_per_m, 2.0);
    assert_eq!(scene.model.friction_coefficient, 0.3);
    assert_eq!(
        scene.object,
        ObjectSpec::Ellipsoid {
            semi_axes_m: [0.06, 0.06, 0.04]
        }
    );
    let run = super::run_ticks(&scene, 500);
    assert!(
        !run.output().regions.is_empty(),
        "the minimal scene's probe touches the ellipsoid after 1 s"
    );
}
