//! `deform topics`: every iceoryx2 service on this machine; ours (payload type names
//! `beamskel.*`) with publisher and subscriber counts, others marked. A scene topic with a
//! publisher also names the model tier its snapshot says the server runs (`tier`).
use anyhow::Result;
use iceoryx2::prelude::{CallbackProgression, Config, PortFactory as _, Service};
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern;
use serde::Serialize;
use shm_protocol::service::{self as svc};
use shm_protocol::{AnchorFrame, DeviceFrame, SceneSnapshot, ServiceNames, TelemetryFrame, Topic};

use super::shm::{self, S};
use crate::cli::TopicsArgs;

/// One row of the listing (`deform topics --json` prints an array of them).
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct Row {
    /// The service name.
    pub name: String,
    /// Its messaging pattern.
    pub pattern: String,
    /// Its payload type's name (ours: `beamskel.*`, a header type `+ [payload]` for the
    /// scene and mesh topics).
    pub payload: String,
    /// Publishers (our services only, else null).
    pub publishers: Option<usize>,
    /// Subscribers (our services only, else null).
    pub subscribers: Option<usize>,
    /// History size (publish-subscribe services, else null).
    pub history: Option<usize>,
    /// Nodes attached (null when iceoryx2 does not say).
    pub nodes: Option<usize>,
    /// Whether it is one of ours.
    pub ours: bool,
    /// The model tier of the scene's snapshot (`paper`, `skeleton`, `precomputed`): scene topics
    /// with a publisher only.
    pub tier: Option<String>,
}

pub fn run(args: &TopicsArgs) -> Result<()> {
    let node = shm::node()?;
    let mut rows = Vec::new();
    S::list(Config::global_config(), |d| {
        let cfg = &d.static_details;
        let name = cfg.name().to_string();
        let pattern = cfg.messaging_pattern();
        let (payload, history) = match pattern {
            MessagingPattern::PublishSubscribe(_) => {
                let p = cfg.publish_subscribe();
                (
                    p.message_type_details().payload.type_name().to_string(),
                    Some(p.history_size()),
                )
            }
            _ => (String::new(), None),
        };
        // the scene and mesh topics carry [u8]/[f32] with a beamskel user header
        let header = match pattern {
            MessagingPattern::PublishSubscribe(_) => cfg
                .publish_subscribe()
                .message_type_details()
                .user_header
                .type_name()
                .to_string(),
            _ => String::new(),
        };
        let ours = payload.starts_with("beamskel.") || header.starts_with("beamskel.");
        let payload = if header.starts_with("beamskel.") {
            format!("{header} + [{payload}]")
        } else {
            payload
        };
        rows.push(Row {
            name,
            pattern: pattern_name(pattern).to_owned(),
            payload,
            publishers: None,
            subscribers: None,
            history,
            nodes: d.dynamic_details.as_ref().map(|x| x.nodes.len()),
            ours,
            tier: None,
        });
        CallbackProgression::Continue
    })
    .map_err(|e| anyhow::anyhow!("could not list the iceoryx2 services: {e:?}"))?;
    if let Some(p) = &args.prefix {
        let p = p.trim_end_matches('/');
        rows.retain(|r| r.name.starts_with(&format!("{p}/")));
    }
    for r in rows.iter_mut().filter(|r| r.ours) {
        if let Some((pubs, subs)) = counts(&node, &r.name) {
            r.publishers = Some(pubs);
            r.subscribers = Some(subs);
            if pubs > 0 && r.name.ends_with(&format!("/{}", Topic::Scene.as_str())) {
                r.tier = tier(&node, &r.name);
            }
        }
    }
    rows.sort_by(|a, b| b.ours.cmp(&a.ours).then_with(|| a.name.cmp(&b.name)));
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
        return Ok(());
    }
    if rows.is_empty() {
        println!("no services (is haptic-server running?)");
        return Ok(());
    }
    println!(
        "{:<44} {:<44} {:>4} {:>4} {:>4}  ",
        "service", "payload", "pub", "sub", "hist"
    );
    for r in &rows {
        let n = |x: Option<usize>| x.map_or_else(|| "-".to_owned(), |v| v.to_string());
        println!(
            "{:<44} {:<44} {:>4} {:>4} {:>4}  {}",
            r.name,
            if r.payload.is_empty() {
                &r.pattern
            } else {
                &r.payload
            },
            n(r.publishers),
            n(r.subscribers),
            n(r.history),
            match (&r.tier, r.ours) {
                (_, false) => "(not ours)".to_owned(),
                (Some(t), true) => format!("tier {t}"),
                (None, true) => String::new(),
            }
        );
    }
    Ok(())
}

fn pattern_name(p: &MessagingPattern) -> &'static str {
    match p {
        MessagingPattern::PublishSubscribe(_) => "publish-subscribe",
        MessagingPattern::Event(_) => "event",
        MessagingPattern::RequestResponse(_) => "request-response",
        _ => "other",
    }
}

/// The model tier a scene topic's snapshot names (its history sample, waited for briefly: a
/// server publishes it when the topic is created), `None` when no snapshot arrives or it does
/// not decode.
fn tier(node: &iceoryx2::node::Node<S>, full: &str) -> Option<String> {
    let (ns, _) = full.rsplit_once('/')?;
    let (prefix, scene) = ns.rsplit_once('/')?;
    let names = ServiceNames::new(prefix, scene).ok()?;
    let reader = shm::TopicReader::open(node, &names, Topic::Scene, "topics").ok()?;
    let deadline = std::time::Instant::now() + std::time::Duration::from_millis(500);
    while std::time::Instant::now() < deadline {
        match reader.receive() {
            Ok(Some(shm::AnySample::Scene(header, blob))) => {
                let snapshot = SceneSnapshot::decode(&blob, header.scene_hash).ok()?;
                return snapshot
                    .parameters
                    .into_iter()
                    .find(|(k, _)| k == "model_tier")
                    .map(|(_, v)| v);
            }
            Ok(Some(_)) => return None,
            Ok(None) => std::thread::sleep(std::time::Duration::from_millis(10)),
            Err(_) => return None,
        }
    }
    None
}

/// Publisher and subscriber counts of one of our services, opened with its real type.
fn counts(node: &iceoryx2::node::Node<S>, full: &str) -> Option<(usize, usize)> {
    let (ns, topic) = full.rsplit_once('/')?;
    let (prefix, scene) = ns.rsplit_once('/')?;
    let names = ServiceNames::new(prefix, scene).ok()?;
    let topic = Topic::ALL.into_iter().find(|t| t.as_str() == topic)?;
    macro_rules! dc {
        ($open:expr) => {
            $open.ok().map(|s| {
                let d = s.dynamic_config();
                (d.number_of_publishers(), d.number_of_subscribers())
            })
        };
    }
    match topic {
        Topic::Anchors => dc!(svc::open::<S, AnchorFrame>(node, &names)),
        Topic::Device => dc!(svc::open::<S, DeviceFrame>(node, &names)),
        Topic::Telemetry => dc!(svc::open::<S, TelemetryFrame>(node, &names)),
        Topic::Scene => dc!(svc::open_scene::<S>(node, &names)),
        Topic::Mesh => dc!(svc::open_mesh::<S>(node, &names)),
    }
}
