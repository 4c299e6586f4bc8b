//! Typed create (server) and open (everyone else) helpers for every topic.
//!
//! The creator stamps two service attributes, `beamskel.protocol = <version>` and
//! `beamskel.layout = <layout hash, hex>`, and applies [`Qos::of`] its topic. The opener
//! requires both attributes with its own values and requests the same QoS, so a reader from
//! another build fails here with [`ServiceOpenError::ProtocolMismatch`] or
//! [`ServiceOpenError::QosMismatch`], naming what differs, instead of decoding garbage.
//!
//! Everything uses iceoryx2's default configuration (no config file), so the stock `iox2`
//! CLI lists and reads these services.
use core::fmt::Debug;

use iceoryx2::node::Node;
use iceoryx2::prelude::{MessagingPattern, ZeroCopySend};
use iceoryx2::service::Service;
use iceoryx2::service::attribute::{
    AttributeKey, AttributeSpecifier, AttributeValue, AttributeVerifier,
};
use iceoryx2::service::builder::publish_subscribe::{
    Builder, PublishSubscribeCreateError, PublishSubscribeOpenError,
};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use iceoryx2::service::service_name::ServiceName;

use crate::names::ServiceNames;
use crate::payload::{MeshHeader, SceneHeader, WireLayout, WirePayload};
use crate::qos::Qos;

/// Attribute key carrying the protocol version.
pub const ATTR_PROTOCOL: &str = "beamskel.protocol";
/// Attribute key carrying the layout hash (`0x` + 16 hex digits).
pub const ATTR_LAYOUT: &str = "beamskel.layout";

/// A fixed-size topic's service (anchors, device, telemetry).
pub type FixedService<S, P> = PortFactory<S, P, ()>;
/// A slice topic's service (scene: `[u8]` + [`SceneHeader`], mesh: `[f32]` + [`MeshHeader`]).
pub type SliceService<S, T, H> = PortFactory<S, [T], H>;

/// Why the server could not create a service.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ServiceCreateError {
    /// iceoryx2 rejected the service name. Fix: use a shorter/plainer prefix or scene name.
    #[error("invalid service name {service:?}; use a plain prefix and scene name")]
    InvalidName {
        /// The full service name.
        service: String,
    },
    /// A live process already serves this name. Fix: stop the other server, or give this one
    /// another scene name or `--prefix`.
    #[error(
        "service {service:?} is already served by a running process; stop it or pick another --prefix"
    )]
    AlreadyServed {
        /// The full service name.
        service: String,
    },
    /// Any other iceoryx2 failure (permissions, corrupted shared memory, ...). Fix: see the
    /// cause; `/dev/shm` and `/tmp/iceoryx2` must be writable by this user.
    #[error("could not create service {service:?}: {cause}; check /dev/shm and /tmp/iceoryx2")]
    Iceoryx {
        /// The full service name.
        service: String,
        /// iceoryx2's error.
        cause: String,
    },
}

/// Why a reader could not open a service.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ServiceOpenError {
    /// iceoryx2 rejected the service name. Fix: check prefix and scene name.
    #[error("invalid service name {service:?}; check prefix and scene name")]
    InvalidName {
        /// The full service name.
        service: String,
    },
    /// No such service. Fix: start the server (`haptic-server run`), or use its scene name
    /// and `--prefix`.
    #[error(
        "service {service:?} does not exist; start haptic-server or check the scene name and --prefix"
    )]
    NotFound {
        /// The full service name.
        service: String,
    },
    /// The service speaks another protocol version or payload layout. Fix: run every process
    /// from the same build.
    #[error(
        "protocol mismatch on {service:?}: this process speaks {ours}, the service speaks {theirs}; run every process from the same build"
    )]
    ProtocolMismatch {
        /// The full service name.
        service: String,
        /// Our type name, protocol version and layout hash.
        ours: String,
        /// The service's type name, protocol version and layout hash.
        theirs: String,
    },
    /// The service exists with other QoS settings. Fix: run every process from the same build.
    #[error(
        "QoS mismatch on {service:?}: {what}; run every process from the same build (QoS lives in shm_protocol::qos)"
    )]
    QosMismatch {
        /// The full service name.
        service: String,
        /// What differs.
        what: &'static str,
    },
    /// Any other iceoryx2 failure. Fix: see the cause.
    #[error("could not open service {service:?}: {cause}")]
    Iceoryx {
        /// The full service name.
        service: String,
        /// iceoryx2's error.
        cause: String,
    },
}

fn service_name(full: &str) -> Option<ServiceName> {
    ServiceName::new(full).ok()
}

fn apply_qos<P, H, S>(b: Builder<P, H, S>, q: Qos) -> Builder<P, H, S>
where
    P: Debug + iceoryx2::prelude::IceoryxSend + ?Sized,
    H: Debug + ZeroCopySend,
    S: Service,
{
    b.history_size(q.history)
        .subscriber_max_buffer_size(q.subscriber_max_buffer)
        .subscriber_max_borrowed_samples(q.subscriber_max_borrowed)
        .max_publishers(q.max_publishers)
        .max_subscribers(q.max_subscribers)
        .max_nodes(q.max_nodes)
        .enable_safe_overflow(q.safe_overflow)
}

