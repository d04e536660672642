//! The offline planner on the task generator's prompts of generated scenes, scored against
//! the generator's missions (the figures of `bibo compiler accuracy`).

use bibo_compiler::accuracy::evaluate_generated;
use bibo_compiler::OfflinePlanner;
use bibo_tasks::TaskKind;

#[test]
fn every_single_interaction_task_of_generated_rooms_is_compiled_right() {
    let (total, results) =
        evaluate_generated(6, 0, &|| Box::new(OfflinePlanner)).expect("scenes build");
    assert!(total.tasks > 30, "{total:?}");
    let wrong: Vec<_> = results
        .iter()
        .filter(|r| r.kind == TaskKind::Single && r.tally.tasks_correct == 0)
        .collect();
    assert!(wrong.is_empty(), "{wrong:#?}");
    // Composite tasks: every object is the one asked for where the plan ran through.
    for r in results.iter().filter(|r| r.failure.is_none()) {
        assert_eq!(r.tally.objects, r.tally.interactions, "{r:#?}");
        assert_eq!(r.tally.attributes, r.tally.interactions, "{r:#?}");
    }
}
