//! The server configuration and the built-in default scene.
//!
//! Without `--scene`, `haptic-server run` serves the shipped `scenes/ring.toml`, embedded in
//! the binary at compile time ([`DEFAULT_SCENE_TOML`]): the paper's rubber ring pressed
//! radially at its top by a 10 mm sphere that the simulated PHANTOM drives in a repeating
//! press-hold-release. There is one path from a scene to a running servo, and the default is
//! a scene like any other: `run` and `run --scene scenes/ring.toml` publish the same thing.
//!
//! With `--scene FILE` the server serves a TOML scene (`deform_core::scene`, strict parser with
//! file:line errors): its object, material, anchors, model knobs and effects (the pipeline
//! holds exactly the effects the scene calls for), its servo rate, and its device. Exactly
//! one tool is device-driven (its force goes to the device); every other tool is
//! script-driven (`driven_by = "script"`, the fingers of a scripted hand) and follows
//! `Scene::scripted_tool_position(i, t)` on the servo's own clock
//! ([`ScriptedTools`]). The `simulated` driver plays the scene's motion (the device origin
//! is mapped to the motion's start point, so the motion stays inside the PHANTOM's
//! workspace) with the scene's noise and quantisation; `openhaptics` maps the device origin
//! to the motion's start (or the world origin); `replay` (with `--recording FILE`) plays a
//! recorded session back with `world_T_device` = identity (the recorded positions are world
//! positions). A scene with no device-driven tool, or more than one, is rejected.
use std::path::{Path, PathBuf};
use std::sync::Arc;

use deform_core::pipeline::ServoPipeline;
use deform_core::scene::{DrivenBy, DriverKind, Scene};
use deform_core::tiers::SceneModel;
use fem::precompute::SceneModelError;

use crate::device::{Script, SimulatedParameters};
use crate::math::{Iso3, Point3, Real};
use crate::rt::tick::ScriptedTools;
use crate::rt::{RtRequest, ServoConfig};

/// Which device driver to use.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // built once per run; boxing buys nothing
pub enum DeviceChoice {
    /// The simulated PHANTOM with a scripted motion.
    Simulated(SimulatedParameters),
    /// A real PHANTOM through OpenHaptics (feature `openhaptics`); the HD device name
    /// (`None` = the default device).
    OpenHaptics(Option<String>),
    /// A recorded session played back (`device::ReplayDevice`); the recording (`None`: not
    /// given yet - `run` then refuses with the fix, `--recording FILE`).
    Replay(Option<PathBuf>),
}

/// Everything `haptic-server run` needs.
#[derive(Debug, Clone, PartialEq)]
pub struct ServerConfig {
    /// Scene name: the namespace component of the service names. Default `"ring"`.
    pub scene_name: String,
    /// Service-name prefix. Default `"beamskel"`; tests use a unique one.
    pub prefix: String,
    /// Run time \[s\]; `None` = until SIGINT/SIGTERM.
    pub duration_s: Option<Real>,
    /// Real-time setup to ask for. Default none (`--rt` asks for FIFO 80 + mlockall + pin).
    pub rt: RtRequest,
    /// The device driver.
    pub device: DeviceChoice,
    /// The tick (rate, world_T_device, probe, limiter).
    pub servo: ServoConfig,
    /// The scene served: object, material, anchors, model knobs, effects.
    pub scene: Box<Scene>,
    /// Folder the scene's relative mesh paths are resolved against.
    pub base_dir: PathBuf,
    /// Telemetry period \[s\]. Default 0.1 (10 Hz).
    pub telemetry_period_s: Real,
    /// Before the servo loop starts, wait up to this long \[s\] for a mesh worker (a
    /// publisher on the `mesh` topic), so a run's duration covers the worker's frames
    /// (`haptic-server launch` asks for it). Default `None`: start at once. Startup only:
    /// once running, the loop never waits on anyone.
    pub await_worker_s: Option<Real>,
    /// Faults to inject (the scene's `[[faults]]` at its servo rate, then every
    /// `--inject-fault KIND@START..END`): the device wraps every driver in
    /// `device::FaultInjecting` with them; `panic-publisher` and `panic-supervisor` are the
    /// supervisor's. Default none.
    pub inject: Vec<crate::device::FaultWindow>,
    /// Run the `skeleton` tier's region builds on the servo thread (in the tick) instead of the
    /// builder thread (`rt::builds`). Default false.
    pub inline_builds: bool,
}

/// The built-in default scene: `scenes/ring.toml`, embedded at compile time.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../scenes/ring.toml");

/// The file name the embedded default scene reports in messages.
pub const DEFAULT_SCENE_FILE: &str = "scenes/ring.toml (built in)";

/// Why a scene cannot be served.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneConfigError {
    /// The file does not parse or validate (the message names file, line and fix).
    #[error("{0}")]
    Load(String),
    /// The scene asks for something the server does not do yet. Fix: see the message.
    #[error("{file}: {what} is not supported by haptic-server yet")]
    Unsupported {
        /// The scene file.
        file: String,
        /// What.
        what: &'static str,
    },
}

