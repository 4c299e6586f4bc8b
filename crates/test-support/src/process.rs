//! Child processes for tests: spawned with both output pipes drained on threads (a chatty
//! child never blocks on a full pipe), waited on with deadlines, killed on drop.
use std::ffi::OsStr;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::until;

/// One output pipe, read line by line on its own thread.
#[derive(Debug, Clone)]
struct Pipe {
    lines: Arc<Mutex<Vec<String>>>,
    done: Arc<AtomicBool>,
}

impl Pipe {
    fn drain(r: impl Read + Send + 'static) -> Self {
        let p = Self {
            lines: Arc::default(),
            done: Arc::default(),
        };
        let q = p.clone();
        let _ = std::thread::spawn(move || {
            for line in BufReader::new(r).lines().map_while(Result::ok) {
                q.lines.lock().unwrap_or_else(|e| e.into_inner()).push(line);
            }
            q.done.store(true, Ordering::Release);
        });
        p
    }

    fn text(&self) -> String {
        self.lines
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .join("\n")
    }
}

/// How a [`Proc`] ended: its exit code (-1: killed by a signal) and everything it printed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Exit {
    /// Exit code, -1 when ended by a signal.
    pub code: i32,
    /// Standard output, lines joined by `\n`.
    pub stdout: String,
    /// Standard error, lines joined by `\n`.
    pub stderr: String,
}

impl Exit {
    /// The last line of stdout parsed as JSON (the summary convention of every binary here).
    ///
    /// # Panics
    ///
    /// If that line is not JSON.
    pub fn json(&self) -> serde_json::Value {
        let last = self.stdout.lines().last().unwrap_or("");
        serde_json::from_str(last).unwrap_or_else(|e| {
            panic!(
                "last stdout line {last:?} is not JSON ({e}); stderr:\n{}",
                self.stderr
            )
        })
    }
}

/// A child process with stdin closed and stdout/stderr collected; killed on drop.
#[derive(Debug)]
pub struct Proc {
    name: String,
    child: Child,
    stdout: Pipe,
    stderr: Pipe,
}

impl Proc {
    /// Spawns `cmd` (stdin null, stdout and stderr piped and drained).
    ///
    /// # Panics
    ///
    /// If the process cannot be spawned.
    pub fn spawn(name: &str, mut cmd: Command) -> Self {
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("spawn {name}: {e}"));
        let stdout = Pipe::drain(child.stdout.take().expect("piped stdout"));
        let stderr = Pipe::drain(child.stderr.take().expect("piped stderr"));
        Self {
            name: name.to_owned(),
            child,
            stdout,
            stderr,
        }
    }

    /// The child's process id.
    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// Whether any stderr line so far contains `needle`.
    pub fn has(&self, needle: &str) -> bool {
        self.stderr
            .lines
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .any(|l| l.contains(needle))
    }

    /// Stderr so far.
    pub fn log(&self) -> String {
        self.stderr.text()
    }

    /// Whether the child is still running.
    ///
    /// # Panics
    ///
    /// If its status cannot be queried.
    pub fn is_running(&mut self) -> bool {
        self.child.try_wait().expect("try_wait").is_none()
    }

    /// Panics (with the child's stderr) if it has exited.
    pub fn assert_running(&mut self) {
        if let Some(s) = self.child.try_wait().expect("try_wait") {
            panic!("{} exited early ({s}):\n{}", self.name, self.log());
        }
    }

    /// Sends `sig` (`-TERM`, `-INT`, `-KILL`, ...) with `kill`.
    ///
    /// # Panics
    ///
    /// If `kill` fails.
    pub fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .args([sig, &self.child.id().to_string()])
            .status()
            .expect("run kill");
        assert!(ok.success(), "kill {sig} {}", self.child.id());
    }

    /// Waits for a killed child; its exit code (`None`: ended by a signal).
    ///
    /// # Panics
    ///
    /// If waiting fails.
    pub fn wait_killed(mut self) -> Option<i32> {
        self.child.wait().expect("wait").code()
    }

    /// Waits up to `within` for the exit and for both pipes to close.
    ///
    /// # Panics
    ///
    /// If the child does not exit in time (with its stderr in the message).
    pub fn wait(mut self, within: Duration) -> Exit {
        let deadline = Instant::now() + within;
        let status = loop {
            if let Some(s) = self.child.try_wait().expect("try_wait") {
                break s;
            }
            assert!(
                Instant::now() < deadline,
                "{} did not exit within {within:?}:\n{}",
                self.name,
                self.log()
            );
            std::thread::sleep(Duration::from_millis(5));
        };
        let name = &self.name;
        until(deadline, &format!("{name}'s output to close"), || {
            (self.stdout.done.load(Ordering::Acquire) && self.stderr.done.load(Ordering::Acquire))
                .then_some(())
        });
        Exit {
            code: status.code().unwrap_or(-1),
            stdout: self.stdout.text(),
            stderr: self.stderr.text(),
        }
    }

    /// [`Proc::wait`], then the exit code and the last stdout line as JSON.
    ///
    /// # Panics
    ///
    /// As [`Proc::wait`], or if the last line is not JSON.
    pub fn finish_json(self, within: Duration) -> (i32, serde_json::Value) {
        let e = self.wait(within);
        let v = e.json();
        (e.code, v)
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Runs `bin` with `args` to completion and returns its output.
///
/// # Panics
///
/// If it cannot be started.
pub fn run(bin: impl AsRef<OsStr>, args: &[&str]) -> Output {
    let bin = bin.as_ref();
    Command::new(bin)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("run {}: {e}", bin.to_string_lossy()))
}

/// The stdout of a successful run.
///
/// # Panics
///
/// If the run failed (with its status and stderr) or stdout is not UTF-8.
pub fn stdout_ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed ({:?}): {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone()).expect("UTF-8 stdout")
}

static BUILD_LOCK: Mutex<()> = Mutex::new(());

/// The `<target>/<profile>` directory of the running test binary.
///
/// # Panics
///
/// If the test executable's path has no parent (not run by cargo).
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let deps = exe.parent().expect("test exe has a parent");
    let dir = if deps.file_name().is_some_and(|n| n == "deps") {
        deps.parent().expect("deps has a parent")
    } else {
        deps
    };
    dir.to_path_buf()
}

/// Path of the workspace binary `bin` of package `package`, built once if it is missing.
///
/// A test binary lives in `<target>/<profile>/deps/`, the workspace's binaries in
/// `<target>/<profile>/`. `cargo test --workspace` builds every binary before any test runs;
/// when a single package is tested and the binary is missing, it is built with the same
/// cargo, profile and target dir. (A binary that exists is used as is: after changing it,
/// build it or run `cargo test --workspace`.)
///
/// # Panics
///
/// If the build fails.
pub fn workspace_binary(package: &str, bin: &str) -> PathBuf {
    let dir = profile_dir();
    let path = dir.join(bin);
    let _guard = BUILD_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !path.exists() {
        build(package, &dir);
    }
    assert!(path.exists(), "{} was not built", path.display());
    path
}

fn build(package: &str, profile_dir: &Path) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let target_dir = profile_dir.parent().expect("profile dir has a parent");
    let mut cmd = Command::new(cargo);
    let _ = cmd
        .args(["build", "-p", package, "--bins"])
        .arg("--target-dir")
        .arg(target_dir);
    if profile_dir.file_name().is_some_and(|n| n == "release") {
        let _ = cmd.arg("--release");
    }
    let status = cmd
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .expect("run cargo build");
    assert!(status.success(), "cargo build -p {package} failed");
}
