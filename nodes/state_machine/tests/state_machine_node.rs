//! The `state_machine` node over real DDS (loopback, domain 102): an action command and a
//! feedback stream in, executor commands and agent statuses out.

mod common;

use std::time::{Duration, Instant};

use bibo_msgs::{topics, ActionCommand, ActionStatus, AgentStatus, ExecutorCommand, SimFeedback};
use common::{standing, NodeInRoom};

#[test]
fn node_answers_feedback_with_commands_and_status() {
    let room = NodeInRoom::start("state_machine_node", 102);
    let mut me = room.script();
    let commands = me
        .publisher::<ActionCommand>(&topics::ACTION_COMMAND)
        .unwrap();
    let feedback = me.publisher::<SimFeedback>(&topics::FEEDBACK).unwrap();
    let executor = me
        .subscription::<ExecutorCommand>(&topics::EXECUTOR_COMMAND)
        .unwrap();
    let status = me
        .subscription::<AgentStatus>(&topics::AGENT_STATUS)
        .unwrap();

    let go = room.go();
    let start = Instant::now();
    let (mut got_command, mut got_status) = (None, None);
    let mut f = 0;
    // Resend until answered: messages sent before discovery matched are lost.
    while (got_command.is_none() || got_status.is_none())
        && start.elapsed() < Duration::from_secs(30)
    {
        commands.publish(go.clone()).unwrap();
        feedback.publish(standing(f, room.here)).unwrap();
        f += 1;
        std::thread::sleep(Duration::from_millis(100));
        while let Some((c, _)) = executor.take().unwrap() {
            if c.caption != "A person is standing still." {
                got_command = Some(c);
            }
        }
        while let Some((s, _)) = status.take().unwrap() {
            if s.actions.iter().any(|a| a.id == "go") {
                got_status = Some(s);
            }
        }
    }
    let c = got_command.expect("an executor command for the action");
    assert!(
        c.caption.starts_with("A person is"),
        "navigating first: {}",
        c.caption
    );
    assert!(c.has_speed);
    let s = got_status.expect("an agent status naming the action");
    let a = s.actions.iter().find(|a| a.id == "go").unwrap();
    assert!(
        matches!(a.status, ActionStatus::PENDING | ActionStatus::EXECUTING),
        "{a:?}"
    );
    assert_eq!(s.state, AgentStatus::STATE_NAVIGATING);

    room.stop();
}
