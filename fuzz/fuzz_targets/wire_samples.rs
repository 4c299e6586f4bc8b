//! The raw wire sample validators on any bytes: the `#[repr(C)]` image decoders of every topic
//! (`record::layout::decode_*`, what a reader of a raw sample or an MCAP message runs), then
//! the header check and the value ranges (`range::check_*`) a subscriber applies before using
//! a frame. What passes the range check must be finite.
#![no_main]
use libfuzzer_sys::fuzz_target;
use shm_protocol::record::layout;
use shm_protocol::{AnchorFrame, DeviceFrame, TelemetryFrame, range};

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    // the fixed-size frames: the input fills the image (short inputs are padded with zeros so
    // the value checks are reached, not only the length check)
    let fill = |size: usize| {
        let mut v = rest.to_vec();
        if v.len() < size && pick & 0x80 == 0 {
            v.resize(size, 0);
        }
        v
    };
    match pick % 5 {
        0 => {
            let bytes = fill(size_of::<AnchorFrame>());
            if let Ok(f) = layout::decode_anchors(&bytes) {
                let _ = f.header.check::<AnchorFrame>(None);
                if range::check_anchors(&f).is_ok() {
                    let n = (f.anchor_count as usize).min(shm_protocol::MAX_ANCHORS);
                    assert!(
                        f.displacement[..n]
                            .as_flattened()
                            .iter()
                            .all(|x| x.is_finite())
                    );
                }
            }
        }
        1 => {
            let bytes = fill(size_of::<DeviceFrame>());
            if let Ok(f) = layout::decode_device(&bytes) {
                let _ = f.header.check::<DeviceFrame>(None);
                if range::check_device(&f).is_ok() {
                    assert!(f.commanded_force.iter().all(|x| x.is_finite()));
                    assert!(f.position.iter().all(|x| x.is_finite()));
                }
            }
        }
        2 => {
            let bytes = fill(size_of::<TelemetryFrame>());
            if let Ok(f) = layout::decode_telemetry(&bytes) {
                let _ = f.header.check::<TelemetryFrame>(None);
                let _ = range::check_telemetry(&f);
            }
        }
        3 => {
            let _ = layout::decode_scene(rest);
        }
        _ => {
            let _ = layout::decode_mesh(rest);
        }
    }
});
