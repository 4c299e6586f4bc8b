//! `cargo run --release -p fem --example probe -- SCENE.toml X Y Z [LEVELS] [FIRST]`: a 10 mm
//! sphere pressed 1 mm at the point, per level.
use std::sync::Arc;

use deform_core::scene::Scene;
use fem::{Load, StudyOptions, converge};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let scene = Scene::load(&a[1]).expect("scene");
    let at = [
        a[2].parse().unwrap(),
        a[3].parse().unwrap(),
        a[4].parse().unwrap(),
    ];
    let levels = a.get(5).map_or(3, |s| s.parse().unwrap());
    let first = a.get(6).map_or(0, |s| s.parse().unwrap());
    let load = Load::Sphere {
        at,
        radius: 0.01,
        depth: 0.001,
    };
    let opts = StudyOptions {
        levels,
        first_level: first,
        queries: vec![],
        uniform: false,
        progress: Some(Arc::new(|p: &fem::Progress| eprintln!("{p:?}"))),
    };
    let c = converge(&scene, &load, &opts).expect("study");
    for l in &c.levels {
        println!(
            "level {} dofs {} el {} mesh {:.2}s asm {:.2}s fac {:.2}s sol {:.2}s re {:.3}s mem {:.0} MB  F {:?} u {:?} a {:?}",
            l.level,
            l.dofs,
            l.elements,
            l.mesh_s,
            l.assemble_s,
            l.factor_s,
            l.solve_s,
            l.resolve_s,
            l.peak_bytes as f64 / 1e6,
            l.reaction_n,
            l.load_point_u,
            l.contact_radius_m
        );
    }
    println!("{}", serde_json::to_string(&c.estimate).unwrap());
}
