//! The live view in a real browser: Debian's headless Chromium with software WebGL
//! (SwiftShader), driven through WebDriver (chromedriver, fantoccini without TLS), against the
//! real haptic server and mesh worker.
//!
//! Checks that the page's frame counter (`#frames[data-frames]`) advances, that frames are
//! drawn (`data-drawn`), that the WebGL canvas is not blank and that its pixels differ between
//! two moments of the press, that the page says it is live; then stops the worker and checks
//! that the page says plainly that the worker is gone, and starts another on the same address
//! and checks that the page reconnects by itself and is live again. A screenshot goes to
//! `<target>/artefacts/view-browser.png`. Software rendering on two cores draws far fewer
//! frames than the page receives, so counts are asserted and the rates only printed.
//!
//! Needs `chromium` and `chromedriver` (`apt-get install -y chromium chromium-driver`; `.ci/run`
//! installs them). Without them the test fails on CI (`CI=true`) and is skipped with a loud
//! message elsewhere.
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use fantoccini::{Client, ClientBuilder};
use serde_json::{Value, json};
use system_tests::{spawn_server, spawn_worker, view_addr};
use test_support::{Proc, profile_dir, unique_prefix, until};

/// The page's WebGL canvas as RGBA pixels, kept in `window.__views[name]`; returns the share
/// of pixels that are not the background colour.
const SNAPSHOT_JS: &str = r#"
const name = arguments[0];
const c = document.querySelector('#scene canvas');
const o = document.createElement('canvas');
o.width = c.width; o.height = c.height;
const g = o.getContext('2d');
g.drawImage(c, 0, 0);
const d = g.getImageData(0, 0, o.width, o.height).data;
window.__views = window.__views || {};
window.__views[name] = d;
let lit = 0;
for (let i = 0; i < d.length; i += 4) {
  if (Math.abs(d[i] - 0x1d) + Math.abs(d[i + 1] - 0x21) + Math.abs(d[i + 2] - 0x26) > 24) lit++;
}
return { lit: lit / (d.length / 4), width: o.width, height: o.height };
"#;

/// The share of pixels that differ between two snapshots.
const DIFF_JS: &str = r#"
const a = window.__views[arguments[0]], b = window.__views[arguments[1]];
if (!a || !b || a.length !== b.length) return -1;
let n = 0;
for (let i = 0; i < a.length; i += 4) {
  if (Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 12) n++;
}
return n / (a.length / 4);
"#;

const STATE_JS: &str = r#"
const f = document.getElementById('frames');
return { frames: Number(f.dataset.frames), drawn: Number(f.dataset.drawn),
         state: document.body.dataset.state, banner: document.getElementById('banner').textContent };
"#;

fn find_binary(name: &str) -> Option<PathBuf> {
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .map(|d| Path::new(d).join(name))
        .find(|p| p.is_file())
}

/// Chromium and chromedriver, or None (skip) off CI; on CI their absence fails the test.
fn browser() -> Option<(PathBuf, PathBuf)> {
    let chromium = find_binary("chromium").or_else(|| find_binary("chromium-browser"));
    let driver = find_binary("chromedriver");
    match (chromium, driver) {
        (Some(c), Some(d)) => Some((c, d)),
        (c, d) => {
            let missing = format!(
                "chromium {} and chromedriver {} (apt-get install -y chromium chromium-driver)",
                if c.is_some() { "found" } else { "MISSING" },
                if d.is_some() { "found" } else { "MISSING" }
            );
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "CI=true and the browser test cannot run: {missing}; .ci/run installs them"
            );
            eprintln!(
                "\n\n*** SKIPPED view_browser: {missing}. Not on CI, so the test is skipped; \
                 install them to run it. ***\n\n"
            );
            None
        }
    }
}

/// Kills (by pid) every process whose command line names `marker` (the unique profile dir
/// this test gives Chromium), so a failing test leaves no browser behind.
struct BrowserGuard {
    marker: String,
}

impl Drop for BrowserGuard {
    fn drop(&mut self) {
        let Ok(dir) = std::fs::read_dir("/proc") else {
            return;
        };
        for e in dir.flatten() {
            let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
                continue;
            };
            let Ok(cmd) = std::fs::read(e.path().join("cmdline")) else {
                continue;
            };
            if String::from_utf8_lossy(&cmd).contains(&self.marker) {
                let _ = Command::new("kill")
                    .args(["-KILL", &pid.to_string()])
                    .status();
            }
        }
        let _ = std::fs::remove_dir_all(&self.marker);
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free loopback port")
        .port()
}

async fn js(c: &Client, script: &str, args: Vec<Value>) -> Value {
    c.execute(script, args)
        .await
        .unwrap_or_else(|e| panic!("script failed: {e}"))
}

