//! # haptic-server
//!
//! The hard-real-time half of the system: device abstraction and drivers, the servo loop,
//! the force limiter, and publishing over shared memory.
//!
//! - [`device`]: the [`HapticDevice`](device::HapticDevice) trait, the shared velocity
//!   estimator, the [`ForceLimiter`](device::ForceLimiter), the simulated driver, the
//!   OpenHaptics driver (feature `openhaptics`) and the driver conformance suite;
//! - [`rt`]: clock, statistics, real-time setup, the tick ([`rt::Servo`]) and its loop;
//! - the physics the tick calls is `deform_core::physics::Physics`: the scene's model tier and
//!   force effects, built by [`config::ServerConfig::physics`];
//! - [`ipc`]: the servo thread's publishers;
//! - [`supervisor`]: the non-real-time side - services, scene snapshot, telemetry at 10 Hz,
//!   signals, the run summary;
//! - [`watchdog`]: the supervisor's check that the servo thread still ticks;
//! - [`config`]: the server configuration and the default scene.
//!
//! Rules of the servo thread (docs/runtime.md §2): no heap allocation after start, no locks, no
//! logging or formatting, absolute deadlines, every overrun counted.

pub mod cli;
pub mod command;
pub mod config;
pub mod device;
pub mod ipc;
pub mod rt;
pub mod supervisor;
pub mod watchdog;

/// The math aliases of `deform-core` (`Real = f64`, `Vec3`, `Point3`, `Iso3`, ...).
pub use deform_core::math;
