//! The force limiter: the only path to [`HapticDevice::write`].
//!
//! ```text
//! per write, with gain g in [0, 1] and dt = min(t - t_prev, T) (T = the servo's tick period,
//! set by the servo: every limit is per tick, never the wall-clock gap of a stall):
//!   non-finite command          -> rejected: treated as a fault (ramp to zero), counted
//!   F <- F * min(1, F_max / |F|)      magnitude clamp, direction kept   (F_max = min(limit, info.max_force))
//!   T <- T * min(1, T_max / |T|)      torque likewise (0 on 3-output devices)
//!   F <- F_prev + clamp(F - F_prev, slew * dt)   slew-rate limit [N/s] (per component-free, on the vector)
//!   g <- g + dt / ramp_in   while enabled and healthy      (ramp in over ramp_in_s)
//!   g <- g - dt / ramp_out  while faulted or stopping      (ramp out over ramp_out_s, holding the
//!                                                          direction of the last good force)
//!   written = g * F
//!   continuous limit (devices that declare a window W, or LimiterParameters::continuous_window_s):
//!     m <- m + a (|written|^2 - m),  a = dt / W        mean square of the written force
//!     |written| <= sqrt(m + (F_cont^2 - m) / a)        chosen so that m never exceeds F_cont^2
//!   (a short press may use the peak force; a sustained one settles at F_cont = info.max_continuous_force_n)
//! ramp-out steps by T every write (it ends within ceil(ramp_out / T) writes whatever the clock
//! does); a write at the same time as the previous one (dt = 0) changes nothing but the ramp-out.
//! ```
//!
//! Units: \[N\], \[N·m\], \[s\]. The written force is always finite and never above `F_max`.
//! The limits are the device's `info()` at construction and again after [`ForceLimiter::open`]
//! (drivers such as OpenHaptics read their own numbers from the device when it opens).
use super::{
    DeviceCalibrateError, DeviceFault, DeviceOpenError, DeviceState, ForceCommand, HapticDevice,
};
use crate::math::{Real, Vec3};

/// Limiter knobs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimiterParameters {
    /// Force cap \[N\]; the effective cap is `min(this, info.max_force_n)`. Default infinity
    /// (= the device's peak force).
    pub max_force_n: Real,
    /// Time for the gain to go 0 -> 1 after enabling \[s\]. Default 0.5 s: a user holding the
    /// stylus inside the object at start-up is not kicked.
    pub ramp_in_s: Real,
    /// Time for the gain to go 1 -> 0 on a fault or stop \[s\]. Default 0.05 s: fast, but not a
    /// step the hand feels as a jolt.
    pub ramp_out_s: Real,
    /// Maximum rate of change of the force vector \[N/s\]. Default 5000 N/s (full 8.5 N in
    /// 1.7 ms, so a hard contact still feels hard at 1 kHz).
    pub slew_n_per_s: Real,
    /// Window of the continuous-force limit \[s\] (see the module docs): the exponential
    /// mean square of the written force over this window never exceeds
    /// `info.max_continuous_force_n²`. `None` (the default): the device's own
    /// ([`HapticDevice::continuous_force_window_s`]; none for the simulated device, so no
    /// continuous limit). A value that is not finite and > 0 switches the limit off.
    pub continuous_window_s: Option<Real>,
}

impl Default for LimiterParameters {
    fn default() -> Self {
        Self {
            max_force_n: Real::INFINITY,
            ramp_in_s: 0.5,
            ramp_out_s: 0.05,
            slew_n_per_s: 5000.0,
            continuous_window_s: None,
        }
    }
}

/// What one limited write did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimiterReport {
    /// The command actually written (device frame) \[N\], \[N·m\].
    pub written: ForceCommand,
    /// The magnitude clamp or slew limit changed the command.
    pub clamped: bool,
    /// The command was non-finite and was rejected.
    pub rejected: bool,
    /// The ramp gain in \[0, 1\].
    pub gain: Real,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Disabled,
    Running,
    RampingOut,
}

