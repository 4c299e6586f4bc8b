//! Who can open the shared memory of a running server (issue 12, item 7, security;
//! docs/reliability.md): iceoryx2 0.10 has no setting for the permissions of its files (they
//! are constants in iceoryx2-cal, opened to everyone only by its `dev_permissions` cargo
//! feature, which nothing here enables), so this test pins what it does. With a server
//! serving, every iceoryx2 file in `/dev/shm` and under `/tmp/iceoryx2` belongs to this user
//! and grants the group and the world nothing - except iceoryx2's one global node counter
//! (`iox2_*.global_mgmt`, 16 bytes, mode 0666 by design: every user's nodes draw their ids
//! from it), which holds no sample. Directories may be listed, never written, by others.
use std::collections::BTreeSet;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use shm_protocol::ServiceNames;
use system_tests::{rest_positions, spawn_server};
use test_support::{node, unique_prefix, until};

/// This process's real uid, from `/proc/self/status`.
fn uid() -> u32 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap();
    s.lines()
        .find_map(|l| l.strip_prefix("Uid:"))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|u| u.parse().ok())
        .expect("a Uid line")
}

fn shm_files() -> BTreeSet<PathBuf> {
    std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("iox2_"))
        })
        .collect()
}

/// Every entry under `dir` (recursively), with its metadata; entries that vanish while
/// walking (another test's node ending) are skipped.
fn walk(dir: &Path, out: &mut Vec<(PathBuf, std::fs::Metadata)>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        let Ok(m) = std::fs::symlink_metadata(&p) else {
            continue;
        };
        if m.is_dir() {
            walk(&p, out);
        }
        out.push((p, m));
    }
}

#[test]
fn a_served_scene_s_shared_memory_is_open_to_its_user_only() {
    let me = uid();
    let before = shm_files();
    let prefix = unique_prefix("shm-perm");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let server = spawn_server(&prefix, &[]);
    let node = node();
    // the scene snapshot arrives: every topic of the server exists
    let _ = rest_positions(&node, &names);
    let new: Vec<PathBuf> = until(
        Instant::now() + Duration::from_secs(30),
        "the server's segments in /dev/shm",
        || {
            let n: Vec<PathBuf> = shm_files().difference(&before).cloned().collect();
            (n.len() >= 5).then_some(n)
        },
    );

    let mut checked = 0usize;
    let mut global = 0usize;
    for p in shm_files() {
        let Ok(m) = std::fs::metadata(&p) else {
            continue;
        };
        let mode = m.mode() & 0o7777;
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if name.ends_with(".global_mgmt") {
            // iceoryx2's node counter (iceoryx2 node/global_management_segment.rs:
            // `enable_global_access(true)`): shared by every user's nodes on purpose
            assert_eq!(mode, 0o666, "{name}: {mode:o}");
            assert!(m.len() <= 64, "{name} holds {} bytes", m.len());
            global += 1;
            continue;
        }
        if m.uid() != me {
            continue; // another user's segment: not ours to judge (none on CI)
        }
        assert_eq!(
            mode & 0o077,
            0,
            "{name} is open to the group or the world: mode {mode:o}"
        );
        checked += 1;
    }
    assert!(
        new.iter()
            .any(|p| !p.to_string_lossy().ends_with(".global_mgmt")),
        "new segments: {new:?}"
    );
    assert!(checked >= 5, "only {checked} segments checked");

    let mut entries = Vec::new();
    walk(Path::new("/tmp/iceoryx2"), &mut entries);
    let mut files = 0usize;
    for (p, m) in &entries {
        if m.uid() != me {
            continue;
        }
        let mode = m.mode() & 0o7777;
        if m.is_dir() {
            assert_eq!(
                mode & 0o022,
                0,
                "{} is writable by the group or the world: mode {mode:o}",
                p.display()
            );
        } else {
            assert!(
                m.is_file() || m.file_type().is_socket(),
                "{}: {:?}",
                p.display(),
                m.file_type()
            );
            assert_eq!(
                mode & 0o077,
                0,
                "{} is open to the group or the world: mode {mode:o}",
                p.display()
            );
            files += 1;
        }
    }
    assert!(files >= 1, "no node or service files under /tmp/iceoryx2");
    println!(
        "SHM|{checked} segments in /dev/shm with no group/world bits ({} new for this server), {global} global node counter(s) 0666, {files} files under /tmp/iceoryx2 with no group/world bits",
        new.len()
    );

    server.signal("-TERM");
    let (code, _) = server.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0);
}
