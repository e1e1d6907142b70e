//! The iceoryx2 services (docs/services.md): each stream is a publish–subscribe
//! service paired with an event service of the same name, so that a reader
//! blocks on a WaitSet (with a deadline) instead of polling.
//!
//! Names: `<prefix>/ground/<station>`, `<prefix>/health/<station>`, `<prefix>/train/<track>`,
//! `<prefix>/forecast/<site>`, `<prefix>/advisory/<bridge>`, where the prefix is `railquake` or, for a
//! run that must not meet another (the demo, the tests),
//! `railquake/<run id>`.

use core::fmt::Debug;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

/// A transport failure, with what failed.
#[derive(Debug, thiserror::Error)]
#[error("iceoryx2: {what}: {detail}")]
pub struct TransportError {
    /// What was being done.
    pub what: String,
    /// The library's error.
    pub detail: String,
}

fn fail(what: &str, e: impl Debug) -> TransportError {
    TransportError {
        what: what.to_string(),
        detail: format!("{e:?}"),
    }
}

/// Packets a subscriber keeps unread before the oldest is overwritten: ten
/// seconds of 100 Hz single-sample packets.
pub const BUFFER: usize = 1024;

/// Service names under one prefix.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Names {
    prefix: String,
}

impl Names {
    /// The production names (`railquake/...`).
    pub fn production() -> Self {
        Self {
            prefix: "railquake".into(),
        }
    }

    /// Names private to one run (`railquake/<run>/...`).
    pub fn for_run(run: &str) -> Self {
        Self {
            prefix: format!("railquake/{run}"),
        }
    }

    /// Ground packets of a station.
    pub fn ground(&self, station: u32) -> String {
        format!("{}/ground/{station}", self.prefix)
    }

    /// Health reports of a station's ingest.
    pub fn health(&self, station: u32) -> String {
        format!("{}/health/{station}", self.prefix)
    }

    /// Train states of a track.
    pub fn train(&self, track: &str) -> String {
        format!("{}/train/{track}", self.prefix)
    }

    /// Forecasts for a site.
    pub fn forecast(&self, site: &str) -> String {
        format!("{}/forecast/{site}", self.prefix)
    }

    /// Advisories of a bridge.
    pub fn advisory(&self, bridge: &str) -> String {
        format!("{}/advisory/{bridge}", self.prefix)
    }
}

/// Keeps iceoryx2's own log to errors (its notes about the default
/// configuration would interleave with the advisory timeline).
pub fn quiet_logs() {
    set_log_level(iceoryx2::prelude::LogLevel::Error);
}

/// A node of this process; first removes what dead processes left behind.
pub fn node(name: &str) -> Result<Node<ipc::Service>, TransportError> {
    let _ = Node::<ipc::Service>::try_cleanup_dead_nodes(Config::global_config());
    let node_name = NodeName::new(name).map_err(|e| fail("node name", e))?;
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| fail("node", e))
}

fn service_name(name: &str) -> Result<ServiceName, TransportError> {
    ServiceName::new(name).map_err(|e| fail(name, e))
}

/// The publish–subscribe service `name` and its event twin (opened, or
/// created with this module's limits).
fn open_pair<T: Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<(PubSubFactory<T>, EventFactory), TransportError> {
    let sn = service_name(name)?;
    let pubsub = node
        .service_builder(&sn)
        .publish_subscribe::<T>()
        .subscriber_max_buffer_size(BUFFER)
        .max_publishers(4)
        .max_subscribers(8)
        .open_or_create()
        .map_err(|e| fail(name, e))?;
    let event = node
        .service_builder(&sn)
        .event()
        .open_or_create()
        .map_err(|e| fail(name, e))?;
    Ok((pubsub, event))
}

type PubSubFactory<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;
type EventFactory = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

/// The writing end of a stream.
pub struct Sender<T: Debug + ZeroCopySend + 'static> {
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
}

/// The reading end of a stream.
pub struct Receiver<T: Debug + ZeroCopySend + 'static> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
}

impl<T: Debug + Copy + ZeroCopySend + 'static> Sender<T> {
    /// Opens (or creates) the stream `name`.
    pub fn open(node: &Node<ipc::Service>, name: &str) -> Result<Self, TransportError> {
        let (pubsub, event) = open_pair::<T>(node, name)?;
        Ok(Self {
            publisher: pubsub
                .publisher_builder()
                .create()
                .map_err(|e| fail(name, e))?,
            notifier: event
                .notifier_builder()
                .create()
                .map_err(|e| fail(name, e))?,
        })
    }

    /// Publishes a copy of `value` and wakes the readers.
    pub fn send(&self, value: T) -> Result<(), TransportError> {
        self.publisher
            .send_copy(value)
            .map_err(|e| fail("send", e))?;
        self.notifier.notify().map_err(|e| fail("notify", e))?;
        Ok(())
    }
}

impl<T: Debug + Copy + ZeroCopySend + 'static> Receiver<T> {
    /// Opens (or creates) the stream `name`.
    pub fn open(node: &Node<ipc::Service>, name: &str) -> Result<Self, TransportError> {
        let (pubsub, event) = open_pair::<T>(node, name)?;
        Ok(Self {
            subscriber: pubsub
                .subscriber_builder()
                .buffer_size(BUFFER)
                .create()
                .map_err(|e| fail(name, e))?,
            listener: event
                .listener_builder()
                .create()
                .map_err(|e| fail(name, e))?,
        })
    }

    /// The listener, to attach to a WaitSet.
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Consumes the pending wake-ups and returns every pending value, oldest
    /// first.
    pub fn drain(&self) -> Result<Vec<T>, TransportError> {
        while let Ok(Some(_)) = self.listener.try_wait_one() {}
        let mut out = Vec::new();
        while let Some(sample) = self.subscriber.receive().map_err(|e| fail("receive", e))? {
            out.push(*sample);
        }
        Ok(out)
    }
}