/// Wraps a device so that every write is clamped, checked and ramped.
#[derive(Debug)]
pub struct ForceLimiter<D: HapticDevice> {
    device: D,
    params: LimiterParameters,
    max_force: Real,
    max_torque: Real,
    /// Continuous force rating \[N\] and its window \[s\] (infinite: no continuous limit).
    max_continuous: Real,
    continuous_window_s: Real,
    /// Exponential mean square of the written force \[N²\].
    mean_square: Real,
    gain: Real,
    mode: Mode,
    last_t_ns: Option<u64>,
    /// The tick period \[s\]: the largest dt any limit uses (infinity until the servo sets it).
    max_dt_s: Real,
    last_good: ForceCommand,
    last_written: ForceCommand,
    rejected: u64,
    clamped: u64,
}

impl<D: HapticDevice> ForceLimiter<D> {
    /// Wraps `device`.
    pub fn new(device: D, params: LimiterParameters) -> Self {
        let mut l = Self {
            device,
            params,
            max_force: 0.0,
            max_torque: 0.0,
            max_continuous: Real::INFINITY,
            continuous_window_s: Real::INFINITY,
            mean_square: 0.0,
            gain: 0.0,
            mode: Mode::Disabled,
            last_t_ns: None,
            max_dt_s: Real::INFINITY,
            last_good: ForceCommand::zero(),
            last_written: ForceCommand::zero(),
            rejected: 0,
            clamped: 0,
        };
        l.limits_from_device();
        l
    }

    /// Takes the caps from the device's `info()` (at construction and after `open`).
    fn limits_from_device(&mut self) {
        let info = self.device.info();
        let params = &self.params;
        let max_force = if params.max_force_n.is_finite() && params.max_force_n >= 0.0 {
            params.max_force_n.min(info.max_force_n)
        } else {
            info.max_force_n
        };
        let max_torque = if info.dof_out >= 6 {
            info.max_torque_nm
        } else {
            0.0
        };
        self.max_force = if max_force.is_nan() {
            0.0
        } else {
            max_force.max(0.0)
        };
        self.max_torque = if max_torque.is_nan() {
            0.0
        } else {
            max_torque.max(0.0)
        };
        let window = params
            .continuous_window_s
            .or_else(|| self.device.continuous_force_window_s());
        let cont = info.max_continuous_force_n;
        match window {
            Some(w) if w.is_finite() && w > 0.0 && cont.is_finite() && cont >= 0.0 => {
                self.continuous_window_s = w;
                self.max_continuous = cont.min(self.max_force);
            }
            _ => {
                self.continuous_window_s = Real::INFINITY;
                self.max_continuous = Real::INFINITY;
            }
        }
    }

    /// The continuous force limit \[N\] and its window \[s\], when one is enforced.
    pub fn continuous_limit(&self) -> Option<(Real, Real)> {
        self.continuous_window_s
            .is_finite()
            .then_some((self.max_continuous, self.continuous_window_s))
    }

    /// The exponential mean square of the written force \[N²\] (the continuous limit's state).
    pub fn mean_square_force(&self) -> Real {
        self.mean_square
    }

    /// Measures every limit against the tick period `period_ns` instead of the time between
    /// writes (the servo calls this with its period): a write after a stall changes the force
    /// by at most `slew * period` and the gain by at most `period / ramp`, and a ramp-out ends
    /// within `ceil(ramp_out_s / period)` writes. `0` restores wall-clock steps.
    pub fn set_tick_period_ns(&mut self, period_ns: u64) {
        self.max_dt_s = if period_ns == 0 {
            Real::INFINITY
        } else {
            period_ns as Real * 1e-9
        };
    }

    /// The largest step any limit uses \[s\] (the tick period; infinity when unset).
    pub fn max_step_s(&self) -> Real {
        self.max_dt_s
    }

    /// The device (read-only: writes go through [`ForceLimiter::write`]).
    pub fn device(&self) -> &D {
        &self.device
    }

    /// The effective force cap \[N\].
    pub fn max_force(&self) -> Real {
        self.max_force
    }

    /// Opens and calibrates the device, then takes its limits from `info()` again (the
    /// device's own numbers, read at open).
    ///
    /// # Errors
    ///
    /// [`DeviceOpenError`], or a calibration failure mapped into
    /// [`DeviceOpenError::InvalidParameters`] with the reason.
    pub fn open(&mut self) -> Result<(), DeviceOpenError> {
        self.device.open()?;
        self.device.calibrate().map_err(|e: DeviceCalibrateError| {
            self.device.close();
            DeviceOpenError::InvalidParameters(format!("calibration failed: {e}")) // rt-ok: setup
        })?;
        self.limits_from_device();
        self.mean_square = 0.0;
        Ok(())
    }

