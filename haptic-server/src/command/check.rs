//! `haptic-server run --device openhaptics --check`: opens the device (calibration
//! included), prints what it is (model, limits, workspace, calibration), runs a zero-force
//! loop for [`CHECK_DURATION_S`] on the device's own frames and prints the measured rate, then
//! releases it. Nothing is published; no scene is loaded. docs/real-device.md.
use crate::cli::{DeviceArg, RunArgs};
use crate::device::{DeviceFault, DeviceOpenError, ForceCommand, HapticDevice};
use crate::math::Real;

/// Length of the zero-force loop \[s\].
pub const CHECK_DURATION_S: Real = 5.0;

/// Why the check failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CheckRunError {
    /// `--check` without `--device openhaptics`. Fix: add it.
    #[error("--check checks a real device: use it with --device openhaptics")]
    NotADevice,
    /// The driver is not compiled in. Fix: rebuild with `--features openhaptics`.
    #[error(
        "the openhaptics driver is not compiled in; rebuild with `--features openhaptics` (docs/real-device.md)"
    )]
    DriverMissing,
    /// The device did not open (the message names the fix: SDK, cable, calibration).
    #[error("opening the device failed: {0}")]
    Open(#[from] DeviceOpenError),
    /// The device refused force output.
    #[error("enabling force output failed: {0}")]
    Enable(DeviceFault),
    /// No frame came from the device's scheduler. Fix: check the cable and the device's
    /// power, and that no other program holds the device.
    #[error(
        "the device's scheduler delivered no frame; check the cable and power, and that no other program holds the device"
    )]
    NoFrames,
}

impl CheckRunError {
    /// Whether the error is the user's input (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            CheckRunError::NotADevice | CheckRunError::DriverMissing
        )
    }
}

/// What the check found.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// The lines describing the device (model, limits, workspace, calibration).
    pub device_lines: Vec<String>,
    /// Frames of the zero-force loop.
    pub frames: u64,
    /// Its length \[s\].
    pub elapsed_s: Real,
    /// Frames per second measured.
    pub rate_hz: Real,
    /// Reads (or waits) that reported a fault.
    pub faulted: u64,
    /// The last fault seen.
    pub last_fault: Option<DeviceFault>,
}

impl CheckReport {
    /// Every line to print.
    pub fn lines(&self) -> Vec<String> {
        let mut v = self.device_lines.clone();
        v.push(format!(
            "zero-force loop: {} frames in {:.2} s = {:.1} Hz measured, {} faulted reads{}",
            self.frames,
            self.elapsed_s,
            self.rate_hz,
            self.faulted,
            self.last_fault
                .map_or_else(String::new, |f| format!(" (last: {f})"))
        ));
        v
    }
}

/// Runs the zero-force loop on an open device for `duration_s`: wait for a frame, read,
/// write zero. Returns (frames, elapsed \[s\], faulted, last fault).
pub fn zero_force_loop<D: HapticDevice>(
    dev: &mut D,
    duration_s: Real,
) -> (u64, Real, u64, Option<DeviceFault>) {
    let now = crate::rt::sys::monotonic_now_ns;
    let start = now();
    let end = start + (duration_s.max(0.0) * 1e9) as u64;
    let (mut frames, mut faulted, mut last, mut misses) = (0u64, 0u64, None, 0u32);
    let mut state = crate::device::DeviceState::default();
    while now() < end && misses < 50 {
        match dev.wait_frame(20_000_000) {
            Ok(t) => {
                frames += 1;
                misses = 0;
                if let Err(f) = dev.read(t, &mut state) {
                    faulted += 1;
                    last = Some(f);
                }
                let _ = dev.write(&ForceCommand::zero());
            }
            Err(f) => {
                faulted += 1;
                misses += 1;
                last = Some(f);
            }
        }
    }
    let elapsed = (now() - start) as Real * 1e-9;
    (frames, elapsed, faulted, last)
}

/// Checks `dev`: open (calibration included), describe, zero-force loop, close.
///
/// # Errors
///
/// [`CheckRunError`].
pub fn check_device<D: HapticDevice>(
    mut dev: D,
    describe: impl FnOnce(&D) -> Vec<String>,
    duration_s: Real,
) -> Result<CheckReport, CheckRunError> {
    dev.open()?;
    let device_lines = describe(&dev);
    if let Err(f) = dev.enable_forces(true) {
        dev.close();
        return Err(CheckRunError::Enable(f));
    }
    let _ = dev.write(&ForceCommand::zero());
    let (frames, elapsed_s, faulted, last_fault) = zero_force_loop(&mut dev, duration_s);
    let _ = dev.write(&ForceCommand::zero());
    let _ = dev.enable_forces(false);
    dev.close();
    if frames == 0 {
        return Err(CheckRunError::NoFrames);
    }
    Ok(CheckReport {
        device_lines,
        frames,
        elapsed_s,
        rate_hz: if elapsed_s > 0.0 {
            frames as Real / elapsed_s
        } else {
            0.0
        },
        faulted,
        last_fault,
    })
}

/// The description of an open OpenHaptics device.
#[cfg(feature = "openhaptics")]
pub fn describe_openhaptics(d: &crate::device::openhaptics::OpenHapticsDevice) -> Vec<String> {
    use crate::device::Clocking;
    use crate::device::openhaptics::{CONTINUOUS_WINDOW_S, CalibrationOutcome};
    let i = d.info();
    let c = d.hd_frame().centre_hd_mm;
    let rate = match i.clocking {
        Clocking::DeviceClocked { rate_hz } => rate_hz,
        Clocking::SelfClocked => 0.0,
    };
    let calibration = match d.calibration_outcome() {
        CalibrationOutcome::Calibrated => "calibrated".to_owned(),
        CalibrationOutcome::Updated { style } => {
            format!("was out of date; updated (HD calibration style {style:#x})")
        }
        CalibrationOutcome::Unknown => "not checked".to_owned(),
    };
    vec![
        format!("model: {}", i.name),
        format!(
            "limits: peak {:.2} N, continuous {:.2} N (enforced over {CONTINUOUS_WINDOW_S} s), stiffness {:.0} N/m, damping {:.1} N*s/m",
            i.max_force_n,
            i.max_continuous_force_n,
            i.nominal_stiffness_n_per_m,
            i.nominal_damping_n_s_per_m
        ),
        format!(
            "workspace: reach {:.3} m around the usable-workspace centre ({:.1}, {:.1}, {:.1}) mm (HD frame: y up, z towards you; reported z up)",
            i.workspace_radius_m, c.x, c.y, c.z
        ),
        format!(
            "dof: {} in, 3 out (force only); device rate {rate:.0} Hz; velocity from the device: {}",
            i.dof_in,
            if d.reports_velocity() {
                "yes"
            } else {
                "no (estimated)"
            }
        ),
        format!("calibration: {calibration}"),
    ]
}

/// `haptic-server run --device openhaptics --check`.
///
/// # Errors
///
/// [`CheckRunError`].
pub fn execute(args: &RunArgs) -> Result<CheckReport, CheckRunError> {
    if args.device != Some(DeviceArg::Openhaptics) {
        return Err(CheckRunError::NotADevice);
    }
    #[cfg(feature = "openhaptics")]
    {
        let dev = crate::device::openhaptics::OpenHapticsDevice::new(None);
        let report = check_device(dev, describe_openhaptics, CHECK_DURATION_S)?;
        for l in report.lines() {
            println!("{l}");
        }
        Ok(report)
    }
    #[cfg(not(feature = "openhaptics"))]
    {
        Err(CheckRunError::DriverMissing)
    }
}
