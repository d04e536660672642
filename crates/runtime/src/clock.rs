//! The node's clock: wall time, or simulated time from `/clock` when `use_sim_time` is set.

use bibo_msgs::builtin_interfaces::Time;
use bibo_msgs::rosgraph_msgs::Clock as ClockMsg;
use ros2_client::Subscription;
use std::sync::Mutex;

/// Wall or simulated time.
pub enum Clock {
    /// System time.
    Wall,
    /// The newest `/clock` sample; zero until the first arrives, as in ROS 2.
    Sim(Box<Mutex<SimTime>>),
}

/// State of a simulated clock.
pub struct SimTime {
    sub: Subscription<ClockMsg>,
    latest: Time,
}

impl Clock {
    /// A simulated clock reading `/clock` from this subscription.
    pub fn sim(sub: Subscription<ClockMsg>) -> Clock {
        Clock::Sim(Box::new(Mutex::new(SimTime {
            sub,
            latest: Time::default(),
        })))
    }

    /// The current time.
    pub fn now(&self) -> Time {
        match self {
            Clock::Wall => {
                let d = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .unwrap_or_default();
                Time::from_nanos(d.as_nanos() as i64)
            }
            Clock::Sim(state) => {
                let mut s = state.lock().unwrap_or_else(|p| p.into_inner());
                while let Ok(Some((msg, _))) = s.sub.take() {
                    s.latest = msg.clock;
                }
                s.latest.clone()
            }
        }
    }

    /// Whether this clock follows `/clock`.
    pub fn is_sim(&self) -> bool {
        matches!(self, Clock::Sim(_))
    }
}
