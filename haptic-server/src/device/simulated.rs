//! `SimulatedDevice`: a physically plausible fake PHANTOM that plays a scripted motion.
//!
//! ```text
//! p_read(t) = clamp_workspace( Q( script(t - t_open) + noise ) )
//! Q(x)      = round(x / q) * q                      encoder quantisation, q = position_resolution_m
//! noise     ~ N(0, sigma^2) per axis                seeded xorshift64* + Box-Muller (reproducible)
//! ```
//!
//! Scripts (device frame, metres, seconds):
//! - `Hold(p)`: stand still at `p`;
//! - `Keyframes`: piecewise-linear through `(t, p)` pairs, optionally looping;
//! - `PressHoldRelease`: from `rest`, move `travel` along `direction` (smoothstep), hold,
//!   move back, rest; repeating - the default scene's probe;
//! - `Sweep`: triangle wave between two points with a period;
//! - `Sinusoid`: `centre + amplitude * sin(2 pi f t)`.
//!
//! The device is self-clocked (the server sleeps to its deadlines). Writes are recorded (last
//! force, largest magnitude, limit violations) so tests can check what reached the "motors".
use super::{
    Clocking, DeviceCalibrateError, DeviceFault, DeviceInfo, DeviceOpenError, DeviceState,
    ForceCommand, HapticDevice,
};
use crate::math::{Iso3, Point3, Real, UnitVec3, Vec3};

/// A keyframe: time \[s\] and position \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keyframe {
    /// Time since the script started \[s\].
    pub t_s: Real,
    /// Position \[m\] (device frame).
    pub position: Point3,
}

/// A scripted motion in the device frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Script {
    /// Stand still.
    Hold(Point3),
    /// Piecewise-linear through keyframes (sorted by time); holds the last one, or loops.
    Keyframes {
        /// The keyframes, strictly increasing in time.
        frames: Vec<Keyframe>,
        /// Restart after the last keyframe.
        repeat: bool,
    },
    /// Press along `direction` by `travel`, hold, release, rest - repeating when `repeat`.
    PressHoldRelease {
        /// Start and end position \[m\].
        rest: Point3,
        /// Pressing direction.
        direction: UnitVec3,
        /// Distance travelled from `rest` \[m\] (gap to the surface + indentation).
        travel: Real,
        /// Time to press \[s\].
        press_s: Real,
        /// Time held at full travel \[s\].
        hold_s: Real,
        /// Time to release \[s\].
        release_s: Real,
        /// Time at rest before the next press \[s\].
        rest_s: Real,
        /// Repeat forever.
        repeat: bool,
    },
    /// Triangle wave between `from` and `to`.
    Sweep {
        /// One end \[m\].
        from: Point3,
        /// The other end \[m\].
        to: Point3,
        /// Time for a full there-and-back \[s\].
        period_s: Real,
    },
    /// A scene file's scripted motion (object frame), played relative to `origin` (the world
    /// point the server maps the device origin to): `p(t) = motion(t) - origin`.
    Motion {
        /// The scene's motion.
        spec: deform_core::scene::MotionSpec,
        /// World point of the device origin \[m\].
        origin: Point3,
    },
    /// `centre + amplitude * sin(2 pi frequency t)`.
    Sinusoid {
        /// Centre \[m\].
        centre: Point3,
        /// Amplitude per axis \[m\].
        amplitude: Vec3,
        /// Frequency \[Hz\].
        frequency_hz: Real,
    },
}

