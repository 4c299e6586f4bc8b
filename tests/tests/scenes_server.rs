//! `haptic-server run --scene` serves every shipped scene, including the multi-tool ones:
//! the grasp's three fingers (one on the simulated device, two scripted) form their regions
//! one after another, observed over real iceoryx2 shared memory.
//!
//! The grasp runs at 25 Hz: its tick costs ~10 ms in an unoptimised build (capsule contact
//! over 3024 triangles), and the scripted fingers follow the servo's wall clock, so the
//! regions form at the same scene times (0.85, 1.45, 2.05 s) at any rate. Every test uses its
//! own prefix, waits with deadlines and kills the server if it fails first.
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use shm_protocol::service;
use shm_protocol::{AnchorFrame, DeviceFrame, ServiceNames};
use system_tests::server_bin;
use test_support::{Proc, node, unique_prefix, until};

const MAX_FORCE_N: f64 = 8.5;

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

fn spawn_run(scene: &PathBuf, prefix: &str, rate_hz: &str, duration_s: &str) -> Proc {
    let mut c = Command::new(server_bin());
    let _ = c
        .arg("run")
        .arg("--scene")
        .arg(scene)
        .args(["--prefix", prefix, "--rate-hz", rate_hz])
        .args(["--duration-s", duration_s, "--json"])
        .env("RUST_LOG", "warn");
    Proc::spawn("haptic-server", c)
}

#[test]
fn every_shipped_scene_is_served() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "the shipped scenes: {files:?}");
    for f in &files {
        let prefix = unique_prefix("scene");
        let exit = spawn_run(f, &prefix, "50", "0.5").wait(Duration::from_secs(120));
        assert_eq!(
            exit.code,
            0,
            "{} was not served:\n{}",
            f.display(),
            exit.stderr
        );
        let v = exit.json();
        let ticks = v["ticks"].as_u64().unwrap();
        assert!(ticks >= 10, "{}: {ticks} ticks", f.display());
        assert!(v["max_force_n"].as_f64().unwrap() <= MAX_FORCE_N);
    }
}

#[test]
fn grasp_regions_form_one_after_another_in_the_server() {
    let prefix = unique_prefix("grasp");
    let names = ServiceNames::new(&prefix, "holed-cylinder-grasp").unwrap();
    let mut server = spawn_run(
        &scenes_dir().join("holed-cylinder-grasp.toml"),
        &prefix,
        "25",
        "2.8",
    );
    let node = node();
    let deadline = Instant::now() + Duration::from_secs(120);
    let anchors = until(deadline, "the anchors service", || {
        assert!(server.is_running(), "the server exited before serving");
        service::open::<_, AnchorFrame>(&node, &names).ok()
    });
    // the server creates its services one after the other: wait for this one too
    let device = until(deadline, "the device service", || {
        service::open::<_, DeviceFrame>(&node, &names).ok()
    });
    let a_sub = anchors.subscriber_builder().create().unwrap();
    let d_sub = device.subscriber_builder().create().unwrap();

    // the region count of each frame, in order, and the tools of the regions
    let mut counts: Vec<u32> = Vec::new();
    let mut tools_at_three: Option<Vec<u16>> = None;
    let mut tool_count = 0u32;
    let mut device_frames = 0u64;
    let mut max_device_force = 0.0f64;
    loop {
        let exited = !server.is_running();
        while let Some(s) = a_sub.receive().unwrap() {
            let f = s.payload();
            let n = f.contact_count as usize;
            for c in &f.contacts[..n] {
                let finite = c
                    .point
                    .iter()
                    .chain(&c.normal)
                    .chain(&c.force)
                    .chain([&c.depth])
                    .all(|x| x.is_finite());
                assert!(finite, "region {c:?} is not finite");
            }
            assert!(f.displacement.as_flattened().iter().all(|x| x.is_finite()));
            if n == 3 && tools_at_three.is_none() {
                tools_at_three = Some(f.contacts[..3].iter().map(|c| c.tool).collect());
            }
            counts.push(f.contact_count);
        }
        while let Some(s) = d_sub.receive().unwrap() {
            let d = s.payload();
            device_frames += 1;
            tool_count = d.tool_count;
            let f = d.commanded_force;
            let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            assert!(n.is_finite());
            max_device_force = max_device_force.max(n);
        }
        if exited {
            break;
        }
        assert!(Instant::now() < deadline, "the grasp run did not end");
        std::thread::sleep(Duration::from_millis(5));
    }
    let exit = server.wait(Duration::from_secs(10));
    assert_eq!(exit.code, 0, "server failed:\n{}", exit.stderr);
    assert!(
        device_frames > 20,
        "device frames received: {device_frames}"
    );
    assert_eq!(tool_count, 3, "every tool on the wire");
    assert!(
        max_device_force > 0.1 && max_device_force <= MAX_FORCE_N,
        "device force {max_device_force} N"
    );
    // the first frame with 1, 2 and 3 regions, in that order; never more than 3
    let first = |k: u32| counts.iter().position(|&c| c == k);
    let (f1, f2, f3) = (first(1), first(2), first(3));
    assert!(
        matches!((f1, f2, f3), (Some(a), Some(b), Some(c)) if a < b && b < c),
        "region counts rise 1 -> 2 -> 3: first at {f1:?}, {f2:?}, {f3:?} of {counts:?}"
    );
    assert!(counts.iter().all(|&c| c <= 3), "{counts:?}");
    // up to the third region the count never falls (the fingers keep closing)
    let third = f3.unwrap();
    assert!(
        counts[..=third].windows(2).all(|w| w[1] >= w[0]),
        "the count only rises while the fingers close: {counts:?}"
    );
    assert_eq!(
        tools_at_three,
        Some(vec![0, 1, 2]),
        "formation order: thumb, index, middle"
    );
}
