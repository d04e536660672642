//! The paper's Table 1 layout: success rate of single tasks per interaction type (Reach,
//! Watch, Sit, Sleep, Touch, Lift) and of composite tasks per difficulty (Simple, Medium,
//! Hard), plus the failure reasons, success by room size and the pooled force figures.

use crate::forces::{Figure, ForceFigures};
use crate::physics::{frame_weighted, Plausibility};
use crate::results::{EpisodeResult, Failure};
use bibo_tasks::{InteractionType, TaskKind};
use std::collections::BTreeMap;

/// A column of Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Column {
    /// Single tasks of one interaction type.
    Single(InteractionType),
    /// Composite tasks of one difficulty.
    Composite(TaskKind),
}

/// Table 1's columns, in the paper's order.
pub const TABLE_COLUMNS: [Column; 9] = [
    Column::Single(InteractionType::Reach),
    Column::Single(InteractionType::Watch),
    Column::Single(InteractionType::Sit),
    Column::Single(InteractionType::Sleep),
    Column::Single(InteractionType::Touch),
    Column::Single(InteractionType::Lift),
    Column::Composite(TaskKind::Simple),
    Column::Composite(TaskKind::Medium),
    Column::Composite(TaskKind::Hard),
];

impl Column {
    /// The column's heading.
    pub fn heading(self) -> &'static str {
        match self {
            Column::Single(InteractionType::Reach) => "Reach",
            Column::Single(InteractionType::Watch) => "Watch",
            Column::Single(InteractionType::Sit) => "Sit",
            Column::Single(InteractionType::Sleep) => "Sleep",
            Column::Single(InteractionType::Touch) => "Touch",
            Column::Single(InteractionType::Lift) => "Lift",
            Column::Composite(TaskKind::Simple) => "Simple",
            Column::Composite(TaskKind::Medium) => "Medium",
            Column::Composite(TaskKind::Hard) => "Hard",
            Column::Composite(TaskKind::Single) => "Single",
        }
    }

    /// The column an episode counts in.
    pub fn of(r: &EpisodeResult) -> Option<Column> {
        match r.kind {
            TaskKind::Single => r.interaction.map(Column::Single),
            kind => Some(Column::Composite(kind)),
        }
    }
}

/// Successes out of episodes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Rate {
    /// Successful episodes.
    pub successes: usize,
    /// Episodes.
    pub episodes: usize,
}

impl Rate {
    /// Counts one episode.
    fn add(&mut self, success: bool) {
        self.episodes += 1;
        self.successes += usize::from(success);
    }

    /// Success in percent; `None` without episodes.
    pub fn percent(self) -> Option<f64> {
        (self.episodes > 0).then(|| 100.0 * self.successes as f64 / self.episodes as f64)
    }
}

/// Room-size bins of the by-size breakdown, upper bounds in m² (the last is open); the
/// benchmark set's rooms span 13–99 m².
pub const ROOM_SIZE_BINS: [f32; 3] = [30.0, 50.0, 70.0];

/// The label of the room-size bin holding `area`.
pub fn room_size_bin(area: f32) -> String {
    let mut lower = 0.0;
    for upper in ROOM_SIZE_BINS {
        if area < upper {
            return format!("{lower:.0}-{upper:.0} m2");
        }
        lower = upper;
    }
    format!(">={lower:.0} m2")
}

/// All of the aggregation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Per Table 1 column.
    pub columns: BTreeMap<Column, Rate>,
    /// All single tasks, all composite tasks.
    pub single: Rate,
    /// All composite tasks.
    pub composite: Rate,
    /// Failed episodes per reason.
    pub failures: BTreeMap<Failure, usize>,
    /// Per room-size bin, in bin order.
    pub by_room_size: Vec<(String, Rate)>,
    /// Mean frames of successful episodes.
    pub mean_success_frames: Option<f64>,
    /// Frame-weighted means of the executed motion's PhysDiff metrics, over the episodes that
    /// have them.
    pub plausibility: Option<Plausibility>,
    /// Mean transition discontinuity over the episodes that have it, m/s².
    pub discontinuity_mps2: Option<f32>,
    /// The force figures pooled over the episodes that have them.
    pub forces: Option<ForceSummary>,
    /// The same per Table 1 column (Reach left out: it is not a task of its own).
    pub forces_by_column: BTreeMap<Column, ForceSummary>,
}