    /// Enables force output; the gain ramps in from zero.
    ///
    /// # Errors
    ///
    /// The device's [`DeviceFault`].
    pub fn enable(&mut self) -> Result<(), DeviceFault> {
        self.device.enable_forces(true)?;
        self.gain = 0.0;
        self.mode = Mode::Running;
        self.last_t_ns = None;
        Ok(())
    }

    /// Starts ramping to zero (fault, stale scene, shutdown); [`ForceLimiter::write`] keeps
    /// the last good direction while the gain falls.
    pub fn ramp_out(&mut self) {
        if self.mode == Mode::Running {
            self.mode = Mode::RampingOut;
        }
    }

    /// Switches the device's force output off at once (failed writes: the motors hold the last
    /// force the device received); the gain is zero and [`ForceLimiter::enable`] turns it back
    /// on, ramping in from zero. Allocation-free.
    pub fn disable_output(&mut self) {
        self.mode = Mode::Disabled;
        self.gain = 0.0;
        self.last_written = ForceCommand::zero();
        let _ = self.device.enable_forces(false);
    }

    /// Leaves a ramp-out (the fault cleared); the gain ramps back in.
    pub fn resume(&mut self) {
        if self.mode == Mode::RampingOut {
            self.mode = Mode::Running;
        }
    }

    /// Whether the output has reached zero after a ramp-out (or was never enabled).
    pub fn is_quiet(&self) -> bool {
        self.mode == Mode::Disabled || (self.mode == Mode::RampingOut && self.gain <= 0.0)
    }

    /// The current gain in \[0, 1\].
    pub fn gain(&self) -> Real {
        self.gain
    }

    /// Commands rejected as non-finite since construction.
    pub fn rejected_count(&self) -> u64 {
        self.rejected
    }

    /// Commands changed by the clamp or slew limit since construction.
    pub fn clamped_count(&self) -> u64 {
        self.clamped
    }

    /// The last command written.
    pub fn last_written(&self) -> ForceCommand {
        self.last_written
    }

    /// Reads the device (pass-through).
    ///
    /// # Errors
    ///
    /// The device's [`DeviceFault`].
    pub fn read(&mut self, t_ns: u64, state: &mut DeviceState) -> Result<(), DeviceFault> {
        self.device.read(t_ns, state)
    }

    /// Waits for the device's next frame (device-clocked drivers; pass-through).
    ///
    /// # Errors
    ///
    /// The device's [`DeviceFault`].
    pub fn wait_frame(&mut self, timeout_ns: u64) -> Result<u64, DeviceFault> {
        self.device.wait_frame(timeout_ns)
    }

