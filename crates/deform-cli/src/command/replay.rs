//! `deform replay FILE`: republishes a recording under its namespace (or another) with the
//! recorded timing, scaled by `--speed`. Samples go out unchanged (headers included), so a
//! replayed anchor frame equals the recorded one bit for bit.
//!
//! ```text
//! pass 1: scan the file (topics present, first scene snapshot, time span)
//! create the services of those topics; publish the scene; wait --lead-s (and, with
//!   --wait-subscribers N, until the anchors topic has N subscribers) re-offering the scene
//!   history, so a mesh worker can attach before the first anchor frame
//! pass 2: publish each entry at t0 + offset / speed, offset = the sum of the gaps between
//!   receive times, a gap that goes back counted as 0 and one over --max-gap-s as --max-gap-s
//!   (both reported once), so no recording makes it sleep for centuries
//! ```
//!
//! A file cut inside an entry (the recorder was SIGKILLed) replays every complete entry and
//! says so once; invalid entries are skipped and counted (`recording::Recording`).
use std::collections::BTreeSet;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Result;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::{AllocationStrategy, PortFactory as _};
use shm_protocol::record::{RecordedHeader, RecordedSample};
use shm_protocol::service::{self as svc, ServiceCreateError};
use shm_protocol::{
    AnchorFrame, DeviceFrame, Header, MeshHeader, SceneHeader, ServiceNames, TelemetryFrame, Topic,
};

use super::recording::Recording;
use super::shm::{self, S};
use super::{InputError, RuntimeError};
use crate::cli::ReplayArgs;

/// `deform replay --json`: what was sent.
#[derive(Debug, serde::Serialize, schemars::JsonSchema)]
pub struct ReplaySummary {
    /// The recording replayed.
    pub file: std::path::PathBuf,
    /// Samples published.
    pub sent: u64,
    /// Entries in the recording.
    pub entries: u64,
    /// How long the replay took, linger included [s].
    pub seconds: f64,
    /// The --speed.
    pub speed: f64,
}

struct Scan {
    topics: BTreeSet<&'static str>,
    scene: Option<(RecordedHeader, Vec<u8>)>,
    entries: u64,
    /// Replay time of the last entry [ns] ([`Timeline`]).
    span_ns: u64,
    timeline: Timeline,
}

/// The replay schedule: each entry's offset from the first, from the receive times, with a
/// time that goes back replayed without a wait and a gap longer than `max_gap_ns` shortened
/// to it (both counted), so no recording can make the replay sleep for centuries.
#[derive(Debug, Clone, Copy)]
struct Timeline {
    max_gap_ns: u64,
    prev: Option<u64>,
    offset_ns: u64,
    back: u64,
    long_gaps: u64,
}

impl Timeline {
    fn new(max_gap_s: f64) -> Self {
        Self {
            max_gap_ns: (max_gap_s * 1e9) as u64,
            prev: None,
            offset_ns: 0,
            back: 0,
            long_gaps: 0,
        }
    }

    /// The offset of an entry received at `received_ns` [ns].
    fn at(&mut self, received_ns: u64) -> u64 {
        if let Some(prev) = self.prev {
            let dt = match received_ns.checked_sub(prev) {
                None => {
                    self.back += 1;
                    0
                }
                Some(dt) if dt > self.max_gap_ns => {
                    self.long_gaps += 1;
                    self.max_gap_ns
                }
                Some(dt) => dt,
            };
            self.offset_ns = self.offset_ns.saturating_add(dt);
        }
        self.prev = Some(received_ns);
        self.offset_ns
    }

