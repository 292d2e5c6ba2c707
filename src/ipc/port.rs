//! One node per process ([`Ipc`]) and typed ports on it, for every fixed-size [`Topic`].

use super::{IpcError, Topic, TransferError};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample_mut_uninit::SampleMutUninit;
use std::cell::RefCell;
use std::marker::PhantomData;
use std::mem::MaybeUninit;
use std::time::Duration;

/// A subscriber that stops reading loses the oldest samples, never blocks the daemon.
const SUBSCRIBER_BUFFER: usize = 16;
/// How many ports may share a service (the daemon, its tools, other processes).
const MAX_SUBSCRIBERS: usize = 16;
const MAX_PUBLISHERS: usize = 4;

/// The process's iceoryx2 node under a prefix (every shared-memory resource's name starts with
/// it; tests use their own).
pub struct Ipc {
    node: Node<ipc::Service>,
    prefix: Option<String>,
}

impl std::fmt::Debug for Ipc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ipc").field("prefix", &self.prefix).finish()
    }
}

/// iceoryx2's configuration under `prefix` (`None`: its default, `iox2_`).
pub(super) fn config(prefix: Option<&str>) -> Result<Config, IpcError> {
    let mut config = Config::default();
    if let Some(p) = prefix {
        config.global.prefix = FileName::new(p.as_bytes())
            .map_err(|e| IpcError::Prefix { prefix: p.into(), reason: format!("{e:?}") })?;
    }
    Ok(config)
}

impl Ipc {
    /// A node for a tool: SIGINT and SIGTERM end [`Ipc::wait`].
    pub fn open(prefix: Option<&str>) -> Result<Ipc, IpcError> {
        Ipc::build(prefix, SignalHandlingMode::HandleTerminationRequests)
    }

    /// A node for the daemon, which handles its signals itself (it must stop the base first).
    pub fn open_without_signals(prefix: Option<&str>) -> Result<Ipc, IpcError> {
        Ipc::build(prefix, SignalHandlingMode::Disabled)
    }

    fn build(prefix: Option<&str>, signals: SignalHandlingMode) -> Result<Ipc, IpcError> {
        let config = config(prefix)?;
        let node = NodeBuilder::new()
            .config(&config)
            .signal_handling_mode(signals)
            .create::<ipc::Service>()
            .map_err(|e| IpcError::Node(e.to_string()))?;
        Ok(Ipc { node, prefix: prefix.map(str::to_string) })
    }

    /// Remove what crashed processes left under `prefix` (their nodes' ports and shared
    /// memory); the number of dead nodes cleaned. Call before opening the services.
    pub fn remove_stale(prefix: Option<&str>) -> Result<usize, IpcError> {
        let config = config(prefix)?;
        let mut dead = Vec::new();
        Node::<ipc::Service>::list(&config, |state| {
            if let NodeState::Dead(view) = state {
                dead.push(view);
            }
            CallbackProgression::Continue
        })
        .map_err(|e| IpcError::Node(format!("listing nodes: {e:?}")))?;
        let mut cleaned = 0;
        for view in dead {
            match view.blocking_remove_stale_resources(Duration::from_secs(1)) {
                Ok(()) => cleaned += 1,
                Err(e) => tracing::warn!("could not clean a dead iceoryx2 node: {e:?}"),
            }
        }
        Ok(cleaned)
    }

    pub(super) fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// A publisher on `T`'s service (created when absent).
    pub fn publisher<T: Topic>(&self) -> Result<TopicPublisher<T>, IpcError> {
        let publisher =
            service::<T>(&self.node)?.publisher_builder().create().map_err(port_error::<T>)?;
        let next = RefCell::new(publisher.loan_uninit().ok());
        Ok(TopicPublisher { next, publisher, _topic: PhantomData })
    }

    /// A subscriber on `T`'s service (created when absent).
    pub fn subscriber<T: Topic>(&self) -> Result<TopicSubscriber<T>, IpcError> {
        let subscriber = service::<T>(&self.node)?
            .subscriber_builder()
            .buffer_size(SUBSCRIBER_BUFFER)
            .create()
            .map_err(port_error::<T>)?;
        Ok(TopicSubscriber { subscriber, _topic: PhantomData })
    }

    /// Wait up to `cycle`; false when the process was asked to stop (SIGINT / SIGTERM, on a
    /// node from [`Ipc::open`]).
    pub fn wait(&self, cycle: Duration) -> bool {
        self.node.wait(cycle).is_ok()
    }
}

type Factory<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;

fn service<T: Topic>(node: &Node<ipc::Service>) -> Result<Factory<T>, IpcError> {
    let err = |reason: String| IpcError::Service { service: T::SERVICE.into(), reason };
    let name: ServiceName = T::SERVICE.try_into().map_err(|e| err(format!("{e:?}")))?;
    node.service_builder(&name)
        .publish_subscribe::<T>()
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(MAX_SUBSCRIBERS)
        .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| err(e.to_string()))
}

pub(super) fn port_error<T: Topic>(e: impl std::fmt::Display) -> IpcError {
    IpcError::Port { service: T::SERVICE.into(), reason: e.to_string() }
}

/// Publishes `T` on its service.
pub struct TopicPublisher<T: Topic> {
    /// A sample loaned after the last send: the loan is half the cost of a publish when the
    /// caches are cold (`benches/pose_latency.rs`), and it is off the pose's path this way.
    next: RefCell<Option<SampleMutUninit<ipc::Service, MaybeUninit<T>, ()>>>,
    publisher: Publisher<ipc::Service, T, ()>,
    _topic: PhantomData<T>,
}

impl<T: Topic> std::fmt::Debug for TopicPublisher<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "TopicPublisher({})", T::SERVICE)
    }
}

impl<T: Topic> TopicPublisher<T> {
    /// Send one value to every subscriber (zero-copy), then loan the sample of the next one.
    pub fn publish(&self, value: T) -> Result<(), TransferError> {
        let service = || T::SERVICE.to_string();
        let held = self.next.borrow_mut().take();
        let sample = match held {
            Some(sample) => sample,
            None => self
                .publisher
                .loan_uninit()
                .map_err(|e| TransferError::Loan { service: service(), reason: e.to_string() })?,
        };
        sample
            .write_payload(value)
            .send()
            .map_err(|e| TransferError::Send { service: service(), reason: e.to_string() })?;
        // A failed loan here is tried again, with its error, by the next publish.
        *self.next.borrow_mut() = self.publisher.loan_uninit().ok();
        Ok(())
    }
}

/// Receives `T` from its service.
pub struct TopicSubscriber<T: Topic> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    _topic: PhantomData<T>,
}

impl<T: Topic> std::fmt::Debug for TopicSubscriber<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "TopicSubscriber({})", T::SERVICE)
    }
}

impl<T: Topic> TopicSubscriber<T> {
    /// The next value, if one has arrived.
    pub fn try_receive(&self) -> Result<Option<T>, TransferError> {
        self.subscriber.receive().map(|s| s.map(|sample| *sample)).map_err(|e| {
            TransferError::Receive { service: T::SERVICE.into(), reason: e.to_string() }
        })
    }
}
