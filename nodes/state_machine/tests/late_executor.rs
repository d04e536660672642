//! The `state_machine` node over real DDS (loopback, domain 103), holding a lockstep frame:
//! an executor whose `/executor_command` reader matches after the command for that frame
//! went out still gets it.

mod common;

use std::time::{Duration, Instant};

use bibo_msgs::{topics, ActionCommand, AgentStatus, ExecutorCommand, SimFeedback};
use common::{standing, NodeInRoom};

/// Polls `take` until it gives a message that `want` accepts, for at most `limit`.
fn wait_for<T>(
    limit: Duration,
    mut take: impl FnMut() -> Option<T>,
    want: impl Fn(&T) -> bool,
) -> Option<T> {
    let start = Instant::now();
    while start.elapsed() < limit {
        while let Some(m) = take() {
            if want(&m) {
                return Some(m);
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    None
}

/// Regression: in lockstep an executor that started after the state machine got its first
/// action missed the command for frame 0 (volatile QoS replays nothing), so no motion came,
/// the simulator held frame 0, and the episode stalled until `bibo eval`'s 60 s watchdog
/// (bedroom_0038/touch-11 of the offline benchmark).
#[test]
fn regression_an_executor_matching_after_the_first_command_waited_for_it_forever() {
    let room = NodeInRoom::start("late_executor", 103);
    let mut me = room.script();
    let commands = me
        .publisher::<ActionCommand>(&topics::ACTION_COMMAND)
        .unwrap();
    let feedback = me.publisher::<SimFeedback>(&topics::FEEDBACK).unwrap();
    let status = me
        .subscription::<AgentStatus>(&topics::AGENT_STATUS)
        .unwrap();
    let start = Instant::now();
    while commands.get_subscription_count(me.ros_node_ref()) == 0
        || feedback.get_subscription_count(me.ros_node_ref()) == 0
    {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no state machine"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // Samples sent right after a match can lag (FINDINGS); each is sent once here.
    std::thread::sleep(Duration::from_millis(500));

    // Frame 0 of a lockstep simulator, held until the action comes; no frame follows it.
    feedback.publish(standing(0, room.here)).unwrap();
    std::thread::sleep(Duration::from_millis(500));
    commands.publish(room.go()).unwrap();
    // The status goes out with the command for frame 0, which nobody was reading yet.
    let acting = wait_for(
        Duration::from_secs(20),
        || status.take().unwrap().map(|(s, _)| s),
        |s| s.actions.iter().any(|a| a.id == "go"),
    );
    assert!(acting.is_some(), "no agent status naming the action");

    let executor = me
        .subscription::<ExecutorCommand>(&topics::EXECUTOR_COMMAND)
        .unwrap();
    let late = wait_for(
        Duration::from_secs(20),
        || executor.take().unwrap().map(|(c, _)| c),
        |_| true,
    );
    let c = late.expect("the command for the held frame, sent again to the late executor");
    assert!(
        c.caption.starts_with("A person is") && c.has_speed,
        "navigating to the action first: {c:?}"
    );

    room.stop();
}
