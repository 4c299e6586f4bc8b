//! Scenes: what to simulate, read from a strict TOML file.
//!
//! A scene names the object (a parametric generator with its dimensions, or a mesh file), its
//! material, its anchors and support, the tools and what drives them (the device, or a scripted
//! finger), the device and its settings, the rates, the model knobs, and the list of **effects**
//! it calls for. The servo tick and the worker frame are assembled from that list when the scene
//! loads: an effect the scene does not call for is not simulated at all.
//!
//! ```text
//! name = "ring"                          # scene name: the shared-memory namespace beamskel/<name>/
//! [object]    kind = "ring" | "half_ellipse_shell" | "holed_cylinder" | "ellipsoid" | "mesh"
//!             + the generator's dimensions [m] (all optional: the defaults are the paper's objects)
//! [material]  youngs_pa, poisson, density_kg_m3 (optional)
//! [anchors]   outer = N, inner = N            or   points = [[x, y, z], ...]
//! [support]   bottom_height_m                 vertices this close to the lowest point are fixed
//! [[tools]]   name, shape = "sphere" | "capsule", radius_m, half_length_m, driven_by = "device" | "script",
//!             motion = { ... } (for driven_by = "script": a finger of a scripted hand)
//! [device]    driver = "simulated" | "replay" | "openhaptics", noise_m, quantisation_m, motion = { ... },
//!             axes = "y_up" | "z_up", workspace_centre_m
//! [rates]     servo_hz (100 ..= 10000), graphics_hz (1 ..= 240)
//! [model]     anchor_motion, depth_share_gamma, rebuild_tolerance_m, beam_width_fraction, epsilon_m,
//!             damping_ns_per_m, friction_coefficient
//! [effects]   contact_force = "linear" | "duffing" (required), and the booleans contact_damping,
//!             friction, straight_beams, circular_beams, tangential_load, multi_contact,
//!             log_falloff, torque (absent = off)
//! ```
//!
//! Motions (`kind`): `press_hold_release` (from a start point along a direction by `travel_m`,
//! with approach / press / hold / release / pause durations \[s\], optionally repeating),
//! `keyframes` (`keys = [[t_s, x, y, z], ...]`, piecewise linear), `sweep` (back and forth
//! between two points with a period), `sinusoid` (about a centre along a direction with an
//! amplitude and a frequency). Every motion may start after `start_s`.
//!
//! Parsing is strict: an unknown key, a missing value, a value of the wrong type, an
//! out-of-range number or a contradictory combination is a [`SceneLoadError`] that names the
//! file, the line and column, the key, and what would be valid. Units are SI and every key that
//! carries a dimension says it in its suffix (`_m`, `_s`, `_hz`, `_pa`).
mod build;
mod parse;
mod types;

pub use build::{HeadlessRun, LoadPhase, SceneBuildError};

pub use parse::{MAX_SCENE_ANCHORS, MAX_SCENE_TOOLS, SceneLoadError, SceneProblem};
pub use types::*;