/// The force figures of many episodes, body weights.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ForceSummary {
    /// Episodes with force figures.
    pub episodes: usize,
    /// Frame-weighted pools of each figure ([`Figure::pooled`]).
    pub assist: Option<Figure>,
    /// The vertical assist.
    pub assist_up: Option<Figure>,
    /// The assist while walking.
    pub walking_assist: Option<Figure>,
    /// The furniture's support while resting on it.
    pub resting_support: Option<Figure>,
    /// Episodes that walked, and those whose mean walking assist met the target.
    pub walking_ok: Rate,
    /// Episodes that rested on furniture, and those whose mean support met the target.
    pub support_ok: Rate,
}

impl ForceSummary {
    fn of(figures: &[ForceFigures]) -> Option<ForceSummary> {
        if figures.is_empty() {
            return None;
        }
        let mut s = ForceSummary {
            episodes: figures.len(),
            assist: Figure::pooled(figures.iter().map(|f| &f.assist)),
            assist_up: Figure::pooled(figures.iter().map(|f| &f.assist_up)),
            walking_assist: Figure::pooled(figures.iter().map(|f| &f.walking_assist)),
            resting_support: Figure::pooled(figures.iter().map(|f| &f.resting_support)),
            ..ForceSummary::default()
        };
        for f in figures {
            if let Some(ok) = f.walking_ok() {
                s.walking_ok.add(ok);
            }
            if let Some(ok) = f.support_ok() {
                s.support_ok.add(ok);
            }
        }
        Some(s)
    }
}

