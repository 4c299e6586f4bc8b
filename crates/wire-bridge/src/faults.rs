//! The `faults` word of the `anchors`, `device` and `telemetry` payloads: one bit per fault,
//! in three bytes by origin, and a decoder that names each bit.
//!
//! ```text
//! bits 0-7    device   (the driver's DeviceFault)        0 not_open, 1 non_finite_reading,
//!                                                        2 out_of_workspace, 3 scheduler_stopped,
//!                                                        4 not_device_clocked, 5 vendor_error,
//!                                                        6 io_error
//! bits 8-15   physics  (deform_core's StepFaults)        8 non_finite_input, 9 non_finite_output,
//!                                                        10 contacts_exceeded, 11 tools_exceeded,
//!                                                        12 skeleton_failed, 13 output_mismatch
//! bits 16-23  servo    (the tick itself)                 16 publish_failed, 17 write_failed,
//!                                                        18 command_rejected, 19 frozen_reading,
//!                                                        20 position_jump, 21 overrun, 22 stalled,
//!                                                        23 panicked
//! ```
//!
//! A tick's word is the OR of the three; telemetry carries the OR over its window.
//! [`SERVO_INFO`] bits (overrun, stalled) report timing, not a fault of the force: they are
//! named on the wire but do not count as fault ticks and do not ramp the force out.
use deform_core::model::StepFaults;

/// Device: `read`/`write` before `open` or after `close`.
pub const DEVICE_NOT_OPEN: u32 = 1 << 0;
/// Device: a NaN or infinite reading (discarded).
pub const DEVICE_NON_FINITE_READING: u32 = 1 << 1;
/// Device: the end effector is outside the workspace (clamped).
pub const DEVICE_OUT_OF_WORKSPACE: u32 = 1 << 2;
/// Device: the device's scheduler stopped or missed its frame.
pub const DEVICE_SCHEDULER_STOPPED: u32 = 1 << 3;
/// Device: `wait_frame` on a self-clocked device.
pub const DEVICE_NOT_DEVICE_CLOCKED: u32 = 1 << 4;
/// Device: a vendor error code.
pub const DEVICE_VENDOR_ERROR: u32 = 1 << 5;
/// Device: a read or write did not reach the device (bus or driver I/O error).
pub const DEVICE_IO_ERROR: u32 = 1 << 6;

/// Physics: a tool pose or probe was not finite (that tool was ignored).
pub const PHYSICS_NON_FINITE_INPUT: u32 = 1 << 8;
/// Physics: a computed value was not finite (zero force, last valid anchors held).
pub const PHYSICS_NON_FINITE_OUTPUT: u32 = 1 << 9;
/// Physics: more contact regions than the capacity; the excess was dropped.
pub const PHYSICS_CONTACTS_EXCEEDED: u32 = 1 << 10;
/// Physics: more tools than the capacity; the excess was ignored.
pub const PHYSICS_TOOLS_EXCEEDED: u32 = 1 << 11;
/// Physics: a region's skeleton could not be built (force rendered, no deformation).
pub const PHYSICS_SKELETON_FAILED: u32 = 1 << 12;
/// Physics: output buffers sized for another model.
pub const PHYSICS_OUTPUT_MISMATCH: u32 = 1 << 13;

/// Physics bits after which the force must ramp to zero (the others are degradations the model
/// contains itself).
pub const PHYSICS_FATAL: u32 = PHYSICS_NON_FINITE_OUTPUT | PHYSICS_OUTPUT_MISMATCH;

/// Servo: publishing a frame failed.
pub const SERVO_PUBLISH_FAILED: u32 = 1 << 16;
/// Servo: writing the device failed.
pub const SERVO_WRITE_FAILED: u32 = 1 << 17;
/// Servo: the limiter rejected a non-finite command.
pub const SERVO_COMMAND_REJECTED: u32 = 1 << 18;
/// Servo: the device's reading (its timestamp) did not change for several ticks.
pub const SERVO_FROZEN_READING: u32 = 1 << 19;
/// Servo: the position moved faster than the velocity bound between two readings.
pub const SERVO_POSITION_JUMP: u32 = 1 << 20;
/// Servo: the tick started more than one period after its deadline (information).
pub const SERVO_OVERRUN: u32 = 1 << 21;
/// Servo: the servo thread did not tick for many periods (the tick after a stall, or the
/// supervisor's watchdog; information).
pub const SERVO_STALLED: u32 = 1 << 22;
/// Servo: the servo, publisher or supervisor thread panicked; the force was ramped out.
pub const SERVO_PANICKED: u32 = 1 << 23;

/// Timing bits: named on the wire, not faults of the force (no ramp-out, no fault tick).
pub const SERVO_INFO: u32 = SERVO_OVERRUN | SERVO_STALLED;

