//! The recording reader (`RecordReader`, both formats) on any bytes: the first byte picks
//! what goes in front (nothing, the MCAP magic, the bincode format's magic), the reader opens
//! the file and reads every entry to the end. Each call must consume input or end: more
//! entries than bytes would be a hang.
#![no_main]
use libfuzzer_sys::fuzz_target;
use shm_protocol::record::{MCAP_MAGIC, RECORD_MAGIC, RecordReader};

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let mut bytes = Vec::with_capacity(rest.len() + 8);
    match pick % 3 {
        0 => {}
        1 => bytes.extend_from_slice(&MCAP_MAGIC),
        _ => bytes.extend_from_slice(&RECORD_MAGIC),
    }
    bytes.extend_from_slice(rest);
    let Ok(mut r) = RecordReader::new(bytes.as_slice()) else {
        return;
    };
    let mut calls = 0usize;
    loop {
        calls += 1;
        assert!(calls <= bytes.len() + 2, "more entries than bytes: a hang");
        match r.next_entry() {
            Ok(Some(_)) => {}
            Ok(None) => break,
            Err(e) if e.is_recoverable() => {}
            Err(_) => {
                assert!(
                    matches!(r.next_entry(), Ok(None)),
                    "the read ends after an error"
                );
                break;
            }
        }
    }
    let _ = r.truncation();
});