    /// Limits `command` (see the module docs) and writes it at time `t_ns`. Allocation-free.
    ///
    /// # Errors
    ///
    /// The device's [`DeviceFault`] (the report is then not written).
    pub fn write(
        &mut self,
        t_ns: u64,
        command: &ForceCommand,
    ) -> Result<LimiterReport, DeviceFault> {
        // No history (the first write after enable): nothing to slew from; the gain is 0.
        let first = self.last_t_ns.is_none();
        let dt = match self.last_t_ns {
            Some(t0) if t_ns > t0 => ((t_ns - t0) as Real * 1e-9).min(self.max_dt_s),
            _ => 0.0,
        };
        // Ramp-out steps by a full period whatever the clock did (bounded in writes).
        let dt_out = if self.max_dt_s.is_finite() {
            self.max_dt_s
        } else {
            dt
        };
        self.last_t_ns = Some(t_ns);
        let finite = command
            .force
            .iter()
            .chain(command.torque.iter())
            .all(|x| x.is_finite());
        let mut rejected = false;
        if !finite {
            rejected = true;
            self.rejected += 1;
            self.ramp_out();
        }
        let mut clamped = false;
        let (target, mode_gain_up) = match self.mode {
            Mode::Disabled => (ForceCommand::zero(), false),
            Mode::Running => {
                let mut f = clamp_norm(command.force, self.max_force, &mut clamped);
                let t = clamp_norm(command.torque, self.max_torque, &mut clamped);
                f = slew(
                    self.last_good.force,
                    f,
                    first,
                    self.params.slew_n_per_s,
                    dt,
                    &mut clamped,
                );
                let c = ForceCommand {
                    force: f,
                    torque: t,
                };
                self.last_good = c;
                (c, true)
            }
            Mode::RampingOut => (self.last_good, false),
        };
        if clamped {
            self.clamped += 1;
        }
        self.gain = match self.mode {
            Mode::Disabled => 0.0,
            _ if mode_gain_up => step_gain(self.gain, dt, self.params.ramp_in_s, 1.0),
            _ => step_gain(self.gain, dt_out, self.params.ramp_out_s, -1.0),
        };
        let mut written = ForceCommand {
            force: target.force * self.gain,
            torque: target.torque * self.gain,
        };
        let clamped_before = clamped;
        if self.continuous_window_s.is_finite() {
            let a = dt / self.continuous_window_s;
            let c2 = self.max_continuous * self.max_continuous;
            if a > 0.0 {
                let cap = (self.mean_square + (c2 - self.mean_square).max(0.0) / a).sqrt();
                written.force = clamp_norm(written.force, cap, &mut clamped);
                let n2 = written.force.norm_squared();
                if n2.is_finite() {
                    self.mean_square += a.min(1.0) * (n2 - self.mean_square);
                }
            } else if self.mean_square >= c2 {
                // no time passed: the force may not rise above what the window allows
                written.force = clamp_norm(written.force, self.max_continuous, &mut clamped);
            }
            if clamped && !clamped_before {
                self.clamped += 1;
            }
        }
        // Belt and braces: the product of finite clamped values and a gain in [0, 1] is finite
        // and within the cap; keep it so even if a parameter was NaN.
        let written = if written
            .force
            .iter()
            .chain(written.torque.iter())
            .all(|x| x.is_finite())
        {
            written
        } else {
            ForceCommand::zero()
        };
        self.device.write(&written)?;
        self.last_written = written;
        Ok(LimiterReport {
            written,
            clamped,
            rejected,
            gain: self.gain,
        })
    }

    /// Writes zero, disables force output and closes the device. Idempotent.
    pub fn shutdown(&mut self) {
        if self.device.forces_enabled() {
            let _ = self.device.write(&ForceCommand::zero());
            let _ = self.device.enable_forces(false);
        }
        self.last_written = ForceCommand::zero();
        self.mode = Mode::Disabled;
        self.gain = 0.0;
        self.device.close();
    }

    /// Gives the device back (after [`ForceLimiter::shutdown`]).
    pub fn into_inner(self) -> D {
        self.device
    }
}

fn clamp_norm(v: Vec3, max: Real, clamped: &mut bool) -> Vec3 {
    let n = v.norm();
    if n > max {
        *clamped = true;
        if n > 0.0 && max > 0.0 {
            v * (max / n)
        } else {
            Vec3::zeros()
        }
    } else {
        v
    }
}

/// `next` moved at most `rate * dt` from `prev`. The first write after enable (`first`: no
/// history) and an unlimited rate (not finite or <= 0) pass `next` through; `dt = 0` with
/// history holds `prev`.
fn slew(prev: Vec3, next: Vec3, first: bool, rate: Real, dt: Real, clamped: &mut bool) -> Vec3 {
    if first || !rate.is_finite() || rate <= 0.0 {
        return next;
    }
    let max_step = rate * dt;
    let d = next - prev;
    let n = d.norm();
    if n > max_step {
        *clamped = true;
        if n > 0.0 && max_step > 0.0 {
            prev + d * (max_step / n)
        } else {
            prev
        }
    } else {
        next
    }
}