impl Table {
    /// Aggregates the results.
    pub fn from_results<'r>(results: impl IntoIterator<Item = &'r EpisodeResult>) -> Table {
        let mut t = Table::default();
        let mut by_size: BTreeMap<usize, (String, Rate)> = BTreeMap::new();
        let (mut frames, mut succeeded) = (0u64, 0u64);
        let mut measured = Vec::new();
        let mut jumps = Vec::new();
        let mut forces = Vec::new();
        let mut column_forces: BTreeMap<Column, Vec<ForceFigures>> = BTreeMap::new();
        for r in results {
            measured.extend(r.plausibility);
            forces.extend(r.forces);
            if let (Some(c), Some(f)) = (Column::of(r), r.forces) {
                column_forces.entry(c).or_default().push(f);
            }
            jumps.extend(r.discontinuity_mps2);
            if let Some(c) = Column::of(r) {
                t.columns.entry(c).or_default().add(r.success);
            }
            // Reach is implied by every single task done at its object: each one judged for
            // it counts there. A watch is done from 1-2.5 m, outside reach's 0.5 m.
            if let (TaskKind::Single, Some(reached)) = (r.kind, r.reached) {
                if !matches!(
                    r.interaction,
                    Some(InteractionType::Reach | InteractionType::Watch)
                ) {
                    t.columns
                        .entry(Column::Single(InteractionType::Reach))
                        .or_default()
                        .add(reached);
                }
            }
            if r.kind == TaskKind::Single {
                t.single.add(r.success);
            } else {
                t.composite.add(r.success);
            }
            if let Some(f) = r.failure {
                *t.failures.entry(f).or_default() += 1;
            } else {
                frames += u64::from(r.frames);
                succeeded += 1;
            }
            let bin = ROOM_SIZE_BINS
                .iter()
                .take_while(|&&u| r.floor_area >= u)
                .count();
            by_size
                .entry(bin)
                .or_insert_with(|| (room_size_bin(r.floor_area), Rate::default()))
                .1
                .add(r.success);
        }
        t.by_room_size = by_size.into_values().collect();
        t.plausibility = frame_weighted(&measured);
        t.forces = ForceSummary::of(&forces);
        t.forces_by_column = column_forces
            .into_iter()
            .filter_map(|(c, f)| Some((c, ForceSummary::of(&f)?)))
            .collect();
        t.discontinuity_mps2 =
            (!jumps.is_empty()).then(|| jumps.iter().sum::<f32>() / jumps.len() as f32);
        t.mean_success_frames = (succeeded > 0).then(|| frames as f64 / succeeded as f64);
        t
    }

    /// The rate of one column (zero episodes when none ran).
    pub fn rate(&self, c: Column) -> Rate {
        self.columns.get(&c).copied().unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::{classify_run, tests::spec};

    fn result(
        kind: TaskKind,
        t: Option<InteractionType>,
        success: bool,
        area: f32,
    ) -> EpisodeResult {
        let mut r = classify_run(&spec("x", kind, t), None, "");
        r.success = success;
        r.failure = (!success).then_some(Failure::TimedOut);
        r.floor_area = area;
        r.frames = 100;
        r
    }

    #[test]
    fn rates_land_in_the_table_1_columns() {
        use InteractionType::*;
        let rs = vec![
            result(TaskKind::Single, Some(Sit), true, 22.0),
            result(TaskKind::Single, Some(Sit), false, 22.0),
            result(TaskKind::Single, Some(Touch), true, 55.0),
            result(TaskKind::Simple, None, true, 55.0),
            result(TaskKind::Hard, None, false, 80.0),
        ];
        let t = Table::from_results(&rs);
        assert_eq!(
            t.rate(Column::Single(Sit)),
            Rate {
                successes: 1,
                episodes: 2
            }
        );
        assert_eq!(t.rate(Column::Single(Sit)).percent(), Some(50.0));
        assert_eq!(t.rate(Column::Single(Touch)).percent(), Some(100.0));
        assert_eq!(t.rate(Column::Single(Lift)).percent(), None);
        assert_eq!(
            t.rate(Column::Composite(TaskKind::Hard)).percent(),
            Some(0.0)
        );
        assert_eq!(
            t.single,
            Rate {
                successes: 2,
                episodes: 3
            }
        );
        assert_eq!(
            t.composite,
            Rate {
                successes: 1,
                episodes: 2
            }
        );
        assert_eq!(t.failures.get(&Failure::TimedOut), Some(&2));
        let bins: Vec<&str> = t.by_room_size.iter().map(|(b, _)| b.as_str()).collect();
        assert_eq!(bins, ["0-30 m2", "50-70 m2", ">=70 m2"]);
        assert_eq!(
            t.by_room_size[1].1,
            Rate {
                successes: 2,
                episodes: 2
            }
        );
        assert_eq!(t.mean_success_frames, Some(100.0));
        assert_eq!(t.plausibility, None);
    }

    #[test]
    fn every_single_task_judged_for_reaching_counts_in_the_reach_column() {
        let mut sit = result(TaskKind::Single, Some(InteractionType::Sit), false, 20.0);
        sit.reached = Some(true);
        // A watch never comes within reach's 0.5 m: it is not counted.
        let mut watch = result(TaskKind::Single, Some(InteractionType::Watch), true, 20.0);
        watch.reached = Some(false);
        let mut touch = result(TaskKind::Single, Some(InteractionType::Touch), false, 20.0);
        touch.reached = Some(false);
        let mut composite = result(TaskKind::Simple, None, false, 20.0);
        composite.reached = Some(true);
        let reach = result(TaskKind::Single, Some(InteractionType::Reach), true, 20.0);
        let t = Table::from_results([&sit, &watch, &touch, &composite, &reach]);
        let r = t.rate(Column::Single(InteractionType::Reach));
        assert_eq!(
            r,
            Rate {
                successes: 2,
                episodes: 3
            }
        );
        assert_eq!(
            t.rate(Column::Single(InteractionType::Sit)).percent(),
            Some(0.0)
        );
    }

    #[test]
    fn plausibility_is_weighted_by_frames() {
        let m = |penetration_m, frames| Plausibility {
            penetration_m,
            floating_m: 0.0,
            skate_m: 0.0,
            skate_ratio: 0.0,
            frames,
        };
        let mut a = result(TaskKind::Single, Some(InteractionType::Sit), true, 20.0);
        a.plausibility = Some(m(0.1, 30));
        let mut b = a.clone();
        b.plausibility = Some(m(0.5, 10));
        let t = Table::from_results([&a, &b]).plausibility.unwrap();
        assert!((t.penetration_m - 0.2).abs() < 1e-6, "{t:?}");
        assert_eq!(t.frames, 40);
    }
}
