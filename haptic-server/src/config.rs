//! The server configuration and the built-in default scene.
//!
//! Without `--scene`, `haptic-server run` serves the paper's S2 rubber ring (torus, major
//! radius 60 mm, tube radius 10 mm, 2304 triangles, lowest point on the ground at the origin,
//! axis along y) pressed radially at its top by a 10 mm sphere that the simulated PHANTOM
//! drives in a repeating press-hold-release:
//!
//! ```text
//! ring top             world (0, 0, 0.140) m
//! world_T_device       translation (0, 0, 0.150): device origin = sphere touching the top
//! probe rest           device (0, 0, +0.010): 10 mm gap
//! full press           device (0, 0, -0.0003): 0.3 mm indentation (5.6 N), held 0.4 s
//! cycle                press 0.4 s, hold 0.4 s, release 0.4 s, rest 0.3 s (1.5 s)
//! ```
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

use deform_core::contact::Probe;
use deform_core::mesh::generators::RingParameters;
use deform_core::model::ModelParameters;
use deform_core::scene::{DrivenBy, DriverKind, Scene};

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
    /// The object and its model.
    pub object: ObjectSource,
    /// Telemetry period \[s\]. Default 0.1 (10 Hz).
    pub telemetry_period_s: Real,
    /// Before the servo loop starts, wait up to this long \[s\] for a mesh worker (a
    /// publisher on the `mesh` topic), so a run's duration covers the worker's frames
    /// (`haptic-server launch` asks for it). Default `None`: start at once. Startup only:
    /// once running, the loop never waits on anyone.
    pub await_worker_s: Option<Real>,
}

impl ServerConfig {
    /// The default scene (module docs).
    pub fn default_ring() -> Self {
        Self {
            scene_name: "ring".to_owned(),
            prefix: shm_protocol::names::DEFAULT_PREFIX.to_owned(),
            duration_s: None,
            rt: RtRequest::NONE,
            device: DeviceChoice::Simulated(SimulatedParameters::default()),
            servo: ServoConfig {
                world_t_device: Iso3::translation(0.0, 0.0, 0.150),
                probe: Probe::Sphere { radius: 0.010 },
                ..ServoConfig::default()
            },
            object: ObjectSource::Ring {
                ring: RingParameters::default(),
                model: ModelParameters::default(),
            },
            telemetry_period_s: 0.1,
            await_worker_s: None,
        }
    }
}

/// Where the object comes from.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // built once per run; boxing buys nothing
pub enum ObjectSource {
    /// The built-in default: the paper's ring with default model parameters.
    Ring {
        /// Ring dimensions.
        ring: RingParameters,
        /// Model knobs.
        model: ModelParameters,
    },
    /// A scene file.
    Scene {
        /// The parsed scene.
        scene: Box<Scene>,
        /// Folder relative mesh paths are resolved against.
        base_dir: PathBuf,
    },
}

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
        let file = path.display().to_string();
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
        let origin = scene
            .device
            .motion
            .as_ref()
            .map_or([0.0; 3], |m| m.position(0.0));
        let origin = Point3::new(origin[0], origin[1], origin[2]);
        let mut c = Self::default_ring();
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
        c.scene_name.clone_from(&scene.name);
        c.device = device;
        c.servo.rate_hz = scene.rates.servo_hz;
        c.servo.probe = probe;
        c.servo.world_t_device = if matches!(c.device, DeviceChoice::Replay(_)) {
            Iso3::identity()
        } else {
            Iso3::translation(origin.x, origin.y, origin.z)
        };
        if scene.tools.len() > 1 {
            c.servo.scripted = Some(ScriptedTools {
                scene: Arc::new(scene.clone()),
                device_tool,
            });
        }
        c.object = ObjectSource::Scene {
            base_dir: path.parent().map_or_else(PathBuf::new, Path::to_path_buf),
            scene: Box::new(scene),
        };
        Ok(c)
    }
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self::default_ring()
    }
}
