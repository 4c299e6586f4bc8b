//! Value range checks for the fixed-size wire frames (issue 12: "every reader validates what
//! it reads"). A reader calls [`check_anchors`], [`check_device`] or [`check_telemetry`] after
//! [`Header::check`](crate::Header::check); a frame that fails is counted, reported once and
//! never used.
//!
//! ```text
//! counts        anchor_count <= MAX_ANCHORS, contact_count <= MAX_CONTACTS, tool_count <= MAX_TOOLS
//! every value   finite (the server scrubs non-finite values to 0 before sending)
//! positions     |p| <= MAX_POSITION_M       (contact points, device and tool positions)
//! displacements |u| <= MAX_DISPLACEMENT_M   (anchors)
//! forces        |F| <= MAX_FORCE_N          (anchors, contacts, the command)
//! torque        |T| <= MAX_TORQUE_NM
//! speed         |v| <= MAX_SPEED_M_PER_S
//! contact       0 <= depth <= MAX_DEPTH_M, 0 <= area <= MAX_AREA_M2, 0 <= radius <= MAX_DEPTH_M,
//!               |normal| <= 1 + UNIT_TOLERANCE
//! orientation   |q| within UNIT_TOLERANCE of 1
//! telemetry     rates in [0, MAX_RATE_HZ], max force in [0, MAX_FORCE_N]
//! ```
//!
//! The bounds are physical, not the scene's: a desktop haptic device's workspace is 0.12 m and
//! its peak force 8.5 N; the bounds are a hundred to a thousand times that, so a real frame
//! never fails and a hostile or corrupt one (1e300 m, -1 m of depth) always does. Only the
//! valid entries (`..count`) are checked. Allocation-free.
use crate::payload::{
    AnchorFrame, DeviceFrame, MAX_ANCHORS, MAX_CONTACTS, MAX_TOOLS, TelemetryFrame,
};

/// Largest position \[m\] from the world origin.
pub const MAX_POSITION_M: f64 = 10.0;
/// Largest anchor displacement \[m\].
pub const MAX_DISPLACEMENT_M: f64 = 1.0;
/// Largest force \[N\].
pub const MAX_FORCE_N: f64 = 1.0e4;
/// Largest torque \[N·m\].
pub const MAX_TORQUE_NM: f64 = 1.0e3;
/// Largest end-effector speed \[m/s\].
pub const MAX_SPEED_M_PER_S: f64 = 100.0;
/// Largest penetration depth and contact radius \[m\].
pub const MAX_DEPTH_M: f64 = 1.0;
/// Largest contact area \[m²\].
pub const MAX_AREA_M2: f64 = 1.0;
/// Largest rate \[Hz\].
pub const MAX_RATE_HZ: f64 = 1.0e6;
/// Tolerance on unit vectors and quaternions.
pub const UNIT_TOLERANCE: f64 = 1e-3;

/// Why a frame's values are out of range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum RangeError {
    /// A count exceeds the frame's capacity.
    #[error("{field} is {count}, the frame holds at most {max}")]
    Count {
        /// The field.
        field: &'static str,
        /// Its value.
        count: u64,
        /// The capacity.
        max: u64,
    },
    /// A value is NaN or infinite.
    #[error("{field}[{index}] is not finite")]
    NonFinite {
        /// The field.
        field: &'static str,
        /// The entry.
        index: usize,
    },
    /// A value (or a vector's length) is outside its physical range.
    #[error("{field}[{index}] is {value:e}, outside {min}..={max} {unit}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The entry.
        index: usize,
        /// The value (a vector's length).
        value: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
        /// Unit of the bounds.
        unit: &'static str,
    },
}

fn count(field: &'static str, n: u32, max: usize) -> Result<usize, RangeError> {
    let n = n as usize;
    if n > max {
        return Err(RangeError::Count {
            field,
            count: n as u64,
            max: max as u64,
        });
    }
    Ok(n)
}

