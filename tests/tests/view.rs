//! The live view (`mesh-worker --serve`, docs/view.md) against the real haptic server: the
//! page and the vendored three.js bundle over HTTP, and the WebSocket stream read by a client
//! in this process (tokio-tungstenite), decoded here from the documented layout.
//!
//! The worker serves on `127.0.0.1:0` and names the port it got in its log ("live view at
//! http://127.0.0.1:PORT/"), so no port is guessed. Every wait has a deadline; children are
//! killed on drop. Rates are printed, not asserted.
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use system_tests::{spawn_server, spawn_worker, view_addr};
use test_support::{Proc, unique_prefix};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

const MAGIC: &[u8; 4] = b"BSKV";
const KIND_REST: u16 = 1;
const KIND_FRAME: u16 = 2;
const KIND_STATUS: u16 = 3;

fn web_file(name: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../crates/mesh-worker/web")
        .join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("read {}: {e}", p.display()))
}

/// A plain HTTP/1.1 GET: (status line, headers, body).
fn http_get(addr: &str, path: &str) -> (String, String, Vec<u8>) {
    let mut s = TcpStream::connect(addr).expect("connect to the view");
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut raw = Vec::new();
    let _ = s.read_to_end(&mut raw).expect("read the response");
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a header block");
    let head = String::from_utf8_lossy(&raw[..split]).into_owned();
    let (status, headers) = head.split_once("\r\n").unwrap_or((&head, ""));
    (
        status.to_owned(),
        headers.to_ascii_lowercase(),
        raw[split + 4..].to_vec(),
    )
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}
fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}
fn f32s(b: &[u8], at: usize, n: usize) -> Vec<f32> {
    b[at..at + 4 * n]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// A message's kind after checking its preamble.
fn kind(b: &[u8]) -> u16 {
    assert!(b.len() >= 8, "a message of {} bytes", b.len());
    assert_eq!(&b[..4], MAGIC, "magic");
    assert_eq!(u16::from_le_bytes([b[4], b[5]]), 1, "version");
    u16::from_le_bytes([b[6], b[7]])
}

#[derive(Debug)]
struct Rest {
    hash: u64,
    vertices: usize,
    anchors: usize,
    positions: Vec<f32>,
}

fn decode_rest(b: &[u8]) -> Rest {
    let (v, t, a, l) = (
        u32_at(b, 16) as usize,
        u32_at(b, 20) as usize,
        u32_at(b, 24) as usize,
        u32_at(b, 28) as usize,
    );
    let at = 40 + l.next_multiple_of(4);
    let len = at + 12 * v + 12 * t + 4 * a + a.next_multiple_of(4);
    assert_eq!(b.len(), len, "rest message length for V={v} T={t} A={a}");
    let tri_at = at + 12 * v;
    for i in 0..3 * t {
        assert!((u32_at(b, tri_at + 4 * i) as usize) < v, "triangle index");
    }
    Rest {
        hash: u64_at(b, 8),
        vertices: v,
        anchors: a,
        positions: f32s(b, at, 3 * v),
    }
}

#[derive(Debug)]
struct Frame {
    hash: u64,
    sequence: u64,
    anchor_sequence: u64,
    device_time_ns: u64,
    vertices: usize,
    anchors: usize,
    tools: usize,
    contacts: usize,
    contact_force: f32,
    positions: Vec<f32>,
}

fn decode_frame(b: &[u8]) -> Frame {
    let (v, a, k, c) = (
        u32_at(b, 48) as usize,
        u32_at(b, 52) as usize,
        u32_at(b, 56) as usize,
        u32_at(b, 60) as usize,
    );
    assert_eq!(
        b.len(),
        72 + 12 * v + 4 * a + 12 * k + 32 * c,
        "frame length"
    );
    Frame {
        hash: u64_at(b, 8),
        sequence: u64_at(b, 16),
        anchor_sequence: u64_at(b, 24),
        device_time_ns: u64_at(b, 32),
        vertices: v,
        anchors: a,
        tools: k,
        contacts: c,
        contact_force: f32::from_le_bytes(b[64..68].try_into().unwrap()),
        positions: f32s(b, 72, 3 * v),
    }
}

fn max_distance(a: &[f32], b: &[f32]) -> f32 {
    a.chunks_exact(3)
        .zip(b.chunks_exact(3))
        .map(|(p, q)| {
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        })
        .fold(0.0, f32::max)
}

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// The next binary message within `deadline`.
async fn next_binary(ws: &mut Ws, deadline: Instant) -> Vec<u8> {
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let m = tokio::time::timeout(left, ws.next())
            .await
            .expect("a message before the deadline")
            .expect("the stream is open")
            .expect("a valid message");
        match m {
            Message::Binary(b) => return b.to_vec(),
            Message::Close(c) => panic!("the view closed the stream: {c:?}"),
            _ => {}
        }
    }
}

