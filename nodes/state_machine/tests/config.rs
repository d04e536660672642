//! `config/state_machine.yaml` is the single home of the thresholds: it must parse, pass
//! validation and hold the paper's numbers.

use bibo_state_machine::node::StateMachineNodeParams;
use bibo_state_machine::StateMachineParams;

fn node_section(text: &str) -> serde_yaml::Value {
    let file: serde_yaml::Value = serde_yaml::from_str(text).unwrap();
    file["state_machine"]["ros__parameters"].clone()
}

#[test]
fn config_file_parses_to_the_paper_defaults() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/state_machine.yaml"
    ))
    .unwrap();
    let params: StateMachineNodeParams = serde_yaml::from_value(node_section(&text)).unwrap();
    params.machine.validate().unwrap();
    assert_eq!(params.machine, StateMachineParams::default());
}

#[test]
fn misspelt_parameter_is_rejected_by_name() {
    let err =
        serde_yaml::from_str::<StateMachineNodeParams>("interaction_distanse: 0.5\n").unwrap_err();
    assert!(err.to_string().contains("interaction_distanse"), "{err}");
}

#[test]
fn out_of_range_parameter_is_named() {
    let p = StateMachineParams {
        stop_distance: 1.5,
        ..Default::default()
    };
    assert_eq!(p.validate().unwrap_err().field, "stop_distance");
    let p = StateMachineParams {
        turn_in_place_deg: f32::NAN,
        ..Default::default()
    };
    assert_eq!(p.validate().unwrap_err().field, "turn_in_place_deg");
}

#[test]
fn gt_planner_config_parses() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/gt_planner.yaml"
    ))
    .unwrap();
    let file: serde_yaml::Value = serde_yaml::from_str(&text).unwrap();
    let params: bibo_state_machine::gt_node::GtNodeParams =
        serde_yaml::from_value(file["gt_planner"]["ros__parameters"].clone()).unwrap();
    assert_eq!(
        params.navigator_params.to_str(),
        Some("config/navigator.yaml")
    );
}