impl ServerConfig {
    /// The configuration serving the scene file at `path`.
    ///
    /// # Errors
    ///
    /// [`SceneConfigError`].
    pub fn from_scene(path: &Path) -> Result<Self, SceneConfigError> {
        let scene = Scene::load(path).map_err(|e| SceneConfigError::Load(e.to_string()))?;
        let base_dir = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
        Self::serving(scene, &path.display().to_string(), base_dir)
    }

    /// The configuration serving the built-in default scene ([`DEFAULT_SCENE_TOML`]).
    pub fn default_scene() -> Self {
        let scene = Scene::from_toml_str(DEFAULT_SCENE_TOML, DEFAULT_SCENE_FILE)
            .expect("the embedded scenes/ring.toml loads (tested by default_scene_is_ring_toml)");
        Self::serving(scene, DEFAULT_SCENE_FILE, PathBuf::new()).expect(
            "the embedded scenes/ring.toml is servable (tested by default_scene_is_ring_toml)",
        )
    }

    /// The configuration serving `scene` (`file` names it in messages; `base_dir` resolves its
    /// relative mesh paths).
    ///
    /// # Errors
    ///
    /// [`SceneConfigError::Unsupported`] for a scene the server cannot serve.
    pub fn serving(scene: Scene, file: &str, base_dir: PathBuf) -> Result<Self, SceneConfigError> {
        let file = file.to_owned();
        let unsupported = |what| SceneConfigError::Unsupported {
            file: file.clone(),
            what,
        };
        let device_tools: Vec<usize> = scene
            .tools
            .iter()
            .enumerate()
            .filter(|(_, t)| t.driven_by == DrivenBy::Device)
            .map(|(i, _)| i)
            .collect();
        let device_tool = match device_tools.as_slice() {
            [i] => *i,
            [] => return Err(unsupported("a scene without a device-driven tool")),
            _ => {
                return Err(unsupported(
                    "more than one device-driven tool (one PHANTOM drives one tool)",
                ));
            }
        };
        let probe = scene
            .probes()
            .get(device_tool)
            .copied()
            .ok_or_else(|| unsupported("a scene without a tool"))?;
        // the workspace's centre: the scene's `workspace_centre_m`, else the motion's start,
        // else (a real device's scene without either) over the object's top
        let origin = match (&scene.device.workspace_centre_m, &scene.device.motion) {
            (Some(c), _) => *c,
            (None, Some(m)) => m.position(0.0),
            (None, None) => hover_over_object(&scene, &base_dir, &probe),
        };
        let origin = Point3::new(origin[0], origin[1], origin[2]);
        let device = match scene.device.driver {
            DriverKind::Simulated => {
                let spec = scene
                    .device
                    .motion
                    .clone()
                    .ok_or_else(|| unsupported("a simulated device without a motion"))?;
                let mut p = SimulatedParameters {
                    script: Script::Motion { spec, origin },
                    noise_std_m: scene.device.noise_m,
                    ..SimulatedParameters::default()
                };
                if scene.device.quantisation_m > 0.0 {
                    p.info.position_resolution_m = scene.device.quantisation_m;
                }
                DeviceChoice::Simulated(p)
            }
            DriverKind::Openhaptics => DeviceChoice::OpenHaptics(None),
            DriverKind::Replay => DeviceChoice::Replay(None),
        };
        let world_t_device = if matches!(device, DeviceChoice::Replay(_)) {
            Iso3::identity()
        } else {
            Iso3::translation(origin.x, origin.y, origin.z)
        };
        let scripted = (scene.tools.len() > 1).then(|| ScriptedTools {
            scene: Arc::new(scene.clone()),
            device_tool,
        });
        let inject = crate::device::faulty::scene_windows(&scene.faults, scene.rates.servo_hz);
        Ok(Self {
            scene_name: scene.name.clone(),
            prefix: shm_protocol::names::DEFAULT_PREFIX.to_owned(),
            duration_s: None,
            rt: RtRequest::NONE,
            device,
            servo: ServoConfig {
                rate_hz: scene.rates.servo_hz,
                world_t_device,
                probe,
                scripted,
                ..ServoConfig::default()
            },
            scene: Box::new(scene),
            base_dir,
            telemetry_period_s: 0.1,
            await_worker_s: None,
            inject,
            inline_builds: false,
        })
    }
}

