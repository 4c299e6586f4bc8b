//! The conformance suite every driver must pass: `fn conformance_xxx<Sut: HapticDevice>`.
//!
//! CI runs it on [`SimulatedDevice`](super::SimulatedDevice) (`tests/lib.rs`); a hardware rig
//! runs the same functions on a real backend (e.g. the OpenHaptics driver with a PHANTOM
//! plugged in). Each function takes a factory so it starts from a fresh, closed device, and
//! returns `Err(sentence)` naming the broken rule instead of panicking.
use super::{
    DeviceFault, DeviceState, ForceCommand, ForceLimiter, HapticDevice, LimiterParameters,
};
use crate::math::{Real, Vec3};

type Outcome = Result<(), String>;

fn ensure(ok: bool, what: &str) -> Outcome {
    if ok { Ok(()) } else { Err(what.to_owned()) }
}

/// `info()` is sane: DOF in {3, 6}, positive finite limits, continuous <= peak force.
///
/// # Errors
///
/// The first broken rule.
pub fn conformance_info<Sut: HapticDevice>(make: impl FnOnce() -> Sut) -> Outcome {
    let d = make();
    let i = d.info();
    ensure(matches!(i.dof_in, 3 | 6), "dof_in must be 3 or 6")?;
    ensure(matches!(i.dof_out, 3 | 6), "dof_out must be 3 or 6")?;
    let pos = |x: Real| x.is_finite() && x > 0.0;
    ensure(pos(i.max_force_n), "max_force_n must be finite and > 0")?;
    ensure(
        pos(i.workspace_radius_m),
        "workspace_radius_m must be finite and > 0",
    )?;
    ensure(
        pos(i.max_continuous_force_n) && i.max_continuous_force_n <= i.max_force_n,
        "max_continuous_force_n must be in (0, max_force_n]",
    )?;
    ensure(
        pos(i.nominal_stiffness_n_per_m),
        "nominal stiffness must be > 0",
    )?;
    ensure(
        i.nominal_damping_n_s_per_m.is_finite() && i.nominal_damping_n_s_per_m >= 0.0,
        "nominal damping must be finite and >= 0",
    )?;
    ensure(
        i.dof_out < 6 || pos(i.max_torque_nm),
        "a 6-output device must declare max_torque_nm > 0",
    )
}

/// The lifecycle is enforced: no read/write/enable before `open` or after `close`; a second
/// `open` is refused; `close` is idempotent.
///
/// # Errors
///
/// The first broken rule.
pub fn conformance_lifecycle<Sut: HapticDevice>(make: impl FnOnce() -> Sut) -> Outcome {
    let mut d = make();
    let mut s = DeviceState::default();
    ensure(
        d.read(1, &mut s) == Err(DeviceFault::NotOpen),
        "read before open must fail with NotOpen",
    )?;
    ensure(
        d.write(&ForceCommand::zero()) == Err(DeviceFault::NotOpen),
        "write before open must fail with NotOpen",
    )?;
    d.open().map_err(|e| format!("open failed: {e}"))?;
    ensure(d.open().is_err(), "a second open must be refused")?;
    d.calibrate()
        .map_err(|e| format!("calibrate failed: {e}"))?;
    ensure(!d.forces_enabled(), "forces must start disabled")?;
    d.enable_forces(true)
        .map_err(|e| format!("enable failed: {e}"))?;
    ensure(d.forces_enabled(), "enable_forces(true) must enable")?;
    d.enable_forces(false)
        .map_err(|e| format!("disable failed: {e}"))?;
    ensure(!d.forces_enabled(), "enable_forces(false) must disable")?;
    d.close();
    d.close();
    ensure(
        d.read(2, &mut s) == Err(DeviceFault::NotOpen),
        "read after close must fail with NotOpen",
    )
}

/// Readings are finite, time-stamped with the time asked for (or, for a reading the device
/// has not renewed since the previous read, that reading's time), inside the workspace (or
/// flagged `OutOfWorkspace` and clamped) over `ticks` reads at 1 kHz.
///
/// # Errors
///
/// The first broken rule.
pub fn conformance_readings<Sut: HapticDevice>(make: impl FnOnce() -> Sut, ticks: u64) -> Outcome {
    let mut d = make();
    d.open().map_err(|e| format!("open failed: {e}"))?;
    let r = d.info().workspace_radius_m;
    let mut s = DeviceState::default();
    let mut prev_time = 0u64;
    for k in 0..ticks {
        let t = 1_000_000_000 + k * 1_000_000;
        match d.read(t, &mut s) {
            Ok(()) | Err(DeviceFault::OutOfWorkspace) => {}
            Err(e) => return Err(format!("read {k} failed: {e}")),
        }
        // a new reading carries the read time; a reading the device has not renewed since
        // the last read keeps the time it was first read at (the tick's frozen-reading check)
        ensure(
            s.time_ns <= t && s.time_ns >= prev_time,
            "state.time_ns must be a read time: never after this read's, never going back",
        )?;
        ensure(
            s.time_ns == t || s.time_ns == prev_time,
            "state.time_ns must be this read's time or the previous reading's",
        )?;
        prev_time = s.time_ns;
        let p = s.position();
        ensure(p.iter().all(|x| x.is_finite()), "positions must be finite")?;
        ensure(
            p.coords.norm() <= r * (1.0 + 1e-9),
            "positions must lie in the workspace sphere",
        )?;
        ensure(
            s.device_t_tool
                .rotation
                .coords
                .iter()
                .all(|x| x.is_finite()),
            "orientation must be finite",
        )?;
    }
    d.close();
    Ok(())
}

