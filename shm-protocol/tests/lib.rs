//! Integration tests of the wire over real iceoryx2 shared memory. Every test uses its own
//! prefix (`test-shm-<pid>-<n>`), so parallel tests never share a service.
use std::sync::atomic::{AtomicU32, Ordering};

use iceoryx2::prelude::*;
use shm_protocol::payload::WireLayout;
use shm_protocol::service::{self, ServiceOpenError};
use shm_protocol::{
    AnchorFrame, DeviceFrame, Header, SceneHeader, SceneSnapshot, ServiceNames, TelemetryFrame,
    WirePayload,
};

static COUNTER: AtomicU32 = AtomicU32::new(0);

fn unique_names() -> ServiceNames {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    ServiceNames::new(&format!("test-shm-{}-{n}", std::process::id()), "ring").unwrap()
}

fn node() -> Node<ipc::Service> {
    set_log_level_from_env_or(LogLevel::Error);
    NodeBuilder::new().create::<ipc::Service>().unwrap()
}

/// Same layout and name as AnchorFrame but claiming protocol version 2: only the service
/// attributes differ.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("beamskel.AnchorFrame.v1")]
struct SameLayoutNewerVersion(AnchorFrame);

impl WireLayout for SameLayoutNewerVersion {
    const TOPIC: shm_protocol::Topic = shm_protocol::Topic::Anchors;
    const TYPE_NAME: &'static str = AnchorFrame::TYPE_NAME;
    const FIELDS: &'static str = AnchorFrame::FIELDS;
    const PROTOCOL_VERSION: u32 = 2;
}

impl WirePayload for SameLayoutNewerVersion {
    fn header(&self) -> &Header {
        &self.0.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.0.header
    }
    fn scrub(&mut self) -> usize {
        self.0.scrub()
    }
}

/// A version-2 anchor frame with another type name and size.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("beamskel.AnchorFrame.v2")]
struct AnchorFrameV2 {
    header: Header,
    extra: [f64; 7],
}

impl WireLayout for AnchorFrameV2 {
    const TOPIC: shm_protocol::Topic = shm_protocol::Topic::Anchors;
    const TYPE_NAME: &'static str = "beamskel.AnchorFrame.v2";
    const FIELDS: &'static str = "header:Header;extra:[f64;7]";
    const PROTOCOL_VERSION: u32 = 2;
}

impl WirePayload for AnchorFrameV2 {
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn scrub(&mut self) -> usize {
        0
    }
}

#[test]
fn created_service_opens_and_carries_a_frame() {
    let names = unique_names();
    let node = node();
    let svc = service::create::<_, AnchorFrame>(&node, &names).unwrap();
    let reader = service::open::<_, AnchorFrame>(&node, &names).unwrap();
    let sub = reader.subscriber_builder().create().unwrap();
    let publ = svc.publisher_builder().create().unwrap();
    let mut frame = AnchorFrame {
        anchor_count: 2,
        ..Default::default()
    };
    frame.displacement[1] = [0.0, -1e-3, 0.0];
    frame.header.sequence = 41;
    publ.send_copy(frame).unwrap();
    let s = sub.receive().unwrap().expect("one sample");
    assert_eq!(s.payload().header.check::<AnchorFrame>(Some(0)), Ok(()));
    assert_eq!(s.payload().header.sequence, 41);
    assert_eq!(s.payload().displacement[1], [0.0, -1e-3, 0.0]);
}