/// Polls `f` every 100 ms until it gives a value or `within` has passed.
async fn poll<T, F, Fut>(what: &str, within: Duration, mut f: F) -> T
where
    F: FnMut() -> Fut,
    Fut: Future<Output = Option<T>>,
{
    let deadline = Instant::now() + within;
    loop {
        if let Some(v) = f().await {
            return v;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[test]
fn headless_chromium_draws_the_live_view_and_sees_the_worker_go() {
    let Some((chromium, chromedriver)) = browser() else {
        return;
    };
    let prefix = unique_prefix("view-browser");
    let mut server = spawn_server(&prefix, &["--duration-s", "90"]);
    let mut worker = spawn_worker(&prefix, &["--fps", "30", "--serve", "127.0.0.1:0"]);
    let addr = view_addr(&mut worker);

    let profile = std::env::temp_dir().join(format!("{prefix}-chromium"));
    let guard = BrowserGuard {
        marker: profile.display().to_string(),
    };
    let port = free_port();
    let mut driver_cmd = Command::new(&chromedriver);
    let _ = driver_cmd.args([format!("--port={port}"), "--allowed-ips=127.0.0.1".into()]);
    let mut driver = Proc::spawn("chromedriver", driver_cmd);
    until(
        Instant::now() + Duration::from_secs(30),
        "chromedriver to listen",
        || {
            driver.assert_running();
            std::net::TcpStream::connect(("127.0.0.1", port)).ok()
        },
    );

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let artefacts = profile_dir()
        .parent()
        .map_or_else(|| profile_dir().join("artefacts"), |t| t.join("artefacts"));
    let shot = artefacts.join("view-browser.png");
    let report = rt.block_on(async {
        let mut caps = serde_json::Map::new();
        let _ = caps.insert(
            "goog:chromeOptions".into(),
            json!({
                "binary": chromium.display().to_string(),
                "args": [
                    "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                    "--enable-unsafe-swiftshader", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync", "--no-first-run",
                    "--disable-dev-shm-usage", "--window-size=1000,760",
                    format!("--user-data-dir={}", profile.display()),
                ],
            }),
        );
        let c = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
            .capabilities(caps)
            .connect(&format!("http://127.0.0.1:{port}"))
            .await
            .expect("a WebDriver session with headless Chromium");
        c.goto(&format!("http://{addr}/"))
            .await
            .expect("load the page");
        // the first frame arrives and is drawn
        let first = poll(
            "the page's first drawn frame",
            Duration::from_secs(90),
            || async {
                let s = js(&c, STATE_JS, vec![]).await;
                (s["drawn"].as_u64()? >= 1).then_some(s)
            },
        )
        .await;
        let t0 = Instant::now();
        let f0 = first["frames"].as_u64().unwrap();
        let a = js(&c, SNAPSHOT_JS, vec![json!("a")]).await;
        let lit = a["lit"].as_f64().unwrap();
        assert!(
            lit > 0.02,
            "the WebGL canvas is blank: {:.2} % of {}x{} pixels differ from the background",
            lit * 100.0,
            a["width"],
            a["height"]
        );
        // the press moves the surface and the probe: the drawn pixels change
        let changed = poll(
            "the canvas to change under the press",
            Duration::from_secs(30),
            || async {
                let _ = js(&c, SNAPSHOT_JS, vec![json!("b")]).await;
                let d = js(&c, DIFF_JS, vec![json!("a"), json!("b")])
                    .await
                    .as_f64()?;
                (d > 0.001).then_some(d)
            },
        )
        .await;
        // 60 more frames received (2 s at the worker's 30 fps)
        let live = poll(
            "60 more frames on the page",
            Duration::from_secs(60),
            || async {
                let s = js(&c, STATE_JS, vec![]).await;
                (s["frames"].as_u64()? >= f0 + 60).then_some(s)
            },
        )
        .await;
        let dt = t0.elapsed().as_secs_f64();
        assert_eq!(live["state"], "live", "{live}");
        let png = c.screenshot().await.expect("a screenshot");
        assert!(png.starts_with(b"\x89PNG"), "a PNG screenshot");
        std::fs::create_dir_all(&artefacts).expect("artefacts dir");
        std::fs::write(&shot, &png).expect("write the screenshot");
        // the worker goes: the page says so
        worker.signal("-TERM");
        let gone = poll(
            "the page to say the worker is gone",
            Duration::from_secs(30),
            || async {
                let s = js(&c, STATE_JS, vec![]).await;
                (s["state"] == "disconnected" || s["state"] == "stale").then_some(s)
            },
        )
        .await;
        // a worker on the same address again: the page reconnects by itself and goes live
        let exit = worker.wait(Duration::from_secs(30));
        let mut again = spawn_worker(&prefix, &["--fps", "30", "--serve", &addr]);
        let _ = view_addr(&mut again);
        let before = gone["frames"].as_u64().unwrap_or(0);
        let back = poll(
            "the page to reconnect and go live",
            Duration::from_secs(60),
            || async {
                let s = js(&c, STATE_JS, vec![]).await;
                (s["state"] == "live" && s["frames"].as_u64()? > before).then_some(s)
            },
        )
        .await;
        c.close().await.expect("close the session");
        again.signal("-TERM");
        let again = again.wait(Duration::from_secs(30));
        assert_eq!(again.code, 0, "{}", again.stderr);
        (first, live, changed, dt, gone, back, exit)
    });
    let (first, live, changed, dt, gone, back, exit) = report;
    assert_eq!(exit.code, 0, "{}", exit.stderr);
    let summary = exit.json();
    assert!(
        gone["banner"]
            .as_str()
            .unwrap_or("")
            .contains("DISCONNECTED")
            || gone["banner"].as_str().unwrap_or("").contains("STALE"),
        "{gone}"
    );
    server.assert_running();
    let frames = live["frames"].as_u64().unwrap() - first["frames"].as_u64().unwrap();
    let drawn = live["drawn"].as_u64().unwrap() - first["drawn"].as_u64().unwrap();
    eprintln!(
        "view_browser: page received {frames} frames in {dt:.2} s ({:.1}/s) and drew {drawn} \
         ({:.1}/s); worker {} frames at {:.1} fps; {:.1} % of the canvas changed under the press; \
         screenshot {}; reconnected at frame {}",
        frames as f64 / dt,
        drawn as f64 / dt,
        summary["frames"],
        summary["fps"].as_f64().unwrap_or(0.0),
        changed * 100.0,
        shot.display(),
        back["frames"]
    );
    drop(driver);
    drop(guard);
}
