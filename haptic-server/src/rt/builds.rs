//! The builder thread: the `skeleton` tier's region builds run here, off the servo thread
//! (issue 13: builds never delay a tick).
//!
//! ```text
//! servo thread                                   builder thread (normal priority)
//!   ThreadedBuilds::submit ── requests (ArrayQueue<BuildRequest>, Copy) ──> pop all, keep the
//!                                                newest per slot, build each into a free box
//!   ThreadedBuilds::receive <── done (ArrayQueue<Box<BuildResult>>) ─────── push the box
//!     copy out, give the box back ── free (ArrayQueue<Box<BuildResult>>) ─>
//! ```
//!
//! Every queue is preallocated and bounded, and every box is allocated before the loop starts:
//! the servo thread's two calls are one lock-free push or pop each (each index of a queue has
//! one writer, so no retry loop ever spins) and a copy; they never allocate, free, lock or
//! make a system call. A full request queue refuses the request and the model retries it next
//! tick. The builder thread polls its queue every [`IDLE_POLL`] when idle (the servo never
//! wakes it: a wake-up is a system call). `HeadlessRun` and `deform scene` keep building
//! inline (`deform_core::physical::builds`).
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crossbeam_queue::ArrayQueue;
use deform_core::physical::{BuildRequest, BuildResult, BuildService, ResponseSolver};

/// How long the idle builder thread sleeps between looks at its queue.
pub const IDLE_POLL: Duration = Duration::from_micros(200);

/// The servo's end: a [`BuildService`] that hands builds to the builder thread.
pub struct ThreadedBuilds {
    requests: Arc<ArrayQueue<BuildRequest>>,
    done: Arc<ArrayQueue<Box<BuildResult>>>,
    free: Arc<ArrayQueue<Box<BuildResult>>>,
}

impl core::fmt::Debug for ThreadedBuilds {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("ThreadedBuilds")
    }
}

impl BuildService for ThreadedBuilds {
    fn submit(&mut self, request: &BuildRequest) -> bool {
        self.requests.push(*request).is_ok()
    }

    fn receive(&mut self, into: &mut BuildResult) -> bool {
        let Some(b) = self.done.pop() else {
            return false;
        };
        *into = *b;
        if let Err(b) = self.free.push(b) {
            // cannot happen (the free queue holds every box); never free on the servo thread
            std::mem::forget(b);
        }
        true
    }
}

/// The builder thread (owned by the server: dropping it stops and joins the thread).
#[derive(Debug)]
pub struct BuilderThread {
    stop: Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<u64>>,
}

impl BuilderThread {
    /// Starts a builder thread running `solver` for a model of `max_contacts` regions, and the
    /// service the model hands its builds to.
    ///
    /// # Errors
    ///
    /// The thread could not be spawned.
    pub fn spawn(
        solver: ResponseSolver,
        max_contacts: usize,
    ) -> std::io::Result<(Self, ThreadedBuilds)> {
        let capacity = 2 * max_contacts.max(1) + 2;
        let requests = Arc::new(ArrayQueue::new(capacity));
        let done = Arc::new(ArrayQueue::new(capacity));
        let free = Arc::new(ArrayQueue::new(capacity));
        for _ in 0..capacity {
            let _ = free.push(BuildResult::boxed());
        }
        let stop = Arc::new(AtomicBool::new(false));
        let service = ThreadedBuilds {
            requests: Arc::clone(&requests),
            done: Arc::clone(&done),
            free: Arc::clone(&free),
        };
        let thread_stop = Arc::clone(&stop);
        let handle = std::thread::Builder::new()
            .name("builder".into())
            .spawn(move || {
                let mut pending: Vec<BuildRequest> = Vec::with_capacity(capacity);
                while !thread_stop.load(Ordering::Relaxed) {
                    // everything asked for so far, the newest request per slot
                    pending.clear();
                    while let Some(r) = requests.pop() {
                        if let Some(old) = pending.iter_mut().find(|p| p.slot == r.slot) {
                            *old = r;
                        } else {
                            pending.push(r);
                        }
                    }
                    if pending.is_empty() {
                        std::thread::sleep(IDLE_POLL);
                        continue;
                    }
                    pending.sort_by_key(|r| r.ticket);
                    for r in &pending {
                        let mut b = loop {
                            if let Some(b) = free.pop() {
                                break b;
                            }
                            if thread_stop.load(Ordering::Relaxed) {
                                return deform_core::physics::region_builds_on_this_thread();
                            }
                            std::thread::sleep(IDLE_POLL);
                        };
                        solver.build(r, &mut b);
                        if let Err(b) = done.push(b) {
                            let _ = free.push(b);
                        }
                    }
                }
                deform_core::physics::region_builds_on_this_thread()
            })?;
        Ok((
            Self {
                stop,
                handle: Some(handle),
            },
            service,
        ))
    }

    /// Stops the thread and returns how many builds it ran (0 if it panicked).
    pub fn finish(mut self) -> u64 {
        self.join()
    }

    fn join(&mut self) -> u64 {
        self.stop.store(true, Ordering::Relaxed);
        self.handle.take().map_or(0, |h| h.join().unwrap_or(0))
    }
}

impl Drop for BuilderThread {
    fn drop(&mut self) {
        let _ = self.join();
    }
}

/// Moves the region builds of `model` to a new builder thread when its tier has region builds
/// (`skeleton`), with `samples` interim compliance samples (`PhysicalSkeletonModel::
/// set_build_service`); `None` for the other tiers (the `paper` tier still builds its skeletons
/// on the servo thread; the `precomputed` tier has no builds).
///
/// # Errors
///
/// The thread could not be spawned.
pub fn attach(
    model: &mut deform_core::tiers::SceneModel,
    samples: usize,
) -> std::io::Result<Option<BuilderThread>> {
    let deform_core::tiers::SceneModel::Skeleton(m) = model else {
        return Ok(None);
    };
    let (thread, service) = BuilderThread::spawn(
        m.solver().clone(),
        deform_core::physics::Physics::max_regions(m),
    )?;
    m.set_build_service(Some(Box::new(service)), samples); // rt-ok: before the loop starts
    Ok(Some(thread))
}