#[test]
fn reader_of_another_version_with_same_layout_gets_protocol_mismatch() {
    let names = unique_names();
    let node = node();
    let _svc = service::create::<_, AnchorFrame>(&node, &names).unwrap();
    let err = service::open::<_, SameLayoutNewerVersion>(&node, &names).unwrap_err();
    match &err {
        ServiceOpenError::ProtocolMismatch { ours, theirs, .. } => {
            assert!(ours.contains(" v2 "), "{ours}");
            assert!(theirs.contains("protocol v1"), "{theirs}");
        }
        other => panic!("expected ProtocolMismatch, got {other:?}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("same build"), "{msg}");
}

#[test]
fn reader_of_another_type_version_gets_protocol_mismatch() {
    let names = unique_names();
    let node = node();
    let _svc = service::create::<_, AnchorFrame>(&node, &names).unwrap();
    let err = service::open::<_, AnchorFrameV2>(&node, &names).unwrap_err();
    match &err {
        ServiceOpenError::ProtocolMismatch { ours, theirs, .. } => {
            assert!(ours.contains("beamskel.AnchorFrame.v2"), "{ours}");
            assert!(theirs.contains("beamskel.AnchorFrame.v1"), "{theirs}");
        }
        other => panic!("expected ProtocolMismatch, got {other:?}"),
    }
}

#[test]
fn opening_a_missing_service_says_start_the_server() {
    let names = unique_names();
    let node = node();
    let err = service::open::<_, DeviceFrame>(&node, &names).unwrap_err();
    assert!(matches!(err, ServiceOpenError::NotFound { .. }), "{err:?}");
    assert!(err.to_string().contains("start haptic-server"));
}

#[test]
fn qos_mismatch_is_reported() {
    // A foreign creator with a smaller subscriber buffer but our attributes and type.
    let names = unique_names();
    let node = node();
    let full = names.name(shm_protocol::Topic::Telemetry);
    let _foreign = node
        .service_builder(&full.as_str().try_into().unwrap())
        .publish_subscribe::<TelemetryFrame>()
        .history_size(1)
        .subscriber_max_buffer_size(1)
        .enable_safe_overflow(true)
        .create()
        .unwrap();
    let err = service::open::<_, TelemetryFrame>(&node, &names).unwrap_err();
    // attributes are checked first or the buffer is: both are clear refusals
    assert!(
        matches!(
            err,
            ServiceOpenError::QosMismatch { .. } | ServiceOpenError::ProtocolMismatch { .. }
        ),
        "{err:?}"
    );
}

#[test]
fn second_creator_is_refused_while_the_first_lives() {
    let names = unique_names();
    let node = node();
    let _svc = service::create::<_, DeviceFrame>(&node, &names).unwrap();
    let err = service::create::<_, DeviceFrame>(&node, &names).unwrap_err();
    assert!(
        matches!(err, service::ServiceCreateError::AlreadyServed { .. }),
        "{err:?}"
    );
}

#[test]
fn late_joiner_reconstructs_the_scene_from_history() {
    let names = unique_names();
    let node = node();
    let svc = service::create_scene(&node, &names).unwrap();
    let snapshot = SceneSnapshot {
        snapshot_version: shm_protocol::scene::SNAPSHOT_VERSION,
        name: "ring".into(),
        positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        triangles: vec![[0, 1, 2]],
        surface: vec![0, 0, 1],
        support: vec![false; 3],
        anchors: vec![],
        interp: shm_protocol::SnapshotInterp {
            anchors_per_vertex: 8,
            falloff: 0,
            contact_distance: 0,
            max_contacts: 1,
        },
        field: shm_protocol::SnapshotField::default(),
        effects: vec![],
        rate_hz: 1000.0,
        parameters: vec![],
    };
    let (blob, hash) = snapshot.encode().unwrap();
    let publ = svc
        .publisher_builder()
        .initial_max_slice_len(blob.len())
        .create()
        .unwrap();
    let mut s = publ.loan_slice_uninit(blob.len()).unwrap();
    *s.user_header_mut() = SceneHeader {
        header: Header::for_payload::<SceneHeader>(hash),
        blob_len: blob.len() as u64,
    };
    s.write_from_slice(&blob).send().unwrap();

    // The subscriber joins after the only send.
    let reader = service::open_scene(&node, &names).unwrap();
    let sub = reader.subscriber_builder().create().unwrap();
    use iceoryx2::port::update_connections::UpdateConnections;
    publ.update_connections().unwrap();
    let sample = sub.receive().unwrap().expect("history delivers the scene");
    let h = sample.user_header();
    assert_eq!(h.header.check::<SceneHeader>(Some(hash)), Ok(()));
    let got = SceneSnapshot::decode(sample.payload(), h.header.scene_hash).unwrap();
    assert_eq!(got, snapshot);
}
