//! Lockstep pacing by the executor's answers.
//!
//! The executor answers every feedback frame it has seen with an empty chunk
//! ([`MotionChunk::answer`](bibo_msgs::MotionChunk::answer)) after any motion it generated
//! for it. Without waiting for that answer, lockstep would run a whole queued chunk in a
//! few milliseconds; a new command's motion, generated from the frame the executor last
//! saw, would then arrive tens of frames late and start away from the body (stale frames,
//! a jump of up to half a metre in the reference root).
//!
//! A simulator fed by hand (or by an executor that never answers) runs as before: pacing
//! starts with the first answer. An executor that goes silent for `timeout` (killed,
//! restarting) pauses pacing until its next answer, so lockstep never hangs on it.

use std::time::{Duration, Instant};

/// Whether the next frame may run, given the executor's answers so far.
#[derive(Debug, Clone)]
pub struct AnswerGate {
    timeout: Duration,
    answered: Option<u64>,
    waiting_since: Option<Instant>,
    paused: bool,
}

impl AnswerGate {
    /// A gate that stops waiting for an answer after `timeout`.
    pub fn new(timeout: Duration) -> AnswerGate {
        AnswerGate {
            timeout,
            answered: None,
            waiting_since: None,
            paused: false,
        }
    }

    /// Records that the executor has answered feedback frame `frame`.
    pub fn answer(&mut self, frame: u64) {
        self.answered = Some(self.answered.map_or(frame, |a| a.max(frame)));
        self.paused = false;
    }

    /// Whether frame `next` may be executed at `now`: its previous frame was answered, the
    /// executor does not answer, or it has been silent for longer than the timeout.
    pub fn may_step(&mut self, next: u64, now: Instant) -> bool {
        let Some(answered) = self.answered else {
            return true;
        };
        if self.paused || answered + 1 >= next {
            self.waiting_since = None;
            return true;
        }
        let since = *self.waiting_since.get_or_insert(now);
        if now.duration_since(since) < self.timeout {
            return false;
        }
        tracing::warn!(
            "no answer from the executor to frame {} within {:.1} s: stepping on unpaced until it answers",
            next - 1,
            self.timeout.as_secs_f64()
        );
        self.paused = true;
        self.waiting_since = None;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_answers_every_frame_may_run() {
        let mut gate = AnswerGate::new(Duration::from_secs(1));
        let now = Instant::now();
        assert!((1..100).all(|f| gate.may_step(f, now)));
    }

    #[test]
    fn once_answering_a_frame_waits_for_the_answer_to_its_previous_frame() {
        let mut gate = AnswerGate::new(Duration::from_secs(1));
        let now = Instant::now();
        gate.answer(4);
        assert!(gate.may_step(5, now));
        assert!(!gate.may_step(6, now));
        gate.answer(5);
        assert!(gate.may_step(6, now));
        // An answer to an older frame (a late duplicate) does not move the gate back.
        gate.answer(2);
        assert!(gate.may_step(6, now) && !gate.may_step(7, now));
    }

    #[test]
    fn a_silent_executor_pauses_pacing_until_it_answers_again() {
        let mut gate = AnswerGate::new(Duration::from_secs(1));
        let t0 = Instant::now();
        gate.answer(4);
        assert!(!gate.may_step(6, t0));
        assert!(!gate.may_step(6, t0 + Duration::from_millis(900)));
        assert!(gate.may_step(6, t0 + Duration::from_millis(1100)));
        assert!(gate.may_step(20, t0 + Duration::from_millis(1100)));
        gate.answer(20);
        assert!(gate.may_step(21, t0 + Duration::from_secs(2)));
        assert!(!gate.may_step(22, t0 + Duration::from_secs(2)));
    }
}