impl ServerConfig {
    /// The scene's physics: its object, its model tier (`[model] kind`) and exactly the force
    /// effects it calls for. The one way a scene becomes the servo's physics (the server, its
    /// tests and benches). The `precomputed` tier's response tables are read from the cache
    /// (`fem::precompute::default_cache_dir`) or computed, with a progress line on stderr.
    ///
    /// # Errors
    ///
    /// [`SceneModelError`] when the object, the model or the precomputation fails.
    pub fn physics(&self) -> Result<ServoPipeline<SceneModel>, SceneModelError> {
        let tables = fem::precompute::scene_tables(
            &self.scene,
            &self.base_dir,
            &fem::precompute::default_cache_dir(),
            &mut progress_line("precomputing the response tables", "solves"),
        )?;
        if let Some((_, report)) = &tables {
            tracing::info!(
                dofs = report.dofs,
                solves = report.solves,
                build_s = report.build_s,
                solves_s = report.solves_s,
                table_bytes = report.table_bytes,
                cached = report.cached,
                "precomputed tier ready"
            );
        }
        let object = self.scene.build_object(&self.base_dir)?;
        let model = self.scene.build_model(object, tables.map(|(t, _)| t))?;
        Ok(ServoPipeline::new(
            model,
            &self.scene.effects,
            self.scene.effect_coefficients(),
        ))
    }
}

/// A progress callback that prints `what: done/total unit` on stderr at most every 0.5 s, and
/// only when stderr is a terminal.
fn progress_line(what: &'static str, unit: &'static str) -> impl FnMut(usize, usize) {
    use std::io::IsTerminal;
    let tty = std::io::stderr().is_terminal();
    let mut last = std::time::Instant::now();
    move |done, total| {
        if tty && (done == total || last.elapsed().as_secs_f64() > 0.5) {
            last = std::time::Instant::now();
            eprint!("\r{what}: {done}/{total} {unit}");
            if done == total {
                eprintln!();
            }
        }
    }
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self::default_scene()
    }
}

/// A point 10 mm above the object's top with the probe's clearance, centred on it
/// horizontally (the scene's origin when the object cannot be built: the server reports that
/// error itself when it builds the object).
fn hover_over_object(
    scene: &Scene,
    base_dir: &Path,
    probe: &deform_core::contact::Probe,
) -> [Real; 3] {
    let Ok(object) = scene.build_object(base_dir) else {
        return [0.0; 3];
    };
    let (lo, hi) = object.bbox();
    let reach = match probe {
        deform_core::contact::Probe::Sphere { radius } => *radius,
        deform_core::contact::Probe::Capsule {
            radius,
            half_length,
        } => radius + half_length,
    };
    [
        0.5 * (lo.x + hi.x),
        0.5 * (lo.y + hi.y),
        hi.z + reach + 0.010,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_is_ring_toml() {
        let built_in = ServerConfig::default_scene();
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/ring.toml");
        let shipped = ServerConfig::from_scene(&file).unwrap();
        assert_eq!(built_in.scene, shipped.scene);
        assert_eq!(built_in.servo, shipped.servo);
        assert_eq!(built_in.device, shipped.device);
        assert_eq!(built_in.scene_name, "ring");
    }

    /// `[device] workspace_centre_m` places the device's workspace centre in the scene (else the
    /// motion's start does), and `axes` parses; a non-finite centre is a scene error.
    #[test]
    fn the_scene_places_the_devices_workspace() {
        let text = DEFAULT_SCENE_TOML.replace(
            "[device]\n",
            "[device]\nworkspace_centre_m = [0.01, 0.02, 0.2]\naxes = \"z_up\"\n",
        );
        assert_ne!(
            text, DEFAULT_SCENE_TOML,
            "the ring scene has a [device] table"
        );
        let dir = std::env::temp_dir().join(format!("hs-workspace-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("ring.toml");
        std::fs::write(&file, &text).unwrap();
        let c = ServerConfig::from_scene(&file).unwrap();
        let t = c.servo.world_t_device.translation.vector;
        assert!(
            (t - crate::math::Vec3::new(0.01, 0.02, 0.2)).norm() < 1e-15,
            "{t:?}"
        );
        assert_eq!(
            c.scene.device.axes,
            Some(deform_core::scene::DeviceAxes::ZUp)
        );
        std::fs::write(&file, text.replace("[0.01, 0.02, 0.2]", "[0.01, nan, 0.2]")).unwrap();
        let e = ServerConfig::from_scene(&file).unwrap_err().to_string();
        assert!(e.contains("workspace_centre_m"), "{e}");
        // a real device's scene without a centre or a motion hovers over the object's top
        // (the ring's top at 0.14 m, the 10 mm sphere, 10 mm clearance)
        let real = DEFAULT_SCENE_TOML
            .replace("driver = \"simulated\"", "driver = \"openhaptics\"")
            .lines()
            .filter(|l| !l.starts_with("motion"))
            .collect::<Vec<_>>()
            .join("\n");
        std::fs::write(&file, &real).unwrap();
        let c = ServerConfig::from_scene(&file).unwrap();
        let t = c.servo.world_t_device.translation.vector;
        assert!(
            (t - crate::math::Vec3::new(0.0, 0.0, 0.16)).norm() < 1e-6,
            "{t:?}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