fn step_gain(g: Real, dt: Real, ramp_s: Real, dir: Real) -> Real {
    let step = if ramp_s > 0.0 && ramp_s.is_finite() {
        dt / ramp_s
    } else {
        1.0
    };
    // snap round-off at the ends, so a ramp of n steps of 1/n ends in exactly n steps
    let g = (g + dir * step).clamp(0.0, 1.0);
    if g < 1e-9 {
        0.0
    } else if g > 1.0 - 1e-9 {
        1.0
    } else {
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::device::simulated::{Script, SimulatedDevice, SimulatedParameters};
    use crate::math::Point3;

    fn limiter(params: LimiterParameters) -> ForceLimiter<SimulatedDevice> {
        let dev = SimulatedDevice::new(SimulatedParameters {
            script: Script::Hold(Point3::origin()),
            ..SimulatedParameters::default()
        })
        .unwrap();
        let mut l = ForceLimiter::new(dev, params);
        l.open().unwrap();
        l.enable().unwrap();
        l
    }

    fn cmd(f: Vec3) -> ForceCommand {
        ForceCommand {
            force: f,
            torque: Vec3::zeros(),
        }
    }

    const MS: u64 = 1_000_000;

    #[test]
    fn limiter_clamps_to_max_force() {
        let mut l = limiter(LimiterParameters {
            ramp_in_s: 0.0,
            slew_n_per_s: Real::INFINITY,
            ..Default::default()
        });
        let r = l.write(0, &cmd(Vec3::new(0.0, 30.0, 40.0))).unwrap();
        // cap = 8.5 N (PHANTOM Premium 1.5 peak), direction (0, 0.6, 0.8) kept
        assert!((r.written.force.norm() - 8.5).abs() < 1e-12);
        assert!((r.written.force.y - 8.5 * 0.6).abs() < 1e-12);
        assert!(r.clamped);
        assert!(l.device().last_force().norm() <= 8.5 + 1e-12);
    }

    #[test]
    fn limiter_rejects_nan_and_ramps_to_zero() {
        let mut l = limiter(LimiterParameters {
            ramp_in_s: 0.0,
            ramp_out_s: 0.01,
            slew_n_per_s: Real::INFINITY,
            ..Default::default()
        });
        let _ = l.write(0, &cmd(Vec3::new(2.0, 0.0, 0.0))).unwrap();
        let _ = l.write(MS, &cmd(Vec3::new(2.0, 0.0, 0.0))).unwrap();
        let r = l
            .write(2 * MS, &cmd(Vec3::new(Real::NAN, 0.0, 0.0)))
            .unwrap();
        assert!(r.rejected);
        assert!(r.written.force.iter().all(|x| x.is_finite()));
        // one ms of a 10 ms ramp-out: 0.9 of the last good force
        assert!((r.written.force.x - 1.8).abs() < 1e-9, "{:?}", r.written);
        let mut t = 3 * MS;
        let mut last = r.written.force.x;
        while !l.is_quiet() {
            let r = l.write(t, &cmd(Vec3::new(5.0, 0.0, 0.0))).unwrap();
            assert!(r.written.force.x <= last + 1e-12, "ramp-out must not rise");
            last = r.written.force.x;
            t += MS;
            assert!(t < 100 * MS, "ramp-out did not finish");
        }
        assert_eq!(l.last_written().force, Vec3::zeros());
        assert_eq!(l.rejected_count(), 1);
    }

    #[test]
    fn limiter_ramps_in_after_enable() {
        let mut l = limiter(LimiterParameters {
            ramp_in_s: 0.1,
            slew_n_per_s: Real::INFINITY,
            ..Default::default()
        });
        let f = cmd(Vec3::new(0.0, 0.0, 4.0));
        let r0 = l.write(0, &f).unwrap();
        assert_eq!(r0.written.force.z, 0.0, "gain starts at 0");
        let r1 = l.write(10 * MS, &f).unwrap();
        assert!(
            (r1.written.force.z - 0.4).abs() < 1e-9,
            "10 ms of 100 ms = 10 %"
        );
        let mut t = 20 * MS;
        while t <= 200 * MS {
            let _ = l.write(t, &f).unwrap();
            t += 10 * MS;
        }
        assert!((l.last_written().force.z - 4.0).abs() < 1e-12);
    }

    #[test]
    fn limiter_slew_limits_steps() {
        let mut l = limiter(LimiterParameters {
            ramp_in_s: 0.0,
            slew_n_per_s: 1000.0,
            ..Default::default()
        });
        let _ = l.write(0, &cmd(Vec3::zeros())).unwrap();
        let r = l.write(MS, &cmd(Vec3::new(5.0, 0.0, 0.0))).unwrap();
        // 1000 N/s for 1 ms = 1 N
        assert!((r.written.force.x - 1.0).abs() < 1e-9);
        assert!(r.clamped);
    }

    /// A stall: the writer's clock jumps 0.3 s between two writes. With the tick period set,
    /// the write after the stall moves the force by at most `slew * period` and the gain by
    /// `period / ramp_in`; without it, the whole stall is one step.
    #[test]
    fn a_stall_is_limited_per_tick_not_per_wall_clock_gap() {
        let period = 200_000; // 5 kHz
        let params = LimiterParameters {
            ramp_in_s: 0.5,
            slew_n_per_s: 5000.0,
            ..Default::default()
        };
        let run = |set_period: bool| {
            let mut l = limiter(params);
            if set_period {
                l.set_tick_period_ns(period);
            }
            let mut t = 0;
            // ramp in fully against a constant 1 N
            for _ in 0..3000 {
                let _ = l.write(t, &cmd(Vec3::new(0.0, 0.0, 1.0))).unwrap();
                t += period;
            }
            let before = l.last_written().force;
            let g0 = l.gain();
            t += 300_000_000;
            let r = l.write(t, &cmd(Vec3::new(0.0, 0.0, 7.0))).unwrap();
            ((r.written.force - before).norm(), r.gain - g0)
        };
        let (step, dg) = run(true);
        assert!(step <= 1.0 + 1e-12, "{step} N in one tick");
        assert!(
            (step - 1.0).abs() < 1e-9,
            "the slew limit still moves: {step}"
        );
        assert!(dg.abs() < 1e-12, "already at full gain");
        let (unlimited, _) = run(false);
        assert!(
            unlimited > 5.9,
            "without the period the stall is one step: {unlimited}"
        );
    }

    /// A ramp-out ends within ceil(ramp_out / period) writes even if the clock stands still.
    #[test]
    fn ramp_out_is_bounded_in_ticks_even_with_a_frozen_clock() {
        let mut l = limiter(LimiterParameters {
            ramp_in_s: 0.0,
            ramp_out_s: 0.01,
            slew_n_per_s: Real::INFINITY,
            ..Default::default()
        });
        l.set_tick_period_ns(MS);
        let _ = l.write(0, &cmd(Vec3::new(3.0, 0.0, 0.0))).unwrap();
        let _ = l.write(MS, &cmd(Vec3::new(3.0, 0.0, 0.0))).unwrap();
        l.ramp_out();
        let mut writes = 0;
        while !l.is_quiet() {
            let _ = l.write(MS, &cmd(Vec3::new(3.0, 0.0, 0.0))).unwrap();
            writes += 1;
            assert!(writes <= 10, "ramp-out did not end in 10 ms of ticks");
        }
        assert_eq!(writes, 10);
        assert_eq!(l.last_written().force, Vec3::zeros());
    }

    /// A 10 N press on a 3.3 N / 0.88 N device with a 0.1 s window: the peak at first, the
    /// mean square never above 0.88², and after a few windows exactly the continuous rating.
    #[test]
    fn continuous_limit_lets_a_short_peak_through_and_holds_a_sustained_press() {
        let mut p = SimulatedParameters {
            script: Script::Hold(Point3::origin()),
            ..SimulatedParameters::default()
        };
        p.info.max_force_n = 3.3;
        p.info.max_continuous_force_n = 0.88;
        let dev = SimulatedDevice::new(p).unwrap();
        let mut l = ForceLimiter::new(
            dev,
            LimiterParameters {
                ramp_in_s: 0.0,
                continuous_window_s: Some(0.1),
                ..Default::default()
            },
        );
        l.open().unwrap();
        l.set_tick_period_ns(MS);
        l.enable().unwrap();
        let mut written = Vec::new();
        for k in 0..1000u64 {
            let r = l.write(k * MS, &cmd(Vec3::new(0.0, 0.0, 10.0))).unwrap();
            written.push(r.written.force.norm());
            assert!(l.mean_square_force() <= 0.88 * 0.88 + 1e-12);
        }
        assert!(written.iter().all(|f| *f <= 3.3 + 1e-12));
        assert!((written[1] - 3.3).abs() < 1e-12, "the peak at first");
        assert!(written[900..].iter().all(|f| (f - 0.88).abs() < 1e-9));
        // without a window (the simulated device declares none) there is no continuous limit
        let l2 = limiter(LimiterParameters::default());
        assert_eq!(l2.continuous_limit(), None);
    }

    #[test]
    fn disabled_limiter_writes_zero() {
        let dev = SimulatedDevice::new(SimulatedParameters::default()).unwrap();
        let mut l = ForceLimiter::new(dev, LimiterParameters::default());
        l.open().unwrap();
        let r = l.write(0, &cmd(Vec3::new(1.0, 1.0, 1.0))).unwrap();
        assert_eq!(r.written.force, Vec3::zeros());
    }
}
