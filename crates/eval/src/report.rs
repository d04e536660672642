//! The Markdown report: Table 1 layout in percent, failure reasons, success by room size,
//! the plots, and where the numbers come from.

use crate::forces::{self, Figure};
use crate::table::{Column, ForceSummary, Rate, Table, TABLE_COLUMNS};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// What the report says about the evaluation besides its numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportMeta {
    /// The planner (`gt`, `offline`, `vlm`).
    pub planner: String,
    /// Ablations in force (empty: the full system).
    pub ablations: Vec<String>,
    /// Episodes in the evaluation (finished or not).
    pub planned_episodes: usize,
    /// Episodes finished.
    pub finished_episodes: usize,
    /// The plot files, relative to the report.
    pub plots: Vec<String>,
}

fn cell(r: Rate) -> String {
    match r.percent() {
        Some(p) => format!("{p:.1} ({}/{})", r.successes, r.episodes),
        None => "–".to_string(),
    }
}

/// The report's Markdown.
pub fn markdown(table: &Table, meta: &ReportMeta) -> String {
    let mut md = String::new();
    let system = if meta.ablations.is_empty() {
        "full system".to_string()
    } else {
        meta.ablations.join(", ")
    };
    let _ = writeln!(
        md,
        "# bibo evaluation: planner `{}`, {system}\n",
        meta.planner
    );
    let _ = writeln!(
        md,
        "{} of {} episodes finished; every number below is counted from `results.jsonl`.\n",
        meta.finished_episodes, meta.planned_episodes
    );
    let _ = writeln!(md, "## Success rate (%), Table 1 layout\n");
    let headings: Vec<&str> = TABLE_COLUMNS.iter().map(|c| c.heading()).collect();
    let _ = writeln!(md, "| Planner | {} |", headings.join(" | "));
    let _ = writeln!(md, "|---|{}", "---|".repeat(TABLE_COLUMNS.len()));
    let cells: Vec<String> = TABLE_COLUMNS.iter().map(|&c| cell(table.rate(c))).collect();
    let _ = writeln!(md, "| {} | {} |\n", meta.planner, cells.join(" | "));
    let _ = writeln!(
        md,
        "Cells: success % (successes/episodes); – where no episode of that kind ran. \
         Reach counts the single tasks done at their object (all but watch) that reached it. \
         Single tasks: {}; composite tasks: {}.\n",
        cell(table.single),
        cell(table.composite)
    );
    if let Some(f) = table.mean_success_frames {
        let _ = writeln!(md, "Mean frames of a successful episode: {f:.0}.\n");
    }
    let _ = writeln!(md, "## Failure reasons\n");
    let _ = writeln!(md, "| Reason | Episodes |\n|---|---|");
    for (f, n) in &table.failures {
        let _ = writeln!(md, "| {} | {n} |", f.name());
    }
    let _ = writeln!(md, "\n## Success by room size\n");
    let _ = writeln!(md, "| Floor area | Success |\n|---|---|");
    for (bin, r) in &table.by_room_size {
        let _ = writeln!(md, "| {bin} | {} |", cell(*r));
    }
    if let Some(p) = &table.plausibility {
        let _ = writeln!(md, "\n## Executed motion, PhysDiff plausibility\n");
        let _ = writeln!(
            md,
            "| Penetration (m) | Floating (m) | Foot skate (m) | Skating pairs | Frames |\n|---|---|---|---|---|"
        );
        let _ = writeln!(
            md,
            "| {:.4} | {:.4} | {:.4} | {:.1}% | {} |",
            p.penetration_m,
            p.floating_m,
            p.skate_m,
            100.0 * p.skate_ratio,
            p.frames
        );
    }
    if let Some(f) = &table.forces {
        write_forces(&mut md, f, &table.forces_by_column);
    }
    if let Some(a) = table.discontinuity_mps2 {
        let _ = writeln!(
            md,
            "\nTransition discontinuity of generated motion (mean joint acceleration at chunk \
             starts): {a:.2} m/s²."
        );
    }
    if !meta.plots.is_empty() {
        let _ = writeln!(md, "\n## Plots\n");
        for p in &meta.plots {
            let _ = writeln!(md, "![{p}]({p})");
        }
    }
    let _ = writeln!(
        md,
        "\nThese numbers come from this project's scenes, nodes and executor; they are not \
         comparable to the paper's."
    );
    md
}

fn figure_cells(f: Option<Figure>) -> String {
    match f {
        Some(f) => format!("{:.2} | {:.2} | {}", f.mean, f.peak, f.frames),
        None => "– | – | 0".to_string(),
    }
}

