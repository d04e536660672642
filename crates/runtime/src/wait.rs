//! Waiting for data: blocks until any registered subscription has a sample, or a timeout.

use rustdds::mio1::{event::Source, Events, Interest, Poll, Token};
use std::time::Duration;

/// A set of subscriptions (or servers and clients) to wait on together.
pub struct WaitSet {
    poll: Poll,
    events: Events,
    next: usize,
}

impl WaitSet {
    /// An empty wait set.
    pub fn new() -> std::io::Result<WaitSet> {
        Ok(WaitSet {
            poll: Poll::new()?,
            events: Events::with_capacity(64),
            next: 0,
        })
    }

    /// Adds a source; the caller drains every source after each wake-up.
    pub fn add<S: Source>(&mut self, source: &mut S) -> std::io::Result<()> {
        self.next += 1;
        self.poll
            .registry()
            .register(source, Token(self.next), Interest::READABLE)
    }

    /// Blocks until a source is readable or `timeout` passes; true when woken by data.
    pub fn wait(&mut self, timeout: Duration) -> std::io::Result<bool> {
        match self.poll.poll(&mut self.events, Some(timeout)) {
            Ok(()) => Ok(!self.events.is_empty()),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => Ok(false),
            Err(e) => Err(e),
        }
    }
}