fn smoothstep(x: Real) -> Real {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

impl Script {
    /// The default scene's probe motion: start 10 mm above the device origin (where the
    /// server maps the top of the ring), press down 10.3 mm (0.3 mm into the ring: 5.6 N by the
    /// default model's Hertz-calibrated law, below the PHANTOM's 8.5 N peak), hold 0.4 s,
    /// release, rest 0.3 s; a 1.5 s cycle, repeating.
    pub fn default_press() -> Self {
        Script::PressHoldRelease {
            rest: Point3::new(0.0, 0.0, 0.010),
            direction: UnitVec3::new_normalize(Vec3::new(0.0, 0.0, -1.0)),
            travel: 0.0103,
            press_s: 0.4,
            hold_s: 0.4,
            release_s: 0.4,
            rest_s: 0.3,
            repeat: true,
        }
    }

    /// Checks times and finiteness.
    ///
    /// # Errors
    ///
    /// A sentence naming the bad value.
    pub fn validate(&self) -> Result<(), String> {
        let finite_p = |p: &Point3| p.iter().all(|x| x.is_finite());
        match self {
            Script::Hold(p) => {
                if !finite_p(p) {
                    return Err("Hold position must be finite".into());
                }
            }
            Script::Keyframes { frames, .. } => {
                if frames.is_empty() {
                    return Err("Keyframes needs at least one frame".into());
                }
                for w in frames.windows(2) {
                    if w[1].t_s.partial_cmp(&w[0].t_s) != Some(core::cmp::Ordering::Greater) {
                        return Err("keyframe times must increase strictly".into());
                    }
                }
                if frames
                    .iter()
                    .any(|k| !k.t_s.is_finite() || !finite_p(&k.position))
                {
                    return Err("keyframes must be finite".into());
                }
            }
            Script::PressHoldRelease {
                rest,
                travel,
                press_s,
                hold_s,
                release_s,
                rest_s,
                ..
            } => {
                if !finite_p(rest) || !travel.is_finite() {
                    return Err("press rest position and travel must be finite".into());
                }
                let ts = [*press_s, *hold_s, *release_s, *rest_s];
                if ts.iter().any(|t| !t.is_finite() || *t < 0.0) || ts.iter().sum::<Real>() <= 0.0 {
                    return Err("press times must be finite, >= 0 and not all zero".into());
                }
            }
            Script::Sweep { from, to, period_s } => {
                if !(finite_p(from) && finite_p(to) && period_s.is_finite() && *period_s > 0.0) {
                    return Err("sweep ends must be finite and period > 0".into());
                }
            }
            Script::Motion { origin, .. } => {
                if !finite_p(origin) {
                    return Err("motion origin must be finite".into());
                }
            }
            Script::Sinusoid {
                centre,
                amplitude,
                frequency_hz,
            } => {
                if !finite_p(centre)
                    || !amplitude.iter().all(|x| x.is_finite())
                    || !frequency_hz.is_finite()
                {
                    return Err("sinusoid parameters must be finite".into());
                }
            }
        }
        Ok(())
    }

    /// The scripted position at `t` seconds after the start.
    pub fn position(&self, t: Real) -> Point3 {
        match self {
            Script::Hold(p) => *p,
            Script::Keyframes { frames, repeat } => {
                let (Some(first), Some(last)) = (frames.first(), frames.last()) else {
                    return Point3::origin();
                };
                let span = last.t_s - first.t_s;
                let mut t = t.max(first.t_s);
                if *repeat && span > 0.0 && t > last.t_s {
                    t = first.t_s + (t - first.t_s) % span;
                }
                if t >= last.t_s {
                    return last.position;
                }
                let i = frames.partition_point(|k| k.t_s <= t).max(1);
                let (a, b) = (frames[i - 1], frames[i]);
                let s = (t - a.t_s) / (b.t_s - a.t_s);
                a.position + (b.position - a.position) * s
            }
            Script::PressHoldRelease {
                rest,
                direction,
                travel,
                press_s,
                hold_s,
                release_s,
                rest_s,
                repeat,
            } => {
                let cycle = press_s + hold_s + release_s + rest_s;
                let mut t = t.max(0.0);
                if *repeat && cycle > 0.0 {
                    t %= cycle;
                }
                let s = if t < *press_s {
                    smoothstep(t / press_s)
                } else if t < press_s + hold_s {
                    1.0
                } else if t < press_s + hold_s + release_s {
                    1.0 - smoothstep((t - press_s - hold_s) / release_s)
                } else {
                    0.0
                };
                rest + direction.into_inner() * (travel * s)
            }
            Script::Sweep { from, to, period_s } => {
                let ph = (t.max(0.0) / period_s).fract();
                let s = if ph < 0.5 { 2.0 * ph } else { 2.0 - 2.0 * ph };
                from + (to - from) * s
            }
            Script::Motion { spec, origin } => {
                let p = spec.position(t);
                Point3::new(p[0] - origin.x, p[1] - origin.y, p[2] - origin.z)
            }
            Script::Sinusoid {
                centre,
                amplitude,
                frequency_hz,
            } => centre + amplitude * (2.0 * std::f64::consts::PI * frequency_hz * t).sin(),
        }
    }
}

/// Parameters of [`SimulatedDevice`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedParameters {
    /// Limits and capabilities. Default: PHANTOM Premium 1.5/6DOF.
    pub info: DeviceInfo,
    /// The motion. Default: [`Script::default_press`].
    pub script: Script,
    /// Quantise positions to `info.position_resolution_m`. Default true.
    pub quantise: bool,
    /// Standard deviation of Gaussian position noise per axis \[m\]. Default 0 (off).
    pub noise_std_m: Real,
    /// Seed of the noise generator. Default 0x5eed.
    pub seed: u64,
}