/// Behind a [`ForceLimiter`], no command - huge, negative, NaN, infinite - makes the
/// written force non-finite or larger than `info().max_force_n`, and the force ramps in
/// from zero after enabling.
///
/// # Errors
///
/// The first broken rule.
pub fn conformance_limited_writes<Sut: HapticDevice>(make: impl FnOnce() -> Sut) -> Outcome {
    let d = make();
    let max = d.info().max_force_n;
    let mut l = ForceLimiter::new(d, LimiterParameters::default());
    l.open().map_err(|e| format!("open failed: {e}"))?;
    l.enable().map_err(|e| format!("enable failed: {e}"))?;
    let cmds = [
        Vec3::new(1e9, -1e9, 3.0),
        Vec3::new(Real::NAN, 0.0, 0.0),
        Vec3::new(Real::INFINITY, 1.0, 0.0),
        Vec3::new(0.0, -max * 0.5, 0.0),
        Vec3::new(max * 0.99, 0.0, 0.0),
    ];
    let first = l
        .write(
            0,
            &ForceCommand {
                force: Vec3::new(0.0, 0.0, max),
                torque: Vec3::zeros(),
            },
        )
        .map_err(|e| format!("write failed: {e}"))?;
    ensure(
        first.written.force.norm() == 0.0,
        "the first write after enabling must be ramped to zero",
    )?;
    for k in 0..2000u64 {
        let c = ForceCommand {
            force: cmds[(k % cmds.len() as u64) as usize],
            torque: Vec3::new(1e6, 0.0, Real::NAN),
        };
        let r = l
            .write((k + 1) * 1_000_000, &c)
            .map_err(|e| format!("write failed: {e}"))?;
        let f = r.written.force;
        ensure(
            f.iter()
                .chain(r.written.torque.iter())
                .all(|x| x.is_finite()),
            "written force must be finite",
        )?;
        ensure(
            f.norm() <= max * (1.0 + 1e-12),
            "written force must not exceed max_force_n",
        )?;
        // a NaN torque forces ramp-out; let it come back so later commands are exercised
        if l.is_quiet() {
            l.resume();
        }
    }
    l.shutdown();
    Ok(())
}

/// The clocking mode is honest: a self-clocked device refuses `wait_frame` with
/// `NotDeviceClocked`; a device-clocked one delivers frames with increasing times (checked
/// only when `hardware` is true, since it needs the device's scheduler running).
///
/// # Errors
///
/// The first broken rule.
pub fn conformance_clocking<Sut: HapticDevice>(
    make: impl FnOnce() -> Sut,
    hardware: bool,
) -> Outcome {
    let mut d = make();
    match d.info().clocking {
        super::Clocking::SelfClocked => {
            d.open().map_err(|e| format!("open failed: {e}"))?;
            let r = d.wait_frame(1_000_000);
            d.close();
            ensure(
                r == Err(DeviceFault::NotDeviceClocked),
                "a self-clocked device must refuse wait_frame with NotDeviceClocked",
            )
        }
        super::Clocking::DeviceClocked { rate_hz } => {
            ensure(
                rate_hz.is_finite() && rate_hz > 0.0,
                "device rate must be > 0",
            )?;
            if !hardware {
                return Ok(());
            }
            d.open().map_err(|e| format!("open failed: {e}"))?;
            let timeout = (20.0e9 / rate_hz) as u64;
            let t0 = d
                .wait_frame(timeout)
                .map_err(|e| format!("first frame: {e}"))?;
            let t1 = d
                .wait_frame(timeout)
                .map_err(|e| format!("second frame: {e}"))?;
            d.close();
            ensure(t1 > t0, "frame times must increase")
        }
    }
}

/// Runs every conformance check with fresh devices from `make`.
///
/// # Errors
///
/// The first failing check, prefixed with its name.
pub fn conformance_all<Sut: HapticDevice>(mut make: impl FnMut() -> Sut) -> Outcome {
    conformance_info(&mut make).map_err(|e| format!("info: {e}"))?;
    conformance_lifecycle(&mut make).map_err(|e| format!("lifecycle: {e}"))?;
    conformance_readings(&mut make, 3000).map_err(|e| format!("readings: {e}"))?;
    conformance_clocking(&mut make, false).map_err(|e| format!("clocking: {e}"))?;
    conformance_limited_writes(&mut make).map_err(|e| format!("limited writes: {e}"))
}
