//! A proptest-driven run of the whole servo tick (issue 12, item 6): random objects of every
//! parametric kind with random sizes, the `paper` or the `skeleton` tier, a random probe and a
//! random press, played headless through the scene's own pipeline (`HeadlessRun`: contact
//! detection, the tier, the scene's force effects), tick by tick. For every case:
//!
//! - every tick's tool forces and anchor displacements are finite;
//! - the worker's surface field at the deepest moment is finite;
//! - once the probe is back where it started, above the object, the force is exactly zero.
//!
//! A press may go through a thin wall, into a hole or off an edge: those are the hard cases.
//! Cases: `FUZZ_CASES` (default 24; each builds an object and plays 1 s of 1 kHz ticks).
use deform_core::scene::{HeadlessRun, Scene};
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(24)
}

/// One random case: the object's kind and three size fractions, the tier, the probe's radius,
/// where it presses (fractions of the object's half width) and how far it travels.
#[derive(Debug, Clone)]
struct Case {
    kind: usize,
    size: [f64; 3],
    skeleton: bool,
    probe_radius: f64,
    offset: [f64; 2],
    travel: f64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        0usize..4,
        [0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64],
        any::<bool>(),
        0.004..0.015f64,
        [-1.0..1.0f64, -1.0..1.0f64],
        0.0005..0.012f64,
    )
        .prop_map(
            |(kind, size, skeleton, probe_radius, offset, travel)| Case {
                kind,
                size,
                skeleton,
                probe_radius,
                offset,
                travel,
            },
        )
}