impl Default for SimulatedParameters {
    fn default() -> Self {
        Self {
            info: DeviceInfo::phantom_premium_1_5_6dof(),
            script: Script::default_press(),
            quantise: true,
            noise_std_m: 0.0,
            seed: 0x5eed,
        }
    }
}

/// xorshift64* (Vigna 2016): small, seeded, good enough for sensor noise.
#[derive(Debug, Clone)]
struct XorShift(u64);

impl XorShift {
    fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in (0, 1].
    fn uniform(&mut self) -> Real {
        ((self.next_u64() >> 11) as Real + 1.0) / (1u64 << 53) as Real
    }
    fn gaussian(&mut self) -> Real {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The simulated device. Its motors are an [`Amplifier`](super::amplifier::Amplifier) (a
/// clone gets motors of its own, holding the same force).
#[derive(Debug)]
pub struct SimulatedDevice {
    params: SimulatedParameters,
    rng: XorShift,
    open: bool,
    enabled: bool,
    t0_ns: Option<u64>,
    motors: super::amplifier::Amplifier,
    max_force_seen: Real,
    writes: u64,
    violations: u64,
}

impl Clone for SimulatedDevice {
    fn clone(&self) -> Self {
        let motors = super::amplifier::Amplifier::new(5.0);
        let _ = motors.apply(self.motors.force());
        Self {
            params: self.params.clone(),
            rng: self.rng.clone(),
            open: self.open,
            enabled: self.enabled,
            t0_ns: self.t0_ns,
            motors,
            max_force_seen: self.max_force_seen,
            writes: self.writes,
            violations: self.violations,
        }
    }
}

impl SimulatedDevice {
    /// A simulated device.
    ///
    /// # Errors
    ///
    /// [`DeviceOpenError::InvalidParameters`] for an invalid script, negative noise or limits.
    pub fn new(params: SimulatedParameters) -> Result<Self, DeviceOpenError> {
        params
            .script
            .validate()
            .map_err(DeviceOpenError::InvalidParameters)?;
        let i = &params.info;
        if !(params.noise_std_m.is_finite() && params.noise_std_m >= 0.0) {
            return Err(DeviceOpenError::InvalidParameters(
                "noise_std_m must be finite and >= 0".into(),
            ));
        }
        let positive = |x: Real| x.is_finite() && x > 0.0;
        let limits_ok = positive(i.max_force_n)
            && positive(i.workspace_radius_m)
            && i.position_resolution_m.is_finite()
            && i.position_resolution_m >= 0.0;
        if !limits_ok {
            return Err(DeviceOpenError::InvalidParameters(
                "device limits must be finite and positive".into(),
            ));
        }
        let seed = if params.seed == 0 {
            0x9e37_79b9
        } else {
            params.seed
        };
        Ok(Self {
            rng: XorShift(seed),
            params,
            open: false,
            enabled: false,
            t0_ns: None,
            // one slew step of the default limiter at 1 kHz (5000 N/s x 1 ms)
            motors: super::amplifier::Amplifier::new(5.0),
            max_force_seen: 0.0,
            writes: 0,
            violations: 0,
        })
    }

    /// The last force written \[N\].
    pub fn last_force(&self) -> Vec3 {
        self.motors.force()
    }

    /// The largest force magnitude written \[N\].
    pub fn max_force_seen(&self) -> Real {
        self.max_force_seen
    }

    /// Writes so far.
    pub fn writes(&self) -> u64 {
        self.writes
    }

    /// Writes that were non-finite or above the device's peak force (must stay 0 behind a
    /// [`ForceLimiter`](super::ForceLimiter)).
    pub fn violations(&self) -> u64 {
        self.violations
    }
}

impl HapticDevice for SimulatedDevice {
    fn info(&self) -> &DeviceInfo {
        &self.params.info
    }

    fn open(&mut self) -> Result<(), DeviceOpenError> {
        if self.open {
            return Err(DeviceOpenError::AlreadyOpen);
        }
        self.open = true;
        self.t0_ns = None;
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
            self.motors.cut();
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
        let t0 = *self.t0_ns.get_or_insert(t_ns);
        let t = t_ns.saturating_sub(t0) as Real * 1e-9;
        let mut p = self.params.script.position(t);
        if self.params.noise_std_m > 0.0 {
            for k in 0..3 {
                p[k] += self.params.noise_std_m * self.rng.gaussian();
            }
        }
        let q = self.params.info.position_resolution_m;
        if self.params.quantise && q > 0.0 {
            p = p.map(|x| (x / q).round() * q);
        }
        let r = self.params.info.workspace_radius_m;
        let n = p.coords.norm();
        let mut result = Ok(());
        if n > r {
            p = Point3::from(p.coords * (r / n));
            result = Err(DeviceFault::OutOfWorkspace);
        }
        state.time_ns = t_ns;
        state.device_t_tool = Iso3::translation(p.x, p.y, p.z);
        state.buttons = 0;
        result
    }

    fn write(&mut self, command: &ForceCommand) -> Result<(), DeviceFault> {
        if !self.open {
            return Err(DeviceFault::NotOpen);
        }
        self.writes += 1;
        let f = if self.enabled {
            command.force
        } else {
            Vec3::zeros()
        };
        let n = f.norm();
        if !n.is_finite() || n > self.params.info.max_force_n * (1.0 + 1e-12) {
            self.violations += 1;
        }
        if n.is_finite() {
            self.max_force_seen = self.max_force_seen.max(n);
        }
        // the lease ran out (a hung servo): not applied until a zero command re-arms it
        self.motors.apply(f).map_err(|()| DeviceFault::Io)
    }

    fn amplifier(&self) -> Option<super::amplifier::Amplifier> {
        Some(self.motors.clone())
    }

    fn close(&mut self) {
        self.enabled = false;
        self.open = false;
        self.motors.cut();
    }
}

impl SimulatedDevice {
    /// The clocking mode (always self-clocked).
    pub fn clocking(&self) -> Clocking {
        Clocking::SelfClocked
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn press_hold_release_reaches_travel_and_returns() {
        let s = Script::default_press();
        let rest = s.position(0.0);
        assert!((rest.z - 0.010).abs() < 1e-15);
        // middle of the hold: 10 mm - 10.3 mm = -0.3 mm
        assert!((s.position(0.6).z + 0.0003).abs() < 1e-12);
        // rest phase and the next cycle's start
        assert!((s.position(1.3).z - 0.010).abs() < 1e-12);
        assert!((s.position(1.5 + 0.6).z + 0.0003).abs() < 1e-12);
    }

    #[test]
    fn keyframes_interpolate_and_loop() {
        let s = Script::Keyframes {
            frames: vec![
                Keyframe {
                    t_s: 0.0,
                    position: Point3::origin(),
                },
                Keyframe {
                    t_s: 1.0,
                    position: Point3::new(0.01, 0.0, 0.0),
                },
            ],
            repeat: true,
        };
        assert!((s.position(0.25).x - 0.0025).abs() < 1e-15);
        assert!((s.position(1.25).x - 0.0025).abs() < 1e-12);
    }

    #[test]
    fn reading_is_quantised_and_seeded_noise_is_reproducible() {
        let mk = |seed| {
            SimulatedDevice::new(SimulatedParameters {
                script: Script::Hold(Point3::new(0.01234567, 0.0, 0.0)),
                noise_std_m: 1e-4,
                seed,
                ..Default::default()
            })
            .unwrap()
        };
        let (mut a, mut b, mut c) = (mk(7), mk(7), mk(8));
        for d in [&mut a, &mut b, &mut c] {
            d.open().unwrap();
        }
        let mut sa = DeviceState::default();
        let mut sb = DeviceState::default();
        let mut sc = DeviceState::default();
        a.read(0, &mut sa).unwrap();
        b.read(0, &mut sb).unwrap();
        c.read(0, &mut sc).unwrap();
        assert_eq!(sa, sb);
        assert_ne!(sa.position(), sc.position());
        let q = 3.0e-5;
        let x = sa.position().x / q;
        assert!((x - x.round()).abs() < 1e-6, "quantised to 30 um");
    }

    #[test]
    fn out_of_workspace_is_reported_and_clamped() {
        let mut d = SimulatedDevice::new(SimulatedParameters {
            script: Script::Hold(Point3::new(0.5, 0.0, 0.0)),
            ..Default::default()
        })
        .unwrap();
        d.open().unwrap();
        let mut s = DeviceState::default();
        assert_eq!(d.read(0, &mut s), Err(DeviceFault::OutOfWorkspace));
        assert!((s.position().coords.norm() - 0.12).abs() < 1e-9);
    }
}
