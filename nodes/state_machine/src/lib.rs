//! BiBo's humanoid agent state machine (paper C.3).
//!
//! The planner's action commands arrive in anchor-object frames; every feedback frame
//! [`StateMachine::update`] converts them to the world, merges the concurrent ones, navigates
//! (A* path, turn in place or walk with a speed ramp) or interacts (approach, force
//! retargeting), checks completion and timeouts, and returns one [`ExecutorCommand`](bibo_msgs::ExecutorCommand)
//! and an [`AgentStatus`](bibo_msgs::AgentStatus).
//!
//! Ground truth: [`gt_planner::GtPlanner`] turns a task's mission into action commands and
//! [`mission::MissionRunner`] releases them step by step.
//!
//! Nodes: [`node::run_state_machine`], the navigator service [`service::run_navigator`] and
//! [`gt_node::run_gt_planner`].

#![warn(missing_docs)]

pub mod action;
pub mod completion;
pub mod feedback;
pub mod geometry;
pub mod grip;
pub mod gt_node;
pub mod gt_planner;
pub mod machine;
pub mod markers;
pub mod merge;
pub mod mission;
pub mod navigation;
pub mod params;
pub mod planner;
pub mod turn;

pub use feedback::{AgentFeedback, FeedbackError};
pub use machine::{AgentState, StateMachine, Update};
pub use params::StateMachineParams;
pub use planner::PathPlanner;
pub mod node;
pub mod node_params;
pub mod service;