/// The force section: what the root assist carries and what furniture carries, against
/// issue #26's targets.
fn write_forces(md: &mut String, f: &ForceSummary, by_column: &BTreeMap<Column, ForceSummary>) {
    let _ = writeln!(md, "\n## Forces, body weights\n");
    let _ = writeln!(
        md,
        "Over the {} episodes with `/sim/root_assist` figures, frames from the instruction on. \
         The root assist is an external spring on the pelvis; resting frames are those with \
         the pelvis on a scene object, walking frames those with the pelvis moving at least \
         {} m/s and not resting.\n",
        f.episodes,
        forces::WALKING_SPEED
    );
    let _ = writeln!(md, "| Figure | Mean | Peak | Frames |\n|---|---|---|---|");
    for (name, fig) in [
        ("root assist, magnitude", f.assist),
        ("root assist, upward (− presses down)", f.assist_up),
        ("root assist while walking", f.walking_assist),
        ("furniture support while resting", f.resting_support),
    ] {
        let _ = writeln!(md, "| {name} | {} |", figure_cells(fig));
    }
    let range = forces::SUPPORT_RANGE;
    let _ = writeln!(
        md,
        "\nEpisodes meeting the targets: mean walking assist at most {}: {}; mean resting \
         support within {}–{}: {}.",
        forces::WALKING_ASSIST_LIMIT,
        cell(f.walking_ok),
        range.start(),
        range.end(),
        cell(f.support_ok)
    );
    let _ = writeln!(
        md,
        "\nBy task type, frame-weighted means (frames):\n\n| Tasks | Episodes | Root assist | \
         Root assist while walking | Furniture support while resting |\n|---|---|---|---|---|"
    );
    let mean = |f: Option<Figure>| match f {
        Some(f) => format!("{:.2} ({})", f.mean, f.frames),
        None => "–".to_string(),
    };
    for (c, s) in by_column {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            c.heading(),
            s.episodes,
            mean(s.assist),
            mean(s.walking_assist),
            mean(s.resting_support)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::{classify_run, tests::spec, Failure};
    use bibo_tasks::{InteractionType, TaskKind};

    #[test]
    fn the_report_shows_the_table_row_and_every_failure_reason() {
        let mut ok = classify_run(
            &spec("sit-1", TaskKind::Single, Some(InteractionType::Sit)),
            None,
            "",
        );
        ok.success = true;
        ok.failure = None;
        ok.plausibility = Some(crate::Plausibility {
            penetration_m: 0.012,
            floating_m: 0.0,
            skate_m: 0.03,
            skate_ratio: 0.25,
            frames: 40,
        });
        ok.discontinuity_mps2 = Some(3.5);
        let fig = |frames, mean, peak| crate::forces::Figure { frames, mean, peak };
        ok.forces = Some(crate::ForceFigures {
            assist: fig(200, 0.25, 1.5),
            assist_up: fig(200, 0.125, 0.75),
            walking_assist: fig(80, 0.5, 1.5),
            resting_support: fig(60, 1.0, 1.25),
        });
        let bad = classify_run(&spec("c-1", TaskKind::Medium, None), None, "exit 1");
        let t = Table::from_results([&ok, &bad]);
        let meta = ReportMeta {
            planner: "gt".into(),
            ablations: vec!["no IK".into()],
            planned_episodes: 3,
            finished_episodes: 2,
            plots: vec!["success_by_type.png".into()],
        };
        let md = markdown(&t, &meta);
        assert!(
            md.contains(
                "| Planner | Reach | Watch | Sit | Sleep | Touch | Lift | Simple | Medium | Hard |"
            ),
            "{md}"
        );
        assert!(
            md.contains("| gt | – | – | 100.0 (1/1) | – | – | – | – | 0.0 (0/1) | – |"),
            "{md}"
        );
        assert!(
            md.contains(&format!("| {} | 1 |", Failure::RunError.name())),
            "{md}"
        );
        assert!(md.contains("2 of 3 episodes"), "{md}");
        assert!(md.contains("no IK"));
        assert!(
            md.contains("| 0.0120 | 0.0000 | 0.0300 | 25.0% | 40 |"),
            "{md}"
        );
        assert!(md.contains("![success_by_type.png](success_by_type.png)"));
        assert!(md.contains("Over the 1 episodes"), "{md}");
        assert!(
            md.contains("| root assist while walking | 0.50 | 1.50 | 80 |"),
            "{md}"
        );
        assert!(
            md.contains("| furniture support while resting | 1.00 | 1.25 | 60 |"),
            "{md}"
        );
        assert!(md.contains("at most 0.3: 0.0 (0/1)"), "{md}");
        assert!(md.contains("within 0.6–1.3: 100.0 (1/1)"), "{md}");
        assert!(
            md.contains("| Sit | 1 | 0.25 (200) | 0.50 (80) | 1.00 (60) |"),
            "{md}"
        );
    }
}
