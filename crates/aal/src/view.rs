//! The mission's live view, for observers of its domain (an HMI attached from another host,
//! issue #19): the executive's side publishes what happens as self-contained messages on
//! `rauvi/mission/view` (a byte slice each: the runner writes JSON), observers read them, and
//! an observer that comes late asks for the story so far on `rauvi/mission/ask`. The view
//! only tells: nothing read from it reaches the executive, whose commands keep their own
//! service (`rauvi/aal/operator`).
//!
//! Both services are in the gateway's allowlist, so an observer on another host sees what one
//! on the executive's host sees.

use std::sync::Arc;

use blackboard::Ipc;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubService;
use serde::{Deserialize, Serialize};

use crate::Error;

/// A view message's first allocation (the publisher grows it for a larger one: the story, a
/// net's drawing).
const INITIAL_LEN: usize = 4096;

/// Messages an observer may have queued before it reads them.
const VIEW_QUEUE: usize = 256;

/// An observer's request for the story so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize)]
#[repr(C)]
pub struct ViewAsk {
    /// Chosen by the observer (the answer goes to every observer: they drop what they have).
    pub nonce: u64,
}

/// The view's services (public for a gateway that carries them, which must open them exactly
/// as the two ends do).
pub struct ViewServices {
    /// `rauvi/mission/view`: the messages, one byte slice each.
    pub view: PubSubService<Ipc, [u8], ()>,
    /// `rauvi/mission/ask`: observers' requests for the story.
    pub ask: PubSubService<Ipc, ViewAsk, ()>,
}

/// Opens (or creates) the view's services of `node`'s domain.
pub fn view_services(node: &Node<Ipc>) -> Result<ViewServices, Error> {
    let name = |n: &str| ServiceName::new(n).map_err(|e| Error::iox("service name", e));
    Ok(ViewServices {
        view: node
            .service_builder(&name("rauvi/mission/view")?)
            .publish_subscribe::<[u8]>()
            .subscriber_max_buffer_size(VIEW_QUEUE)
            .max_publishers(8)
            .max_subscribers(16)
            .open_or_create()
            .map_err(|e| Error::iox("opening the mission view service", e))?,
        ask: node
            .service_builder(&name("rauvi/mission/ask")?)
            .publish_subscribe::<ViewAsk>()
            .subscriber_max_buffer_size(16)
            .max_publishers(16)
            .max_subscribers(8)
            .open_or_create()
            .map_err(|e| Error::iox("opening the mission view's ask service", e))?,
    })
}

fn port_err(e: impl std::error::Error + Send + Sync + 'static) -> Error {
    Error::iox("creating a mission view port", e)
}

/// The executive's end of the view: publishes messages, hears observers ask.
pub struct ViewSender {
    publisher: Publisher<Ipc, [u8], ()>,
    asks: Subscriber<Ipc, ViewAsk, ()>,
    _services: ViewServices,
    _node: Arc<Node<Ipc>>,
}

impl ViewSender {
    /// Opens the view of `node`'s domain.
    pub fn open(node: Arc<Node<Ipc>>) -> Result<Self, Error> {
        let s = view_services(&node)?;
        Ok(Self {
            publisher: s
                .view
                .publisher_builder()
                .initial_max_slice_len(INITIAL_LEN)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(port_err)?,
            asks: s.ask.subscriber_builder().create().map_err(port_err)?,
            _services: s,
            _node: node,
        })
    }

    /// Publishes one message.
    pub fn send(&self, message: &[u8]) -> Result<(), Error> {
        let sample = self
            .publisher
            .loan_slice_uninit(message.len())
            .map_err(|e| Error::iox("loaning a mission view message", e))?;
        sample
            .write_from_slice(message)
            .send()
            .map_err(|e| Error::iox("sending a mission view message", e))?;
        Ok(())
    }

    /// Whether an observer asked for the story since the last call.
    pub fn asked(&self) -> Result<bool, Error> {
        let mut asked = false;
        while self
            .asks
            .receive()
            .map_err(|e| Error::iox("receiving an ask", e))?
            .is_some()
        {
            asked = true;
        }
        Ok(asked)
    }
}

/// An observer's end of the view.
pub struct ViewReceiver {
    subscriber: Subscriber<Ipc, [u8], ()>,
    ask: Publisher<Ipc, ViewAsk, ()>,
    nonce: u64,
    _services: ViewServices,
    _node: Arc<Node<Ipc>>,
}

impl ViewReceiver {
    /// Opens the view of `node`'s domain.
    pub fn open(node: Arc<Node<Ipc>>) -> Result<Self, Error> {
        let s = view_services(&node)?;
        Ok(Self {
            subscriber: s.view.subscriber_builder().create().map_err(port_err)?,
            ask: s.ask.publisher_builder().create().map_err(port_err)?,
            nonce: 0,
            _services: s,
            _node: node,
        })
    }

    /// Asks the executive for the story so far (answered on the view, to every observer).
    pub fn ask(&mut self) -> Result<(), Error> {
        self.nonce += 1;
        self.ask
            .send_copy(ViewAsk { nonce: self.nonce })
            .map_err(|e| Error::iox("sending an ask", e))?;
        Ok(())
    }

    /// The messages that came since the last call, in order.
    pub fn receive(&self) -> Result<Vec<Vec<u8>>, Error> {
        let mut out = Vec::new();
        while let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| Error::iox("receiving a mission view message", e))?
        {
            out.push(sample.payload().to_vec());
        }
        Ok(out)
    }
}
