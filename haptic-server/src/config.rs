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
//! full press           device (0, 0, -0.0005): 0.5 mm indentation (about 4 N), held 0.4 s
//! cycle                press 0.4 s, hold 0.4 s, release 0.4 s, rest 0.3 s (1.5 s)
//! ```
//!
//! Scene files (`--scene FILE`) are not supported by the server yet: `run` rejects them with
//! a clear error (the TOML scene format is a later issue).
use deform_core::contact::Probe;
use deform_core::mesh::generators::RingParameters;
use deform_core::model::ModelParameters;

use crate::device::SimulatedParameters;
use crate::math::{Iso3, Real};
use crate::rt::{RtRequest, ServoConfig};

/// Which device driver to use.
#[derive(Debug, Clone, PartialEq)]
pub enum DeviceChoice {
    /// The simulated PHANTOM with a scripted motion.
    Simulated(SimulatedParameters),
    /// A real PHANTOM through OpenHaptics (feature `openhaptics`); the HD device name
    /// (`None` = the default device).
    OpenHaptics(Option<String>),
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
    /// The object (the paper's ring).
    pub ring: RingParameters,
    /// The model's knobs.
    pub model: ModelParameters,
    /// Telemetry period \[s\]. Default 0.1 (10 Hz).
    pub telemetry_period_s: Real,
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
            ring: RingParameters::default(),
            model: ModelParameters::default(),
            telemetry_period_s: 0.1,
        }
    }
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self::default_ring()
    }
}