fn layout_value<L: WireLayout>() -> String {
    format!("{:#018x}", L::LAYOUT_HASH)
}

fn specifier<L: WireLayout>() -> AttributeSpecifier {
    // Keys and values are short ASCII constants, far inside iceoryx2's capacities, and two
    // attributes are far below its attribute limit; `None` here would be a bug and yields a
    // service without attributes (which readers then reject as a protocol mismatch).
    attribute_pairs::<L>()
        .and_then(|(k1, v1, k2, v2)| {
            AttributeSpecifier::new()
                .define(&k1, &v1)
                .and_then(|s| s.define(&k2, &v2))
                .ok()
        })
        .unwrap_or_default()
}

fn verifier<L: WireLayout>() -> AttributeVerifier {
    attribute_pairs::<L>()
        .and_then(|(k1, v1, k2, v2)| {
            AttributeVerifier::new()
                .require(&k1, &v1)
                .and_then(|s| s.require(&k2, &v2))
                .ok()
        })
        .unwrap_or_default()
}

type AttributePairs = (AttributeKey, AttributeValue, AttributeKey, AttributeValue);

fn attribute_pairs<L: WireLayout>() -> Option<AttributePairs> {
    Some((
        AttributeKey::try_from(ATTR_PROTOCOL).ok()?,
        AttributeValue::try_from(L::PROTOCOL_VERSION.to_string().as_str()).ok()?,
        AttributeKey::try_from(ATTR_LAYOUT).ok()?,
        AttributeValue::try_from(layout_value::<L>().as_str()).ok()?,
    ))
}

fn map_create(
    e: PublishSubscribeCreateError,
    full: &str,
    retry_open: impl FnOnce() -> Result<(), PublishSubscribeOpenError>,
) -> Result<(), ServiceCreateError> {
    if e == PublishSubscribeCreateError::AlreadyExists {
        // Either a live server, or a stale one left behind by a crash: opening cleans stale
        // state (and then reports DoesNotExist), so the caller may retry create once.
        return match retry_open() {
            Err(PublishSubscribeOpenError::DoesNotExist) => Ok(()),
            _ => Err(ServiceCreateError::AlreadyServed {
                service: full.to_owned(),
            }),
        };
    }
    Err(ServiceCreateError::Iceoryx {
        service: full.to_owned(),
        cause: format!("{e:?}"),
    })
}

fn map_open<S: Service, L: WireLayout>(
    e: PublishSubscribeOpenError,
    full: &str,
    name: &ServiceName,
    node: &Node<S>,
) -> ServiceOpenError {
    use PublishSubscribeOpenError as E;
    let service = full.to_owned();
    match e {
        E::DoesNotExist => ServiceOpenError::NotFound { service },
        E::IncompatibleTypes | E::IncompatibleAttributes => ServiceOpenError::ProtocolMismatch {
            ours: format!(
                "{} v{} layout {}",
                L::TYPE_NAME,
                L::PROTOCOL_VERSION,
                layout_value::<L>()
            ),
            theirs: describe_existing(name, node),
            service,
        },
        E::DoesNotSupportRequestedMinBufferSize => ServiceOpenError::QosMismatch {
            service,
            what: "the subscriber buffer is smaller",
        },
        E::DoesNotSupportRequestedMinHistorySize => ServiceOpenError::QosMismatch {
            service,
            what: "the history is shorter",
        },
        E::DoesNotSupportRequestedMinSubscriberBorrowedSamples => ServiceOpenError::QosMismatch {
            service,
            what: "fewer borrowed samples are allowed",
        },
        E::DoesNotSupportRequestedAmountOfPublishers => ServiceOpenError::QosMismatch {
            service,
            what: "fewer publishers are allowed",
        },
        E::DoesNotSupportRequestedAmountOfSubscribers => ServiceOpenError::QosMismatch {
            service,
            what: "fewer subscribers are allowed",
        },
        E::DoesNotSupportRequestedAmountOfNodes => ServiceOpenError::QosMismatch {
            service,
            what: "fewer nodes are allowed",
        },
        E::IncompatibleOverflowBehavior => ServiceOpenError::QosMismatch {
            service,
            what: "the overflow behaviour differs",
        },
        other => ServiceOpenError::Iceoryx {
            service,
            cause: format!("{other:?}"),
        },
    }
}

/// Describes an existing service's payload type and protocol attributes, for error messages.
fn describe_existing<S: Service>(name: &ServiceName, node: &Node<S>) -> String {
    let details = match S::details(name, node.config(), MessagingPattern::PublishSubscribe) {
        Ok(Some(d)) => d,
        _ => return "an unknown type (the service could not be inspected)".to_owned(),
    };
    let cfg = &details.static_details;
    let types = cfg.publish_subscribe().message_type_details();
    let attr = |k: &str| {
        AttributeKey::try_from(k)
            .ok()
            .and_then(|key| cfg.attributes().key_value(&key, 0).map(|v| v.to_string()))
            .unwrap_or_else(|| "?".to_owned())
    };
    format!(
        "payload {} ({} B) / header {} ({} B), protocol v{} layout {}",
        types.payload.type_name(),
        types.payload.size(),
        types.user_header.type_name(),
        types.user_header.size(),
        attr(ATTR_PROTOCOL),
        attr(ATTR_LAYOUT)
    )
}