#[test]
fn view_serves_the_page_and_streams_the_mesh_frame_by_frame() {
    let prefix = unique_prefix("view");
    let mut server = spawn_server(&prefix, &["--duration-s", "40"]);
    let mut worker = spawn_worker(&prefix, &["--fps", "30", "--serve", "127.0.0.1:0"]);
    let addr = view_addr(&mut worker);
    assert!(addr.starts_with("127.0.0.1:"), "{addr}");

    // (a) the page, its module and the embedded three.js bundle over HTTP
    let (status, headers, body) = http_get(&addr, "/");
    assert!(status.contains(" 200 "), "{status}");
    assert!(headers.contains("content-type: text/html"), "{headers}");
    let page = String::from_utf8(body).unwrap();
    assert!(
        page.contains(r#"<script type="module" src="/view.js">"#),
        "{page}"
    );
    assert!(
        page.contains(r#"data-frames="0""#),
        "the frame counter element"
    );
    let (status, headers, body) = http_get(&addr, "/view.js");
    assert!(status.contains(" 200 "), "{status}");
    assert!(
        headers.contains("content-type: text/javascript"),
        "{headers}"
    );
    assert!(String::from_utf8_lossy(&body).contains("from './three.bundle.js'"));
    let (status, headers, bundle) = http_get(&addr, "/three.bundle.js");
    assert!(status.contains(" 200 "), "{status}");
    assert!(
        headers.contains("content-type: text/javascript"),
        "{headers}"
    );
    assert_eq!(
        bundle,
        web_file("three.bundle.js"),
        "the served bundle is the vendored file"
    );
    let head = String::from_utf8_lossy(&bundle[..bundle.len().min(600)]).into_owned();
    assert!(
        head.contains("@license") && head.contains("Three.js Authors"),
        "{head}"
    );
    let text = String::from_utf8_lossy(&bundle);
    assert!(!text.contains("from\"./three.core.js\"") && !text.contains("from './three.core.js'"));
    assert!(text.contains("OrbitControls"), "OrbitControls is bundled");
    let (status, _, licence) = http_get(&addr, "/three.LICENSE");
    assert!(status.contains(" 200 "), "{status}");
    assert!(String::from_utf8_lossy(&licence).contains("MIT License"));
    let (status, _, _) = http_get(&addr, "/no-such-file");
    assert!(status.contains(" 404 "), "{status}");

    // (b) the WebSocket: the rest mesh first, then frames in order
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let url = format!("ws://{addr}/ws");
    let (frames, rest, statuses, other_seen, elapsed) = rt.block_on(async {
        // a page of another origin may not read the stream
        let mut foreign = url.as_str().into_client_request().unwrap();
        let _ = foreign
            .headers_mut()
            .insert("Origin", "http://evil.example".parse().unwrap());
        assert!(
            tokio_tungstenite::connect_async(foreign).await.is_err(),
            "a foreign Origin was let in"
        );
        // a client that never reads: it must not hold up the others (or the worker)
        let (stalled, _) = tokio_tungstenite::connect_async(url.as_str())
            .await
            .expect("connect the stalled client");
        let (mut ws, _) = tokio_tungstenite::connect_async(url.as_str())
            .await
            .expect("connect to the view's WebSocket");
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut statuses = 0;
        let first = loop {
            let m = next_binary(&mut ws, deadline).await;
            match kind(&m) {
                KIND_STATUS => statuses += 1,
                k => break (k, m),
            }
        };
        assert_eq!(
            first.0, KIND_REST,
            "the first data message is the rest mesh"
        );
        let rest = decode_rest(&first.1);
        let mut frames = Vec::new();
        let started = Instant::now();
        let mut other_seen = false;
        // 4.5 s of frames at 30 fps: the scripted press (1 s down, 2 s hold) moves the surface
        while frames.len() < 135 {
            let m = next_binary(&mut ws, deadline).await;
            match kind(&m) {
                KIND_STATUS => statuses += 1,
                KIND_FRAME => frames.push(decode_frame(&m)),
                KIND_REST => other_seen = true,
                k => panic!("unknown message kind {k}"),
            }
        }
        let elapsed = started.elapsed();
        drop(stalled);
        (frames, rest, statuses, other_seen, elapsed)
    });
    server.assert_running();
    worker.assert_running();
    worker.signal("-TERM");
    let (code, summary) = worker.finish_json(Duration::from_secs(30));
    assert_eq!(code, 0, "{summary}");

    assert!(!other_seen, "one scene: the rest mesh is sent once");
    assert!(rest.vertices > 100 && rest.anchors > 0, "{rest:?}");
    assert_eq!(
        summary["vertices"].as_u64().unwrap() as usize,
        rest.vertices
    );
    for w in frames.windows(2) {
        assert!(
            w[1].sequence > w[0].sequence,
            "sequence {} after {}",
            w[1].sequence,
            w[0].sequence
        );
        assert!(w[1].anchor_sequence > w[0].anchor_sequence);
        assert!(w[1].device_time_ns > w[0].device_time_ns);
    }
    for f in &frames {
        assert_eq!(f.hash, rest.hash);
        assert_eq!(f.vertices, rest.vertices, "frame {}", f.sequence);
        assert_eq!(f.anchors, rest.anchors, "frame {}", f.sequence);
        assert!(f.positions.iter().all(|x| x.is_finite()));
        assert!(f.contact_force.is_finite() && f.contact_force >= 0.0);
    }
    // the ring's one probe, from the device topic (opened with the first frame)
    assert!(frames[1..].iter().all(|f| f.tools == 1), "probe counts");
    // the press moves the surface: frames differ from each other and from the rest shape
    let moved = frames
        .iter()
        .map(|f| max_distance(&f.positions, &frames[0].positions))
        .fold(0.0, f32::max);
    let deepest = frames
        .iter()
        .map(|f| max_distance(&f.positions, &rest.positions))
        .fold(0.0, f32::max);
    assert!(
        moved > 1e-4,
        "positions moved at most {moved:e} m over the frames"
    );
    assert!(
        deepest > 1e-4,
        "largest displacement from rest {deepest:e} m"
    );
    assert!(
        frames
            .iter()
            .any(|f| f.contacts > 0 && f.contact_force > 0.0),
        "a contact region with a force during the press"
    );
    // the worker published every frame the client got (and more: the client skips)
    let published = summary["frames"].as_u64().unwrap();
    let last = frames.last().unwrap().sequence;
    assert!(last < published, "frame {last} of {published} published");
    let received_rate = (frames.len() - 1) as f64 / elapsed.as_secs_f64();
    let skipped_by_client = (last - frames[0].sequence + 1) - frames.len() as u64;
    eprintln!(
        "view: {} frames received at {received_rate:.1}/s over {:.2} s ({skipped_by_client} skipped \
         by the client, {statuses} status messages), worker {} frames at {:.1} fps (configured 30); \
         rest mesh {} vertices, {} anchors; largest displacement {:.3} mm",
        frames.len(),
        elapsed.as_secs_f64(),
        published,
        summary["fps"].as_f64().unwrap_or(0.0),
        rest.vertices,
        rest.anchors,
        deepest * 1e3
    );
    drop(server);
}

/// The rest mesh and `n` frames from the view at `addr` (within 60 s).
fn read_frames(addr: &str, n: usize) -> (Rest, Vec<Frame>) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws"))
            .await
            .expect("connect to the view's WebSocket");
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut rest = None;
        let mut frames = Vec::new();
        while frames.len() < n {
            let m = next_binary(&mut ws, deadline).await;
            match kind(&m) {
                KIND_REST => rest = Some(decode_rest(&m)),
                KIND_FRAME => {
                    assert!(rest.is_some(), "a frame before the rest mesh");
                    frames.push(decode_frame(&m));
                }
                _ => {}
            }
        }
        (rest.expect("a rest mesh"), frames)
    })
}

