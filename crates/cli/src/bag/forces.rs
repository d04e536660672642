//! `bibo bag forces`: the root assist's and the furniture's force figures of a recorded run,
//! from its `/feedback` and `/sim/root_assist` ([`bibo_eval::forces`]), over every frame.

use super::BagReader;
use crate::run::evaluate::{assist_sample, frame_state};
use anyhow::Context as _;
use bibo_eval::forces::{ForceFigures, ForceLedger};
use bibo_msgs::topics::{FEEDBACK, ROOT_ASSIST};
use bibo_msgs::{RootAssist, SimFeedback};
use std::path::Path;

/// The figures of the bag at `dir`; `None` when no frame came with its assist sample (a bag
/// recorded before `/sim/root_assist` existed).
pub fn bag_forces(dir: &Path) -> anyhow::Result<Option<ForceFigures>> {
    let mut ledger = ForceLedger::new();
    for m in BagReader::open(dir)?.messages()? {
        let at = || format!("{}: {} at {} ns", dir.display(), m.topic, m.log_time);
        if m.topic == ROOT_ASSIST.name {
            let a: RootAssist = bibo_msgs::cdr::decode(&m.data)
                .with_context(|| format!("{}: malformed CDR", at()))?;
            ledger.on_assist(assist_sample(&a));
        } else if m.topic == FEEDBACK.name {
            let fb: SimFeedback = bibo_msgs::cdr::decode(&m.data)
                .with_context(|| format!("{}: malformed CDR", at()))?;
            let state = frame_state(&fb).map_err(|e| anyhow::anyhow!("{}: {e}", at()))?;
            ledger.on_frame(&state);
        }
    }
    Ok(ledger.figures())
}
