//! Lockstep pacing: a node goes on with a frame only once the node upstream of it has dealt
//! with that frame.
//!
//! Two links of the graph are paced this way. The simulator runs frame `n + 1` only after
//! the executor has answered frame `n` (without it, lockstep would run a whole queued chunk
//! in a few milliseconds, and a new command's motion would arrive tens of frames late). The
//! executor acts on frame `n` only after the state machine's command for frame `n` (without
//! it, a command would take effect at whatever frame DDS delivered it, and no two runs of
//! the same seed would agree).
//!
//! A node fed by hand (an upstream that never reports) runs as before: pacing starts with
//! the first report. An upstream silent for `timeout` (killed, restarting) pauses pacing
//! until its next report, so lockstep never hangs on it.
//!
//! A paced link also needs each reader to have the latest message: in lockstep nothing new
//! is published until the reader acts, and volatile QoS replays nothing to a reader that
//! matched after the publish (a node started late or restarted). [`LateReaders`] notices
//! such a reader so that the publisher can send its latest message again.

use std::time::{Duration, Instant};

use ros2_client::Publisher;
use serde::Serialize;

use crate::BiboNode;

/// Whether a frame may be dealt with, given the reports of the node upstream.
#[derive(Debug, Clone)]
pub struct FrameGate {
    upstream: &'static str,
    timeout: Duration,
    reported: Option<u64>,
    waiting_since: Option<Instant>,
    paused: bool,
}

impl FrameGate {
    /// A gate on the reports of `upstream` (named in its warning) that stops waiting for a
    /// report after `timeout`.
    pub fn new(upstream: &'static str, timeout: Duration) -> FrameGate {
        FrameGate {
            upstream,
            timeout,
            reported: None,
            waiting_since: None,
            paused: false,
        }
    }

    /// Records that the upstream node has dealt with frame `frame`.
    pub fn report(&mut self, frame: u64) {
        self.reported = Some(self.reported.map_or(frame, |r| r.max(frame)));
        self.paused = false;
    }

    /// Whether to go on at `now` with what needs frame `needed` dealt with upstream: it was,
    /// the upstream node does not report, or it has been silent for longer than the timeout.
    pub fn may_go(&mut self, needed: u64, now: Instant) -> bool {
        let Some(reported) = self.reported else {
            return true;
        };
        if self.paused || reported >= needed {
            self.waiting_since = None;
            return true;
        }
        let since = *self.waiting_since.get_or_insert(now);
        if now.duration_since(since) < self.timeout {
            return false;
        }
        tracing::warn!(
            "nothing from {} for frame {needed} within {:.1} s: going on unpaced until it reports again",
            self.upstream,
            self.timeout.as_secs_f64()
        );
        self.paused = true;
        self.waiting_since = None;
        true
    }
}

/// Counts the readers matched to one publisher, to notice those that joined since the last
/// look (and would otherwise wait for a message that went out before them).
#[derive(Debug, Clone, Default)]
pub struct LateReaders {
    matched: usize,
}

impl LateReaders {
    /// Whether more readers match `publisher` (created by `node`) than at the last call.
    pub fn joined<M: Serialize>(&mut self, publisher: &Publisher<M>, node: &BiboNode) -> bool {
        self.update(publisher.get_subscription_count(node.ros_node_ref()))
    }

    /// Records the matched count, saying whether it grew.
    fn update(&mut self, matched: usize) -> bool {
        let grew = matched > self.matched;
        self.matched = matched;
        grew
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gate() -> FrameGate {
        FrameGate::new("the executor", Duration::from_secs(1))
    }

    #[test]
    fn without_reports_every_frame_may_go() {
        let mut gate = gate();
        let now = Instant::now();
        assert!((1..100).all(|f| gate.may_go(f, now)));
    }

    #[test]
    fn once_reporting_a_frame_waits_for_its_report() {
        let mut gate = gate();
        let now = Instant::now();
        gate.report(4);
        assert!(gate.may_go(4, now));
        assert!(!gate.may_go(5, now));
        gate.report(5);
        assert!(gate.may_go(5, now));
        // A report of an older frame (a late duplicate) does not move the gate back.
        gate.report(2);
        assert!(gate.may_go(5, now) && !gate.may_go(6, now));
    }

    #[test]
    fn a_silent_upstream_pauses_pacing_until_it_reports_again() {
        let mut gate = gate();
        let t0 = Instant::now();
        gate.report(4);
        assert!(!gate.may_go(5, t0));
        assert!(!gate.may_go(5, t0 + Duration::from_millis(900)));
        assert!(gate.may_go(5, t0 + Duration::from_millis(1100)));
        assert!(gate.may_go(19, t0 + Duration::from_millis(1100)));
        gate.report(19);
        assert!(gate.may_go(19, t0 + Duration::from_secs(2)));
        assert!(!gate.may_go(20, t0 + Duration::from_secs(2)));
    }

    #[test]
    fn only_a_growing_reader_count_is_a_late_reader() {
        let mut late = LateReaders::default();
        assert!(!late.update(0));
        assert!(late.update(1));
        assert!(!late.update(1));
        // A reader leaving (a node dying) and its restart coming back: the restart is new.
        assert!(!late.update(0));
        assert!(late.update(1));
        assert!(late.update(3));
    }
}