#[test]
fn launch_view_passes_serve_to_the_worker_and_the_page_streams_until_sigint() {
    let prefix = unique_prefix("view-launch");
    let _worker = system_tests::worker_bin();
    let mut cmd = std::process::Command::new(system_tests::server_bin());
    let _ = cmd
        .args([
            "launch",
            "--prefix",
            &prefix,
            "--rate-hz",
            system_tests::RATE_HZ,
        ])
        .args(["--fps", "30", "--view", "127.0.0.1:0", "--json"])
        .env("RUST_LOG", "info");
    let mut launch = Proc::spawn("haptic-server launch", cmd);
    // port 0: launch says where to look, the worker's forwarded line names the address
    let addr = view_addr(&mut launch);
    assert!(
        launch.has("haptic-server launch: live view on 127.0.0.1:0"),
        "{}",
        launch.log()
    );
    let (status, _, page) = http_get(&addr, "/");
    assert!(status.contains(" 200 "), "{status}");
    assert!(String::from_utf8_lossy(&page).contains("/view.js"));
    let (rest, frames) = read_frames(&addr, 10);
    assert!(frames.iter().all(|f| f.vertices == rest.vertices));
    assert!(frames.windows(2).all(|w| w[1].sequence > w[0].sequence));
    launch.signal("-INT");
    let exit = launch.wait(Duration::from_secs(60));
    assert_eq!(exit.code, 0, "launch after SIGINT:\n{}", exit.stderr);
    let v = exit.json();
    assert!(
        v["worker"]["frames"].as_u64().unwrap() >= frames.len() as u64,
        "{v}"
    );
}

#[test]
fn serve_on_a_non_loopback_address_needs_serve_public() {
    let out = test_support::run(
        system_tests::worker_bin(),
        &["--serve", "0.0.0.0:0", "--duration-s", "0"],
    );
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not a loopback address") && err.contains("--serve-public"),
        "{err}"
    );
    let out = test_support::run(
        system_tests::worker_bin(),
        &["--serve", "not-an-address", "--duration-s", "0"],
    );
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--serve"));
    // a port in use: a runtime failure (exit 1), one line naming the port and the fix
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let out = test_support::run(
        system_tests::worker_bin(),
        &["--serve", &port, "--duration-s", "0"],
    );
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err
        .lines()
        .find(|l| l.contains("could not listen"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(
        line.contains(&format!("127.0.0.1:{port}")) && line.contains("--serve"),
        "{line}"
    );
    assert_eq!(
        line.matches("in use").count(),
        1,
        "the OS error once: {line}"
    );
}
