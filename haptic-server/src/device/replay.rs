//! The `replay` driver: plays the device motion of a recording (`deform record`, format
//! `shm_protocol::record`: MCAP, or the earlier bincode files, told apart by their magic)
//! back, tick for tick.
//!
//! ```text
//! load (setup, may block and allocate)   every `device` sample of the file, in the order
//!                                         recorded: position, orientation, velocity, buttons
//! read k (allocation-free)                state = sample[min(k, n - 1)]    (k-th read since open)
//! after the last sample                   the last pose is held; `ended()` turns true once,
//!                                         the supervisor reports it (and stops the run when
//!                                         no --duration-s was given)
//! velocity                                the recorded velocity (`measured_velocity`), not an
//!                                         estimate
//! write                                   accepted and kept (last_force), like a device with
//!                                         nobody holding it: the replayed motion does not
//!                                         react to the force
//! ```
//!
//! Frames: a recording holds WORLD-frame positions (the server publishes the tool in the
//! world). This driver's device frame is that world frame, so the server serves it with
//! `world_T_device` = identity and the replayed `device` frames carry the recorded positions
//! bit for bit. Its workspace sphere (about the world origin) is the smallest one holding
//! every recorded position plus 1 mm, so a replay never reads as out of the workspace.
//! Limits (peak force, torque, stiffness): the simulated PHANTOM Premium 1.5/6DOF's.
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use shm_protocol::DeviceFrame;
use shm_protocol::record::{RecordReadError, RecordReader, RecordedSample};

use super::{
    DeviceCalibrateError, DeviceFault, DeviceInfo, DeviceOpenError, DeviceState, ForceCommand,
    HapticDevice,
};
use crate::math::{Iso3, Real, Vec3};

/// Margin added to the recording's largest radius for the workspace sphere \[m\].
pub const WORKSPACE_MARGIN_M: Real = 1e-3;

/// Why a recording cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayLoadError {
    /// The file cannot be read or is not a recording of this build. Fix: see the inner error
    /// (give a file written by `deform record` with this build).
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The reader's error.
        source: RecordReadError,
    },
    /// The recording holds no `device` sample (it was recorded without the device topic, or
    /// before the server ran). Fix: record a session with the server running.
    #[error(
        "{path}: the recording holds no device sample; record a session with the server running"
    )]
    NoDeviceSamples {
        /// The file.
        path: PathBuf,
    },
    /// A recorded device sample is not finite (writers scrub, so the file is damaged or not
    /// from this system). Fix: record again.
    #[error("{path}: device sample {index} is not finite; the recording is damaged")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Index of the sample among the device samples.
        index: usize,
    },
    /// A recorded device sample holds a value out of its physical range
    /// (`shm_protocol::range`: a position over 10 m, a speed over 100 m/s, a tool count over
    /// the capacity). Fix: record again; the file is damaged or not from this system.
    #[error("{path}: device sample {index} is out of range: {why}; the recording is damaged")]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// Index of the sample among the device samples.
        index: usize,
        /// The first value out of range.
        why: shm_protocol::range::RangeError,
    },
}

/// One recorded device reading.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    pose: Iso3,
    velocity: Vec3,
    buttons: u32,
}

/// The replay device (module docs).
#[derive(Debug, Clone)]
pub struct ReplayDevice {
    info: DeviceInfo,
    samples: Vec<Sample>,
    next: usize,
    open: bool,
    enabled: bool,
    velocity: Vec3,
    last_force: Vec3,
    ended: Arc<AtomicBool>,
    played: Arc<AtomicU64>,
}

impl ReplayDevice {
    /// Loads every `device` sample of the recording at `path`.
    ///
    /// # Errors
    ///
    /// [`ReplayLoadError`].
    pub fn load(path: &Path) -> Result<Self, ReplayLoadError> {
        let read_err = |source| ReplayLoadError::Read {
            path: path.to_owned(),
            source,
        };
        let mut reader = RecordReader::open(path).map_err(read_err)?;
        let mut frames = Vec::new(); // rt-ok: setup (load), not the servo thread
        while let Some(entry) = reader.next_entry().map_err(read_err)? {
            if let RecordedSample::Device(d) = entry.sample {
                frames.push(d.to_frame());
            }
        }
        Self::from_frames(&frames).map_err(|e| match e {
            ReplayLoadError::NoDeviceSamples { .. } => ReplayLoadError::NoDeviceSamples {
                path: path.to_owned(),
            },
            ReplayLoadError::NonFinite { index, .. } => ReplayLoadError::NonFinite {
                path: path.to_owned(),
                index,
            },
            ReplayLoadError::OutOfRange { index, why, .. } => ReplayLoadError::OutOfRange {
                path: path.to_owned(),
                index,
                why,
            },
            other => other,
        })
    }