/// Creates the service of fixed-size payload `P` (server side).
///
/// # Errors
///
/// [`ServiceCreateError`]: bad name, already served by a live process, or an iceoryx2 failure.
pub fn create<S: Service, P: WirePayload>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<FixedService<S, P>, ServiceCreateError> {
    let full = names.name(P::TOPIC);
    let name = service_name(&full).ok_or_else(|| ServiceCreateError::InvalidName {
        service: full.clone(),
    })?;
    let build = || {
        apply_qos(
            node.service_builder(&name).publish_subscribe::<P>(),
            Qos::of(P::TOPIC),
        )
    };
    match build().create_with_attributes(&specifier::<P>()) {
        Ok(s) => Ok(s),
        Err(e) => {
            map_create(e, &full, || build().open().map(drop))?;
            build()
                .create_with_attributes(&specifier::<P>())
                .map_err(|e| ServiceCreateError::Iceoryx {
                    service: full,
                    cause: format!("{e:?}"),
                })
        }
    }
}

/// Opens the service of fixed-size payload `P` (reader side).
///
/// # Errors
///
/// [`ServiceOpenError`]: not found, protocol/layout mismatch, QoS mismatch, iceoryx2 failure.
pub fn open<S: Service, P: WirePayload>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<FixedService<S, P>, ServiceOpenError> {
    let full = names.name(P::TOPIC);
    let name = service_name(&full).ok_or_else(|| ServiceOpenError::InvalidName {
        service: full.clone(),
    })?;
    apply_qos(
        node.service_builder(&name).publish_subscribe::<P>(),
        Qos::of(P::TOPIC),
    )
    .open_with_attributes(&verifier::<P>())
    .map_err(|e| map_open::<S, P>(e, &full, &name, node))
}

/// Creates a slice service: payload `[T]` with user header `H` (server or worker side).
///
/// # Errors
///
/// As [`create`].
pub fn create_slice<S, T, H>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<SliceService<S, T, H>, ServiceCreateError>
where
    S: Service,
    T: Debug + ZeroCopySend + Copy + 'static,
    H: WireLayout + Default,
{
    let full = names.name(H::TOPIC);
    let name = service_name(&full).ok_or_else(|| ServiceCreateError::InvalidName {
        service: full.clone(),
    })?;
    let build = || {
        apply_qos(
            node.service_builder(&name)
                .publish_subscribe::<[T]>()
                .user_header::<H>(),
            Qos::of(H::TOPIC),
        )
    };
    match build().create_with_attributes(&specifier::<H>()) {
        Ok(s) => Ok(s),
        Err(e) => {
            map_create(e, &full, || build().open().map(drop))?;
            build()
                .create_with_attributes(&specifier::<H>())
                .map_err(|e| ServiceCreateError::Iceoryx {
                    service: full,
                    cause: format!("{e:?}"),
                })
        }
    }
}

/// Opens a slice service: payload `[T]` with user header `H`.
///
/// # Errors
///
/// As [`open`].
pub fn open_slice<S, T, H>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<SliceService<S, T, H>, ServiceOpenError>
where
    S: Service,
    T: Debug + ZeroCopySend + Copy + 'static,
    H: WireLayout + Default,
{
    let full = names.name(H::TOPIC);
    let name = service_name(&full).ok_or_else(|| ServiceOpenError::InvalidName {
        service: full.clone(),
    })?;
    apply_qos(
        node.service_builder(&name)
            .publish_subscribe::<[T]>()
            .user_header::<H>(),
        Qos::of(H::TOPIC),
    )
    .open_with_attributes(&verifier::<H>())
    .map_err(|e| map_open::<S, H>(e, &full, &name, node))
}

/// Creates the `scene` service (`[u8]` bincode blob + [`SceneHeader`]).
///
/// # Errors
///
/// As [`create`].
pub fn create_scene<S: Service>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<SliceService<S, u8, SceneHeader>, ServiceCreateError> {
    create_slice::<S, u8, SceneHeader>(node, names)
}

/// Opens the `scene` service.
///
/// # Errors
///
/// As [`open`].
pub fn open_scene<S: Service>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<SliceService<S, u8, SceneHeader>, ServiceOpenError> {
    open_slice::<S, u8, SceneHeader>(node, names)
}

/// Creates the `mesh` service (`[f32]` vertex coordinates + [`MeshHeader`]).
///
/// # Errors
///
/// As [`create`].
pub fn create_mesh<S: Service>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<SliceService<S, f32, MeshHeader>, ServiceCreateError> {
    create_slice::<S, f32, MeshHeader>(node, names)
}

/// Opens the `mesh` service.
///
/// # Errors
///
/// As [`open`].
pub fn open_mesh<S: Service>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<SliceService<S, f32, MeshHeader>, ServiceOpenError> {
    open_slice::<S, f32, MeshHeader>(node, names)
}
