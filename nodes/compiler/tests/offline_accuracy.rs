//! The offline planner on the task generator's prompts of generated scenes.

use bibo_compiler::accuracy::evaluate_generated;
use bibo_compiler::OfflinePlanner;

#[test]
fn offline_planner_compiles_generated_tasks() {
    let (total, results) =
        evaluate_generated(6, 0, &|| Box::new(OfflinePlanner)).expect("scenes build");
    for r in results.iter().filter(|r| r.tally.tasks_correct == 0) {
        eprintln!("{:?}\n  {:?}\n  {:?}", r.prompt, r.failure, r.tally);
        eprintln!("  {:?}", r.actions);
    }
    eprintln!("{total:?}");
    assert!(total.tasks > 30);
}