    /// A replay of `frames` (in order): their `position`, `orientation`, `velocity` and
    /// `buttons`.
    ///
    /// # Errors
    ///
    /// [`ReplayLoadError::NoDeviceSamples`] for no frame, [`ReplayLoadError::NonFinite`] for a
    /// non-finite one (`path` is empty).
    pub fn from_frames(frames: &[DeviceFrame]) -> Result<Self, ReplayLoadError> {
        if frames.is_empty() {
            return Err(ReplayLoadError::NoDeviceSamples {
                path: PathBuf::new(),
            });
        }
        let mut samples = Vec::with_capacity(frames.len());
        let mut radius: Real = 0.0;
        for (index, f) in frames.iter().enumerate() {
            let finite = f
                .position
                .iter()
                .chain(&f.orientation)
                .chain(&f.velocity)
                .all(|x| x.is_finite());
            if !finite {
                return Err(ReplayLoadError::NonFinite {
                    path: PathBuf::new(),
                    index,
                });
            }
            // every value in its physical range (the orientation aside: it is renormalised
            // below, as older recordings carry an all-zero one)
            let ranged = DeviceFrame {
                orientation: [0.0, 0.0, 0.0, 1.0],
                ..*f
            };
            if let Err(why) = shm_protocol::range::check_device(&ranged) {
                return Err(ReplayLoadError::OutOfRange {
                    path: PathBuf::new(),
                    index,
                    why,
                });
            }
            let [x, y, z, w] = f.orientation;
            let q = Quaternion::new(w, x, y, z);
            // Keep the recorded quaternion's bits when it is a unit one (the server wrote a
            // UnitQuaternion); renormalise anything else (and the all-zero default).
            let rotation = if (q.norm() - 1.0).abs() < 1e-9 {
                UnitQuaternion::new_unchecked(q)
            } else if q.norm() > 0.0 {
                UnitQuaternion::new_normalize(q)
            } else {
                UnitQuaternion::identity()
            };
            let [px, py, pz] = f.position;
            radius = radius.max((px * px + py * py + pz * pz).sqrt());
            samples.push(Sample {
                pose: Iso3::from_parts(Translation3::new(px, py, pz), rotation),
                velocity: Vec3::new(f.velocity[0], f.velocity[1], f.velocity[2]),
                buttons: f.buttons,
            });
        }
        let mut info = DeviceInfo::phantom_premium_1_5_6dof();
        info.name = "replay (PHANTOM Premium 1.5/6DOF limits)".to_owned();
        info.workspace_radius_m = radius + WORKSPACE_MARGIN_M;
        Ok(Self {
            info,
            samples,
            next: 0,
            open: false,
            enabled: false,
            velocity: Vec3::zeros(),
            last_force: Vec3::zeros(),
            ended: Arc::new(AtomicBool::new(false)),
            played: Arc::new(AtomicU64::new(0)),
        })
    }

    /// Recorded samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there is no sample (never true: loading refuses an empty recording).
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// A flag that turns true when a read finds the recording played out (the last pose is
    /// then held). Shared: the supervisor keeps a clone while the servo owns the device.
    pub fn ended_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.ended)
    }

    /// A counter of the samples played so far (shared like [`ReplayDevice::ended_flag`]).
    pub fn played_counter(&self) -> Arc<AtomicU64> {
        Arc::clone(&self.played)
    }

    /// The last force written \[N\] (device frame).
    pub fn last_force(&self) -> Vec3 {
        self.last_force
    }
}

impl HapticDevice for ReplayDevice {
    fn info(&self) -> &DeviceInfo {
        &self.info
    }

    fn open(&mut self) -> Result<(), DeviceOpenError> {
        if self.open {
            return Err(DeviceOpenError::AlreadyOpen);
        }
        self.open = true;
        self.next = 0;
        self.ended.store(false, Ordering::Relaxed);
        self.played.store(0, Ordering::Relaxed);
        Ok(())
    }

    fn calibrate(&mut self) -> Result<(), DeviceCalibrateError> {
        if self.open {
            Ok(())
        } else {
            Err(DeviceCalibrateError::NotOpen)
        }
    }

