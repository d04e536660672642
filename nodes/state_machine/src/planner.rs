//! Path planning as the state machine uses it: the navigator library, or anything else that
//! answers the same question (a service client, a scripted planner in tests).

use bibo_navigator::Navigator;

/// Plans a floor path from `start` to `goal`.
pub trait PathPlanner {
    /// Waypoints from start to goal (world metres), or why there is no path.
    fn plan(
        &self,
        start: [f32; 2],
        goal: [f32; 2],
        stand_direction: Option<[f32; 2]>,
    ) -> Result<Vec<[f32; 2]>, String>;
}

impl PathPlanner for Navigator {
    fn plan(
        &self,
        start: [f32; 2],
        goal: [f32; 2],
        stand_direction: Option<[f32; 2]>,
    ) -> Result<Vec<[f32; 2]>, String> {
        Navigator::plan(self, start, goal, stand_direction)
            .map(|p| p.waypoints)
            .map_err(|e| e.to_string())
    }
}
