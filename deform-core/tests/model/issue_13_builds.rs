//! Issue 13 (builds part): the `skeleton` tier's region builds can run elsewhere than in the
//! tick (`physical::builds`), and the tick keeps a bounded, continuous force while one is under
//! way.
//!
//! The bug: a region's build (global compliance, anchor responses, cross compliances) ran in
//! the tick that needed it; with 64 anchors on the ring that is several periods at 4-10 kHz.
//! The haptic server now runs the builds on a builder thread; here a test service stands for
//! it and delivers each build a fixed number of ticks late, so the outcome is deterministic.
use deform_core::contact::ToolState;
use deform_core::math::{Iso3, Vec3};
use deform_core::physical::{BuildRequest, BuildResult, BuildService, InlineBuilds};
use deform_core::physics::{Physics, TickOutput, region_builds_on_this_thread};
use deform_core::scene::Scene;
use deform_core::tiers::SceneModel;
use std::path::Path;

fn slide() -> (Scene, SceneModel) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut scene = Scene::load(root.join("scenes/study/scale-slide.toml")).unwrap();
    // quick in a debug build: every 8th of the scene's 64 anchors, five times its tolerance (a
    // build every 5 ms of sliding); the server's own run of the scene is scripts/scale.sh
    scene.model.rebuild_tolerance_m = 5e-4;
    if let Some(points) = &mut scene.anchors.points {
        *points = points.iter().step_by(8).copied().collect();
    }
    let object = scene.build_object(&root).unwrap();
    let model = scene.build_model(object, None).unwrap();
    (scene, model)
}

/// Builds in `submit` (on this thread) but hands each result out `delay` receives later.
struct Delayed {
    inner: InlineBuilds,
    delay: usize,
    waiting: Vec<(usize, BuildResult)>,
    now: usize,
}

impl BuildService for Delayed {
    fn submit(&mut self, request: &BuildRequest) -> bool {
        if !self.inner.submit(request) {
            return false;
        }
        let mut r = *BuildResult::boxed();
        assert!(self.inner.receive(&mut r));
        self.waiting.push((self.now + self.delay, r));
        true
    }
    fn receive(&mut self, into: &mut BuildResult) -> bool {
        // called until false once per tick: the clock advances on the false
        if let Some(i) = self.waiting.iter().position(|(due, _)| *due <= self.now) {
            *into = self.waiting.remove(i).1;
            return true;
        }
        self.now += 1;
        false
    }
}

/// The felt force of every tick of the first 0.9 s of the scene at 1 kHz (the approach and
/// 0.6 s of the slide).
fn forces(model: &mut SceneModel, scene: &Scene) -> Vec<Vec3> {
    let probe = scene.probes()[0];
    let mut tool = ToolState {
        world_t_tool: Iso3::identity(),
        probe,
        velocity: Vec3::zeros(),
    };
    let mut out = TickOutput::for_physics(model, 1);
    let mut f = Vec::new();
    for k in 0..900 {
        let t = k as f64 * 1e-3;
        tool.move_to(scene.scripted_tool_position(0, t).unwrap(), 1e-3);
        model.step(&[tool], &mut out);
        assert!(!out.faults.non_finite_output);
        f.push(out.tool_forces[0]);
    }
    f
}

fn largest_step(f: &[Vec3]) -> f64 {
    f.windows(2)
        .map(|w| (w[1] - w[0]).norm())
        .fold(0.0, f64::max)
}

#[test]
fn an_inline_service_gives_exactly_the_inline_builds_forces() {
    let (scene, mut plain) = slide();
    let (_, mut served) = slide();
    let SceneModel::Skeleton(m) = &mut served else {
        panic!("the scene uses the skeleton tier");
    };
    let service = InlineBuilds::new(m.solver().clone(), 4);
    m.set_build_service(Some(Box::new(service)), 0);
    let before = region_builds_on_this_thread();
    let a = forces(&mut plain, &scene);
    let b = forces(&mut served, &scene);
    assert_eq!(a, b, "bit for bit");
    assert!(a.iter().any(|f| f.norm() > 0.05), "the slide pressed");
    // the builds ran on this thread, counted once each (the two runs built alike)
    let SceneModel::Skeleton(m) = &served else {
        unreachable!()
    };
    assert!(m.builds() > 20, "{} builds", m.builds());
    assert_eq!(region_builds_on_this_thread() - before, 2 * m.builds());
}

#[test]
fn a_late_build_keeps_the_force_bounded_and_continuous() {
    let (scene, mut inline) = slide();
    let reference = forces(&mut inline, &scene);
    for delay in [2, 20] {
        let (_, mut late) = slide();
        let SceneModel::Skeleton(m) = &mut late else {
            panic!("the scene uses the skeleton tier");
        };
        let service = Delayed {
            inner: InlineBuilds::new(m.solver().clone(), 1),
            delay,
            waiting: Vec::new(),
            now: 0,
        };
        m.set_build_service(Some(Box::new(service)), 256);
        let f = forces(&mut late, &scene);
        let SceneModel::Skeleton(m) = &late else {
            unreachable!()
        };
        assert!(m.builds() > 20, "delay {delay}: {} builds", m.builds());
        let peak = reference.iter().map(|f| f.norm()).fold(0.0, f64::max);
        let worst = f
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        println!(
            "delay {delay}: largest step {:.4} N (inline {:.4} N), largest difference {:.4} N of a {peak:.3} N peak",
            largest_step(&f),
            largest_step(&reference),
            worst
        );
        // bounded: never above the inline slide's peak by more than the difference allowed
        // below; continuous: no tick-to-tick step beyond the slide's own (the motion's) by
        // more than a quarter, the whole run within 5 % of the peak of the inline forces (a
        // build 20 ticks late is 20 ms of sliding at 90 mm/s, about 18 rebuild tolerances)
        assert!(
            largest_step(&f) <= 1.25 * largest_step(&reference),
            "delay {delay}"
        );
        assert!(worst <= 0.05 * peak, "delay {delay}: {worst} N");
        assert!(f.iter().all(|x| x.norm() <= 1.05 * peak));
    }
}