    fn enable_forces(&mut self, on: bool) -> Result<(), DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        self.enabled = on;
        if !on {
            self.last_force = Vec3::zeros();
        }
        Ok(())
    }

    fn forces_enabled(&self) -> bool {
        self.enabled
    }

    fn read(&mut self, t_ns: u64, state: &mut DeviceState) -> Result<(), DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        let last = self.samples.len().saturating_sub(1);
        let Some(s) = self.samples.get(self.next.min(last)).copied() else {
            return Err(DeviceFault::NotOpen);
        };
        if self.next < self.samples.len() {
            self.next += 1;
            self.played.store(self.next as u64, Ordering::Relaxed);
        } else {
            self.ended.store(true, Ordering::Relaxed);
        }
        state.time_ns = t_ns;
        state.device_t_tool = s.pose;
        state.buttons = s.buttons;
        self.velocity = s.velocity;
        Ok(())
    }

    fn write(&mut self, command: &ForceCommand) -> Result<(), DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        self.last_force = if self.enabled {
            command.force
        } else {
            Vec3::zeros()
        };
        Ok(())
    }

    fn measured_velocity(&self) -> Option<Vec3> {
        Some(self.velocity)
    }

    fn close(&mut self) {
        self.enabled = false;
        self.open = false;
        self.last_force = Vec3::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(n: usize) -> Vec<DeviceFrame> {
        (0..n)
            .map(|k| DeviceFrame {
                position: [0.01 * k as f64, -0.002, 0.15 + 1e-7 * k as f64],
                orientation: [0.0, 0.0, 0.0, 1.0],
                velocity: [0.1, 0.0, -0.2],
                buttons: k as u32 & 1,
                ..DeviceFrame::default()
            })
            .collect()
    }

    #[test]
    fn replay_reads_each_frame_in_order_then_holds_the_last() {
        let f = frames(3);
        let mut d = ReplayDevice::from_frames(&f).unwrap();
        let ended = d.ended_flag();
        d.open().unwrap();
        let mut s = DeviceState::default();
        for (k, frame) in f.iter().enumerate() {
            d.read(k as u64, &mut s).unwrap();
            let p = s.device_t_tool.translation.vector;
            assert_eq!([p.x, p.y, p.z], frame.position);
            assert_eq!(s.buttons, frame.buttons);
            assert_eq!(d.measured_velocity(), Some(Vec3::new(0.1, 0.0, -0.2)));
            assert!(!ended.load(Ordering::Relaxed));
        }
        d.read(10, &mut s).unwrap();
        assert!(ended.load(Ordering::Relaxed), "the end is flagged");
        let p = s.device_t_tool.translation.vector;
        assert_eq!([p.x, p.y, p.z], f[2].position, "the last pose is held");
        assert!(d.info().workspace_radius_m >= 0.15);
    }

    /// An MCAP recording (what `deform record` writes) and a bincode one of the same frames
    /// load the same replay.
    #[test]
    fn mcap_and_bincode_recordings_load_the_same_frames() {
        use shm_protocol::record::{
            McapRecordWriter, RecordEntry, RecordHeader, RecordWriter, RecordedSample,
        };
        let f = frames(5);
        let dir = std::env::temp_dir().join(format!("replay-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (mcap, old) = (dir.join("r.mcap"), dir.join("r.bskrec"));
        let header = RecordHeader::new("p", "ring", 0);
        let mut w = McapRecordWriter::create(&mcap, &header, Default::default()).unwrap();
        let mut b = RecordWriter::create(&old, &header).unwrap();
        for (k, frame) in f.iter().enumerate() {
            let e = RecordEntry {
                received_ns: k as u64,
                sample: RecordedSample::Device(frame.into()),
            };
            w.write(&e).unwrap();
            b.write(&e).unwrap();
        }
        drop(w.finish().unwrap());
        b.flush().unwrap();
        drop(b);
        let from_mcap = ReplayDevice::load(&mcap).unwrap();
        let from_old = ReplayDevice::load(&old).unwrap();
        assert_eq!(
            from_mcap.samples,
            ReplayDevice::from_frames(&f).unwrap().samples
        );
        assert_eq!(from_mcap.samples, from_old.samples);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn empty_or_non_finite_recordings_are_refused() {
        assert!(matches!(
            ReplayDevice::from_frames(&[]),
            Err(ReplayLoadError::NoDeviceSamples { .. })
        ));
        let mut f = frames(4);
        f[2].velocity[1] = f64::NAN;
        assert!(matches!(
            ReplayDevice::from_frames(&f),
            Err(ReplayLoadError::NonFinite { index: 2, .. })
        ));
        // out of its physical range: a position 1e6 m away, a speed of 1e4 m/s
        let mut f = frames(4);
        f[1].position[0] = 1e6;
        let e = ReplayDevice::from_frames(&f).unwrap_err();
        assert!(
            matches!(e, ReplayLoadError::OutOfRange { index: 1, .. }),
            "{e}"
        );
        let mut f = frames(4);
        f[3].velocity = [0.0, 0.0, -1e4];
        assert!(matches!(
            ReplayDevice::from_frames(&f),
            Err(ReplayLoadError::OutOfRange { index: 3, .. })
        ));
    }
}