/// The scene of `c` as TOML, the object's top height and its half width \[m\].
fn scene_text(c: &Case) -> (String, f64, f64) {
    let lerp = |f: f64, lo: f64, hi: f64| lo + f * (hi - lo);
    let [a, b, s] = c.size;
    let (object, top, half, hole) = match c.kind {
        0 => {
            let major = lerp(a, 0.03, 0.10);
            let tube = lerp(b, 0.1, 0.3) * major;
            (
                format!("kind = \"ring\"\nmajor_radius_m = {major}\ntube_radius_m = {tube}\n"),
                2.0 * (major + tube),
                major + tube,
                true,
            )
        }
        1 => {
            let xy = lerp(a, 0.05, 0.20);
            let z = lerp(b, 0.04, 0.15);
            let wall = lerp(s, 0.003, 0.25 * xy.min(z));
            (
                format!(
                    "kind = \"half_ellipse_shell\"\nsemi_axis_xy_m = {xy}\nsemi_axis_z_m = {z}\nwall_m = {wall}\n"
                ),
                z,
                xy,
                true,
            )
        }
        2 => {
            let outer = lerp(a, 0.02, 0.08);
            let inner = lerp(b, 0.3, 0.8) * outer;
            let height = lerp(s, 0.03, 0.15);
            (
                format!(
                    "kind = \"holed_cylinder\"\nouter_radius_m = {outer}\ninner_radius_m = {inner}\nheight_m = {height}\n"
                ),
                height,
                outer,
                true,
            )
        }
        _ => {
            let axes = [
                lerp(a, 0.02, 0.10),
                lerp(b, 0.02, 0.10),
                lerp(s, 0.02, 0.08),
            ];
            (
                format!(
                    "kind = \"ellipsoid\"\nsemi_axes_m = [{}, {}, {}]\n",
                    axes[0], axes[1], axes[2]
                ),
                2.0 * axes[2],
                axes[0].min(axes[1]),
                false,
            )
        }
    };
    let anchors = if hole {
        "outer = 6\ninner = 4\n"
    } else {
        "outer = 8\n"
    };
    let effects = if hole {
        "contact_force = \"duffing\"\nstraight_beams = true\ncircular_beams = true\ntangential_load = true\nlog_falloff = true\n"
    } else {
        "contact_force = \"duffing\"\nstraight_beams = true\nlog_falloff = true\n"
    };
    let tier = if c.skeleton { "skeleton" } else { "paper" };
    let r = c.probe_radius;
    let from = [
        c.offset[0] * 0.8 * half,
        c.offset[1] * 0.8 * half,
        top + r + 0.002,
    ];
    let text = format!(
        "# a random case of tests/fuzz_tick.rs\n\
         name = \"fuzz-tick\"\n\
         description = \"random press\"\n\
         [object]\n{object}\n\
         [material]\nyoungs_pa = 3.0e6\npoisson = 0.47\n\
         [anchors]\n{anchors}\n\
         [model]\nkind = \"{tier}\"\n\
         [[tools]]\nname = \"probe\"\nshape = \"sphere\"\nradius_m = {r}\ndriven_by = \"device\"\n\
         [device]\ndriver = \"simulated\"\n\
         motion = {{ kind = \"press_hold_release\", from = [{}, {}, {}], direction = [0.0, 0.0, -1.0], travel_m = {}, press_s = 0.3, hold_s = 0.1, release_s = 0.3, pause_s = 0.3, repeat = false }}\n\
         [effects]\n{effects}",
        from[0],
        from[1],
        from[2],
        0.002 + c.travel
    );
    (text, top, half)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn any_press_on_any_object_stays_finite_and_lets_go(c in case()) {
        let (text, _, _) = scene_text(&c);
        let scene = match Scene::from_toml_str(&text, "fuzz-tick.toml") {
            Ok(s) => s,
            // a combination the scene format refuses (a typed error, said plainly) is not a
            // servo case
            Err(e) => return Err(TestCaseError::reject(e.to_string())),
        };
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
        let mut run = match HeadlessRun::new(&scene, &dir) {
            Ok(r) => r,
            Err(e) => return Err(TestCaseError::reject(e.to_string())),
        };
        let dt = 1e-3;
        let mut deepest = (0.0f64, 0usize);
        for i in 1..=1000usize {
            run.step_to(i as f64 * dt);
            let out = run.output();
            for f in &out.tool_forces {
                prop_assert!(f.iter().all(|x| x.is_finite()), "tick {i}: force {f} ({c:?})");
            }
            for u in &out.anchor_displacements {
                prop_assert!(u.iter().all(|x| x.is_finite()), "tick {i}: anchor {u} ({c:?})");
            }
            let f = out.tool_forces.first().map_or(0.0, |f| f.norm());
            if f > deepest.0 {
                deepest = (f, i);
            }
            if i == 450 {
                // the hold: the surface the worker would draw
                let field = run.interpolate();
                prop_assert!(
                    field.iter().all(|u| u.iter().all(|x| x.is_finite())),
                    "the surface field is not finite ({c:?})"
                );
            }
        }
        // the press ended at 0.7 s; the probe has been back above the object since
        let f = run.output().tool_forces.first().map_or(0.0, |f| f.norm());
        prop_assert_eq!(f, 0.0, "force {} N after the release ({:?})", f, c);
    }
}

#[test]
fn the_generated_scenes_load() {
    // one case of each kind with middling sizes: the generator writes valid scenes
    for kind in 0..4 {
        let c = Case {
            kind,
            size: [0.5, 0.5, 0.5],
            skeleton: true,
            probe_radius: 0.01,
            // the tube's top is an annulus: press it between its rings
            offset: [if kind == 2 { 0.85 } else { 0.0 }, 0.0],
            travel: 0.002,
        };
        let (text, top, _) = scene_text(&c);
        let scene = Scene::from_toml_str(&text, "fuzz-tick.toml").unwrap_or_else(|e| panic!("{e}"));
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
        let mut run = HeadlessRun::new(&scene, &dir).unwrap();
        // the press reaches 2 mm into the object at its deepest (0.3-0.4 s): a force is felt
        run.step_to(0.35);
        let f = run.output().tool_forces[0].norm();
        assert!(f > 0.0, "kind {kind} (top {top}): no force at the deepest");
    }
}
