//! Navigator parameters, loadable from `config/navigator.yaml` (ROS 2 params format).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::NavError;

/// Tunable numbers of the mapping, A* and simplification steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NavigatorParams {
    /// Cells along each side of the square obstacle map (the paper uses 512).
    pub map_resolution: usize,
    /// Padding added around every object footprint, metres (paper: 0.1).
    pub object_padding: f32,
    /// Objects whose bottom is at least this high above the floor hang (wall paintings,
    /// wall shelves, ceiling lamps) and do not block walking, metres.
    pub hanging_min_bottom: f32,
    /// Repulsion ratio α of Algorithm 1: the step cost far from obstacles, in (0, 1].
    /// 1 disables the repulsion (plain shortest path).
    pub repulsion_ratio: f32,
    /// Repulsion distance β of Algorithm 1, metres: obstacles closer than this raise the cost.
    pub repulsion_distance: f32,
    /// Scale γ applied to the obstacle distance (metres) before comparing it with β.
    pub repulsion_scale: f32,
    /// Ramer–Douglas–Peucker tolerance for turning the dense cell path into waypoints, metres.
    pub simplify_tolerance: f32,
    /// A straight segment may skip intermediate waypoints when it keeps this distance from
    /// every obstacle, metres (paper: 0.5).
    pub shortcut_clearance: f32,
}

impl Default for NavigatorParams {
    fn default() -> Self {
        Self {
            map_resolution: 512,
            object_padding: 0.1,
            hanging_min_bottom: 1.0,
            repulsion_ratio: 0.2,
            repulsion_distance: 1.0,
            repulsion_scale: 1.0,
            simplify_tolerance: 0.05,
            shortcut_clearance: 0.5,
        }
    }
}

/// The ROS 2 params file layout: `navigator: ros__parameters: {...}`.
#[derive(Deserialize)]
struct RosParamsFile {
    navigator: RosParamsNode,
}

#[derive(Deserialize)]
struct RosParamsNode {
    #[serde(rename = "ros__parameters")]
    parameters: NavigatorParams,
}

impl NavigatorParams {
    /// Parses parameters from ROS 2 params YAML text (`navigator: ros__parameters: ...`).
    pub fn from_ros_params_str(text: &str) -> Result<Self, NavError> {
        let file: RosParamsFile =
            serde_yaml::from_str(text).map_err(|e| NavError::Params(e.to_string()))?;
        let params = file.navigator.parameters;
        params.validate()?;
        Ok(params)
    }

    /// Reads and validates a ROS 2 params file such as `config/navigator.yaml`.
    pub fn from_ros_params_file(path: &Path) -> Result<Self, NavError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| NavError::Params(format!("{}: {e}", path.display())))?;
        Self::from_ros_params_str(&text)
            .map_err(|e| NavError::Params(format!("{}: {e}", path.display())))
    }

    /// Checks that every parameter is in its meaningful range, naming the first that is not.
    pub fn validate(&self) -> Result<(), NavError> {
        let bad = |field: &str, why: &str| Err(NavError::Params(format!("{field} {why}")));
        if !(8..=4096).contains(&self.map_resolution) {
            return bad("map_resolution", "must be in 8..=4096");
        }
        if !(self.object_padding >= 0.0 && self.object_padding.is_finite()) {
            return bad("object_padding", "must be a finite number >= 0");
        }
        if !self.hanging_min_bottom.is_finite() {
            return bad("hanging_min_bottom", "must be finite");
        }
        if !(self.repulsion_ratio > 0.0 && self.repulsion_ratio <= 1.0) {
            return bad("repulsion_ratio", "must be in (0, 1]");
        }
        if !(self.repulsion_distance > 0.0 && self.repulsion_distance.is_finite()) {
            return bad("repulsion_distance", "must be a finite number > 0");
        }
        if !(self.repulsion_scale > 0.0 && self.repulsion_scale.is_finite()) {
            return bad("repulsion_scale", "must be a finite number > 0");
        }
        if !(self.simplify_tolerance >= 0.0 && self.simplify_tolerance.is_finite()) {
            return bad("simplify_tolerance", "must be a finite number >= 0");
        }
        if !(self.shortcut_clearance >= 0.0 && self.shortcut_clearance.is_finite()) {
            return bad("shortcut_clearance", "must be a finite number >= 0");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_config_file_parses_to_the_defaults() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/navigator.yaml");
        let params = NavigatorParams::from_ros_params_file(&path).unwrap();
        assert_eq!(params, NavigatorParams::default());
    }

    #[test]
    fn missing_fields_take_defaults_and_unknown_fields_are_rejected() {
        let p = NavigatorParams::from_ros_params_str(
            "navigator:\n  ros__parameters:\n    repulsion_ratio: 0.5\n",
        )
        .unwrap();
        assert_eq!(p.repulsion_ratio, 0.5);
        assert_eq!(p.map_resolution, 512);
        let err = NavigatorParams::from_ros_params_str(
            "navigator:\n  ros__parameters:\n    repulsion_ration: 0.5\n",
        )
        .unwrap_err();
        assert!(err.to_string().contains("repulsion_ration"), "{err}");
    }

    #[test]
    fn out_of_range_value_names_the_field() {
        let err = NavigatorParams::from_ros_params_str(
            "navigator:\n  ros__parameters:\n    repulsion_ratio: 0.0\n",
        )
        .unwrap_err();
        assert!(err.to_string().contains("repulsion_ratio"), "{err}");
    }
}