    /// One line on what was adjusted, if anything.
    fn note(&self, max_gap_s: f64) -> Option<String> {
        let mut parts = Vec::new();
        if self.back > 0 {
            parts.push(format!(
                "{} entr{} received before the one ahead of it (replayed without a wait)",
                self.back,
                if self.back == 1 { "y" } else { "ies" }
            ));
        }
        if self.long_gaps > 0 {
            parts.push(format!(
                "{} gap{} longer than --max-gap-s {max_gap_s} s (shortened to it)",
                self.long_gaps,
                if self.long_gaps == 1 { "" } else { "s" }
            ));
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}

fn scan(path: &Path, max_gap_s: f64) -> Result<Scan> {
    let mut r = Recording::open(path)?;
    let mut s = Scan {
        topics: BTreeSet::new(),
        scene: None,
        entries: 0,
        span_ns: 0,
        timeline: Timeline::new(max_gap_s),
    };
    while let Some(e) = r.next()? {
        s.span_ns = s.timeline.at(e.received_ns);
        s.entries += 1;
        let _ = s.topics.insert(e.sample.topic().as_str());
        if let RecordedSample::Scene { header, blob } = e.sample
            && s.scene.is_none()
        {
            s.scene = Some((header, blob));
        }
    }
    r.report("replay");
    if let Some(note) = s.timeline.note(max_gap_s) {
        eprintln!("deform replay: {}: {note}", path.display());
    }
    Ok(s)
}

fn create_err(e: ServiceCreateError) -> anyhow::Error {
    match e {
        e @ ServiceCreateError::AlreadyServed { .. } => RuntimeError(format!(
            "{e} (replay under another namespace with --prefix, or stop the server first)"
        ))
        .into(),
        e => e.into(),
    }
}

type Pub<P, H> = iceoryx2::port::publisher::Publisher<S, P, H>;
type Factory<P, H> = iceoryx2::service::port_factory::publish_subscribe::PortFactory<S, P, H>;

/// A service handle and its publisher.
type Port<P, H> = (Factory<P, H>, Pub<P, H>);

#[derive(Default)]
struct Publishers {
    anchors: Option<Port<AnchorFrame, ()>>,
    device: Option<Port<DeviceFrame, ()>>,
    telemetry: Option<Port<TelemetryFrame, ()>>,
    scene: Option<Port<[u8], SceneHeader>>,
    mesh: Option<Port<[f32], MeshHeader>>,
}

fn pub_err(e: &dyn core::fmt::Debug) -> anyhow::Error {
    anyhow::anyhow!("could not create a publisher: {e:?}")
}

pub fn run(args: &ReplayArgs) -> Result<()> {
    if !(args.speed.is_finite() && args.speed >= 0.0) {
        return Err(InputError(format!(
            "--speed {} must be >= 0 (0 = as fast as possible)",
            args.speed
        ))
        .into());
    }
    let scan = scan(&args.file, args.max_gap_s)?;
    if scan.entries == 0 {
        return Err(InputError(format!("{} holds no samples", args.file.display())).into());
    }
    let header = Recording::open(&args.file)?.header().clone();
    let names = ServiceNames::new(
        args.prefix.as_deref().unwrap_or(&header.prefix),
        args.scene.as_deref().unwrap_or(&header.scene),
    )
    .map_err(|e| InputError(e.to_string()))?;
    let node = shm::node()?;
    let mut p = Publishers::default();
    let has = |t: Topic| scan.topics.contains(t.as_str());
    // scene first: a worker rebuilds from it before it opens the anchors
    if let Some((h, blob)) = &scan.scene {
        let f = svc::create_scene::<S>(&node, &names).map_err(create_err)?;
        let publ = f
            .publisher_builder()
            .initial_max_slice_len(blob.len().max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| pub_err(&e))?;
        send_scene(&publ, h, blob)?;
        p.scene = Some((f, publ));
    }
    if has(Topic::Anchors) {
        let f = svc::create::<S, AnchorFrame>(&node, &names).map_err(create_err)?;
        let publ = f.publisher_builder().create().map_err(|e| pub_err(&e))?;
        p.anchors = Some((f, publ));
    }
    if has(Topic::Device) {
        let f = svc::create::<S, DeviceFrame>(&node, &names).map_err(create_err)?;
        let publ = f.publisher_builder().create().map_err(|e| pub_err(&e))?;
        p.device = Some((f, publ));
    }
    if has(Topic::Telemetry) {
        let f = svc::create::<S, TelemetryFrame>(&node, &names).map_err(create_err)?;
        let publ = f.publisher_builder().create().map_err(|e| pub_err(&e))?;
        p.telemetry = Some((f, publ));
    }
    if args.with_mesh && has(Topic::Mesh) {
        let f = svc::create_mesh::<S>(&node, &names).map_err(create_err)?;
        let publ = f
            .publisher_builder()
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| pub_err(&e))?;
        p.mesh = Some((f, publ));
    }
    eprintln!(
        "deform replay: {} samples ({}) over {:.2} s under {}/{}",
        scan.entries,
        scan.topics.iter().copied().collect::<Vec<_>>().join(", "),
        scan.span_ns as f64 * 1e-9,
        names.prefix(),
        names.scene()
    );
    // lead-in: re-offer the scene history and wait for subscribers
    let lead_end = Instant::now() + Duration::from_secs_f64(args.lead_s.max(0.0));
    let wait_end = Instant::now() + Duration::from_secs_f64(args.timeout_s.max(0.0));
    loop {
        if let Some((_, publ)) = &p.scene {
            let _ = publ.update_connections();
        }
        let subs = p
            .anchors
            .as_ref()
            .map_or(0, |(f, _)| f.dynamic_config().number_of_subscribers());
        let now = Instant::now();
        if now >= lead_end && subs >= args.wait_subscribers {
            break;
        }
        if now >= wait_end && subs < args.wait_subscribers {
            return Err(RuntimeError(format!(
                "only {subs} of {} subscribers on {} within {:.1} s",
                args.wait_subscribers,
                names.name(Topic::Anchors),
                args.timeout_s
            ))
            .into());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let mut r = Recording::open(&args.file)?;
    let mut timeline = Timeline::new(args.max_gap_s);
    let start = Instant::now();
    let mut sent = 0u64;
    let mut progress = shm::Progress::new("replay");
    let mut last_offer = Instant::now();
    let first_scene_hash = scan.scene.as_ref().map(|(h, _)| h.scene_hash);
    while let Some(e) = r.next()? {
        let offset_ns = timeline.at(e.received_ns);
        if args.speed > 0.0 {
            let wait = Duration::try_from_secs_f64(offset_ns as f64 * 1e-9 / args.speed)
                .unwrap_or(Duration::MAX);
            if let Some(at) = start.checked_add(wait) {
                let now = Instant::now();
                if at > now {
                    std::thread::sleep(at - now);
                }
            }
        }
        match &e.sample {
            RecordedSample::Anchors(a) => {
                if let Some((_, publ)) = &p.anchors {
                    publ.send_copy(a.to_frame())
                        .map_err(|e| anyhow::anyhow!("send failed: {e:?}"))?;
                    sent += 1;
                }
            }
            RecordedSample::Device(d) => {
                if let Some((_, publ)) = &p.device {
                    publ.send_copy(d.to_frame())
                        .map_err(|e| anyhow::anyhow!("send failed: {e:?}"))?;
                    sent += 1;
                }
            }
            RecordedSample::Telemetry(t) => {
                if let Some((_, publ)) = &p.telemetry {
                    publ.send_copy(t.to_frame())
                        .map_err(|e| anyhow::anyhow!("send failed: {e:?}"))?;
                    sent += 1;
                }
            }
            RecordedSample::Scene { header, blob } => {
                // the first snapshot went out before the lead-in; later ones only if new
                if Some(header.scene_hash) != first_scene_hash
                    && let Some((_, publ)) = &p.scene
                {
                    send_scene(publ, header, blob)?;
                    sent += 1;
                }
            }
            RecordedSample::Mesh {
                header,
                anchor_sequence,
                positions,
            } => {
                if let Some((_, publ)) = &p.mesh {
                    let mut s = publ
                        .loan_slice_uninit(positions.len())
                        .map_err(|e| anyhow::anyhow!("loan failed: {e:?}"))?;
                    *s.user_header_mut() = MeshHeader {
                        header: Header::from(header),
                        vertex_count: (positions.len() / 3) as u32,
                        reserved: 0,
                        anchor_sequence: *anchor_sequence,
                    };
                    s.write_from_slice(positions)
                        .send()
                        .map_err(|e| anyhow::anyhow!("send failed: {e:?}"))?;
                    sent += 1;
                }
            }
        }
        if last_offer.elapsed() > Duration::from_millis(10) {
            if let Some((_, publ)) = &p.scene {
                let _ = publ.update_connections();
            }
            last_offer = Instant::now();
        }
        progress.tick(|| format!("{sent} of {} samples sent", scan.entries));
    }
    let linger_end = Instant::now() + Duration::from_secs_f64(args.linger_s.max(0.0));
    while Instant::now() < linger_end {
        if let Some((_, publ)) = &p.scene {
            let _ = publ.update_connections();
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    if args.json {
        let summary = ReplaySummary {
            file: args.file.clone(),
            sent,
            entries: scan.entries,
            seconds: start.elapsed().as_secs_f64(),
            speed: args.speed,
        };
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        println!(
            "replayed {sent} samples in {:.2} s (speed {})",
            start.elapsed().as_secs_f64(),
            args.speed
        );
    }
    Ok(())
}

fn send_scene(publ: &Pub<[u8], SceneHeader>, h: &RecordedHeader, blob: &[u8]) -> Result<()> {
    let mut s = publ
        .loan_slice_uninit(blob.len())
        .map_err(|e| anyhow::anyhow!("loan failed: {e:?}"))?;
    *s.user_header_mut() = SceneHeader {
        header: Header::from(h),
        blob_len: blob.len() as u64,
    };
    s.write_from_slice(blob)
        .send()
        .map_err(|e| anyhow::anyhow!("send failed: {e:?}"))?;
    Ok(())
}