/// Every defined bit with its name, low bit first.
pub const NAMES: [(u32, &str); 21] = [
    (DEVICE_NOT_OPEN, "device_not_open"),
    (DEVICE_NON_FINITE_READING, "device_non_finite_reading"),
    (DEVICE_OUT_OF_WORKSPACE, "device_out_of_workspace"),
    (DEVICE_SCHEDULER_STOPPED, "device_scheduler_stopped"),
    (DEVICE_NOT_DEVICE_CLOCKED, "device_not_device_clocked"),
    (DEVICE_VENDOR_ERROR, "device_vendor_error"),
    (DEVICE_IO_ERROR, "device_io_error"),
    (PHYSICS_NON_FINITE_INPUT, "non_finite_input"),
    (PHYSICS_NON_FINITE_OUTPUT, "non_finite_output"),
    (PHYSICS_CONTACTS_EXCEEDED, "contacts_exceeded"),
    (PHYSICS_TOOLS_EXCEEDED, "tools_exceeded"),
    (PHYSICS_SKELETON_FAILED, "skeleton_failed"),
    (PHYSICS_OUTPUT_MISMATCH, "output_mismatch"),
    (SERVO_PUBLISH_FAILED, "publish_failed"),
    (SERVO_WRITE_FAILED, "write_failed"),
    (SERVO_COMMAND_REJECTED, "command_rejected"),
    (SERVO_FROZEN_READING, "frozen_reading"),
    (SERVO_POSITION_JUMP, "position_jump"),
    (SERVO_OVERRUN, "overrun"),
    (SERVO_STALLED, "stalled"),
    (SERVO_PANICKED, "panicked"),
];

/// The physics bits of one tick's [`StepFaults`]. Allocation-free (servo thread).
#[must_use]
pub const fn physics_bits(f: &StepFaults) -> u32 {
    let mut bits = 0;
    if f.non_finite_input {
        bits |= PHYSICS_NON_FINITE_INPUT;
    }
    if f.non_finite_output {
        bits |= PHYSICS_NON_FINITE_OUTPUT;
    }
    if f.contacts_exceeded {
        bits |= PHYSICS_CONTACTS_EXCEEDED;
    }
    if f.tools_exceeded {
        bits |= PHYSICS_TOOLS_EXCEEDED;
    }
    if f.skeleton_failed {
        bits |= PHYSICS_SKELETON_FAILED;
    }
    if f.output_mismatch {
        bits |= PHYSICS_OUTPUT_MISMATCH;
    }
    bits
}

/// The names of the bits set in `bits`, low bit first; an undefined bit is named `bit_N`.
///
/// # Example
///
/// ```
/// use wire_bridge::faults::{self, describe};
/// assert_eq!(describe(0), "none");
/// assert_eq!(
///     describe(faults::DEVICE_OUT_OF_WORKSPACE | faults::SERVO_WRITE_FAILED | 1 << 30),
///     "device_out_of_workspace,write_failed,bit_30"
/// );
/// ```
pub fn names(bits: u32) -> impl Iterator<Item = std::borrow::Cow<'static, str>> {
    (0..32).filter(move |i| bits & (1 << i) != 0).map(|i| {
        let bit = 1u32 << i;
        NAMES
            .iter()
            .find(|(b, _)| *b == bit)
            .map_or_else(|| format!("bit_{i}").into(), |(_, n)| (*n).into()) // rt-ok: readers only, never the servo thread
    })
}

/// The names of the bits set in `bits`, comma-separated; `"none"` for 0.
#[must_use]
pub fn describe(bits: u32) -> String {
    if bits == 0 {
        return "none".to_owned();
    }
    names(bits).collect::<Vec<_>>().join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bit_is_distinct_and_in_its_byte() {
        let mut acc = 0u32;
        for (bit, name) in NAMES {
            assert_eq!(bit.count_ones(), 1, "{name}");
            assert_eq!(acc & bit, 0, "{name} reuses a bit");
            acc |= bit;
            let byte = bit.trailing_zeros() / 8;
            let expected = if name.starts_with("device_") {
                0
            } else if [
                "publish", "write", "command", "frozen", "position", "overrun", "stalled",
                "panicked",
            ]
            .iter()
            .any(|p| name.starts_with(p))
            {
                2
            } else {
                1
            };
            assert_eq!(byte, expected, "{name} sits in the wrong byte");
        }
    }

    #[test]
    fn physics_bits_follow_each_flag() {
        let all = StepFaults {
            non_finite_input: true,
            non_finite_output: true,
            contacts_exceeded: true,
            tools_exceeded: true,
            skeleton_failed: true,
            output_mismatch: true,
        };
        assert_eq!(physics_bits(&StepFaults::default()), 0);
        assert_eq!(physics_bits(&all), 0x3f << 8);
        let one = StepFaults {
            skeleton_failed: true,
            ..StepFaults::default()
        };
        assert_eq!(describe(physics_bits(&one)), "skeleton_failed");
        assert_eq!(physics_bits(&one) & PHYSICS_FATAL, 0);
    }
}