fn scalar(
    field: &'static str,
    index: usize,
    x: f64,
    (min, max, unit): (f64, f64, &'static str),
) -> Result<(), RangeError> {
    if !x.is_finite() {
        return Err(RangeError::NonFinite { field, index });
    }
    if x < min || x > max {
        return Err(RangeError::OutOfRange {
            field,
            index,
            value: x,
            min,
            max,
            unit,
        });
    }
    Ok(())
}

/// A vector: every component finite, its length within `min..=max`.
fn vector(
    field: &'static str,
    index: usize,
    v: &[f64],
    (min, max, unit): (f64, f64, &'static str),
) -> Result<(), RangeError> {
    if v.iter().any(|x| !x.is_finite()) {
        return Err(RangeError::NonFinite { field, index });
    }
    // scaled so that a finite huge vector cannot overflow to infinity
    let m = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let len = if m == 0.0 {
        0.0
    } else {
        m * v.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
    };
    scalar(field, index, len, (min, max, unit))
}

const POS: (f64, f64, &str) = (0.0, MAX_POSITION_M, "m");
const FORCE: (f64, f64, &str) = (0.0, MAX_FORCE_N, "N");

/// Checks an `anchors` frame (module docs).
///
/// # Errors
///
/// The first value out of range.
///
/// ```
/// use shm_protocol::AnchorFrame;
/// use shm_protocol::range::{RangeError, check_anchors};
/// let mut f = AnchorFrame { anchor_count: 1, ..AnchorFrame::default() };
/// assert_eq!(check_anchors(&f), Ok(()));
/// f.displacement[0] = [1e300, 0.0, 0.0];
/// assert!(matches!(check_anchors(&f), Err(RangeError::OutOfRange { field: "displacement", .. })));
/// ```
pub fn check_anchors(f: &AnchorFrame) -> Result<(), RangeError> {
    let n = count("anchor_count", f.anchor_count, MAX_ANCHORS)?;
    let c = count("contact_count", f.contact_count, MAX_CONTACTS)?;
    for i in 0..n {
        vector(
            "displacement",
            i,
            &f.displacement[i],
            (0.0, MAX_DISPLACEMENT_M, "m"),
        )?;
        vector("force", i, &f.force[i], FORCE)?;
    }
    for (i, r) in f.contacts[..c].iter().enumerate() {
        vector("contact.point", i, &r.point, POS)?;
        vector(
            "contact.normal",
            i,
            &r.normal,
            (0.0, 1.0 + UNIT_TOLERANCE, ""),
        )?;
        scalar("contact.depth", i, r.depth, (0.0, MAX_DEPTH_M, "m"))?;
        scalar("contact.area", i, r.area, (0.0, MAX_AREA_M2, "m^2"))?;
        scalar("contact.radius", i, r.radius, (0.0, MAX_DEPTH_M, "m"))?;
        vector("contact.force", i, &r.force, FORCE)?;
    }
    Ok(())
}

/// Checks a `device` frame (module docs).
///
/// # Errors
///
/// The first value out of range.
pub fn check_device(f: &DeviceFrame) -> Result<(), RangeError> {
    let n = count("tool_count", f.tool_count, MAX_TOOLS)?;
    vector("position", 0, &f.position, POS)?;
    vector(
        "orientation",
        0,
        &f.orientation,
        (1.0 - UNIT_TOLERANCE, 1.0 + UNIT_TOLERANCE, ""),
    )?;
    vector("velocity", 0, &f.velocity, (0.0, MAX_SPEED_M_PER_S, "m/s"))?;
    vector("commanded_force", 0, &f.commanded_force, FORCE)?;
    vector(
        "commanded_torque",
        0,
        &f.commanded_torque,
        (0.0, MAX_TORQUE_NM, "N m"),
    )?;
    for (i, p) in f.tool_positions[..n].iter().enumerate() {
        vector("tool_positions", i, p, POS)?;
    }
    Ok(())
}

/// Checks a `telemetry` frame (module docs).
///
/// # Errors
///
/// The first value out of range.
pub fn check_telemetry(f: &TelemetryFrame) -> Result<(), RangeError> {
    scalar("rate_hz", 0, f.rate_hz, (0.0, MAX_RATE_HZ, "Hz"))?;
    scalar(
        "achieved_rate_hz",
        0,
        f.achieved_rate_hz,
        (0.0, MAX_RATE_HZ, "Hz"),
    )?;
    scalar("max_force_n", 0, f.max_force_n, FORCE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn real_anchors() -> AnchorFrame {
        let mut f = AnchorFrame {
            anchor_count: 4,
            contact_count: 1,
            ..AnchorFrame::default()
        };
        for i in 0..4 {
            f.displacement[i] = [1e-4, -2e-4, 3e-4];
            f.force[i] = [0.5, 1.0, -2.0];
        }
        let c = &mut f.contacts[0];
        c.point = [0.0, 0.0, 0.150];
        c.normal = [0.0, 0.0, 1.0];
        c.depth = 3e-4;
        c.area = 1e-5;
        c.radius = 2e-3;
        c.force = [0.0, 0.0, -5.6];
        f
    }

    #[test]
    fn real_frames_pass_and_each_hostile_value_is_named() {
        assert_eq!(check_anchors(&real_anchors()), Ok(()));
        assert_eq!(check_device(&DeviceFrame::default()), Ok(()));
        let mut t = TelemetryFrame {
            rate_hz: 1000.0,
            ..TelemetryFrame::default()
        };
        assert_eq!(check_telemetry(&t), Ok(()));

        type Spoil = fn(&mut AnchorFrame);
        let cases: [(&str, Spoil); 7] = [
            ("anchor_count", |f| f.anchor_count = MAX_ANCHORS as u32 + 1),
            ("displacement", |f| f.displacement[3][1] = 2.0),
            ("force", |f| f.force[0][0] = f64::NAN),
            ("contact.depth", |f| f.contacts[0].depth = -1e-3),
            ("contact.point", |f| f.contacts[0].point = [1e300; 3]),
            ("contact.normal", |f| f.contacts[0].normal = [0.0, 3.0, 0.0]),
            ("contact.force", |f| f.contacts[0].force[2] = f64::INFINITY),
        ];
        for (field, spoil) in cases {
            let mut f = real_anchors();
            spoil(&mut f);
            let e = check_anchors(&f).unwrap_err();
            let named = match e {
                RangeError::Count { field, .. }
                | RangeError::NonFinite { field, .. }
                | RangeError::OutOfRange { field, .. } => field,
            };
            assert_eq!(named, field, "{e}");
        }
        // entries past the count are not looked at
        let mut f = real_anchors();
        f.displacement[4] = [f64::NAN; 3];
        f.contacts[1].depth = -5.0;
        assert_eq!(check_anchors(&f), Ok(()));

        let d = DeviceFrame {
            commanded_force: [1e5, 0.0, 0.0],
            ..DeviceFrame::default()
        };
        assert!(check_device(&d).is_err());
        let d = DeviceFrame {
            orientation: [0.0; 4],
            ..DeviceFrame::default()
        };
        assert!(check_device(&d).is_err());
        t.max_force_n = -1.0;
        assert!(check_telemetry(&t).is_err());
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<f64>(),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            -2.0f64..2.0,
            Just(f64::MAX),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// A hostile frame (any count, any value in any valid slot) never panics, and passes
        /// only if every value it holds is finite and within its bound.
        #[test]
        fn hostile_anchor_frames_are_rejected_unless_every_value_is_in_range(
            anchors in 0u32..(MAX_ANCHORS as u32 + 3),
            contacts in 0u32..(MAX_CONTACTS as u32 + 3),
            slot in 0usize..MAX_ANCHORS,
            x in any_f64(),
            depth in any_f64(),
        ) {
            let mut f = real_anchors();
            f.anchor_count = anchors;
            f.contact_count = contacts;
            f.displacement[slot] = [x, 0.0, 0.0];
            f.contacts[0].depth = depth;
            let r = check_anchors(&f);
            let counts_ok = anchors as usize <= MAX_ANCHORS && contacts as usize <= MAX_CONTACTS;
            let x_used = (slot as u32) < anchors;
            let x_ok = !x_used || (x.is_finite() && x.abs() <= MAX_DISPLACEMENT_M);
            let depth_ok = contacts == 0 || (depth.is_finite() && (0.0..=MAX_DEPTH_M).contains(&depth));
            prop_assert_eq!(r.is_ok(), counts_ok && x_ok && depth_ok, "{:?}", r);
        }

        /// Any bytes read as a device frame's numbers: never a panic; accepted ones are in
        /// range.
        #[test]
        fn hostile_device_frames_never_pass_out_of_range_values(
            vals in proptest::collection::vec(any_f64(), 16),
            tools in any::<u32>(),
        ) {
            let mut d = DeviceFrame::default();
            d.position.copy_from_slice(&vals[0..3]);
            d.velocity.copy_from_slice(&vals[3..6]);
            d.commanded_force.copy_from_slice(&vals[6..9]);
            d.commanded_torque.copy_from_slice(&vals[9..12]);
            d.orientation.copy_from_slice(&vals[12..16]);
            d.tool_count = tools;
            if check_device(&d).is_ok() {
                prop_assert!(vals.iter().all(|x| x.is_finite()));
                prop_assert!(d.commanded_force.iter().all(|x| x.abs() <= MAX_FORCE_N));
                prop_assert!(d.position.iter().all(|x| x.abs() <= MAX_POSITION_M));
                prop_assert!(tools as usize <= MAX_TOOLS);
            }
        }
    }
}
