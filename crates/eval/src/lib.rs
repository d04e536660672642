//! The evaluation suite of section 4: which episodes a scene set holds ([`episodes`]), what
//! each one ended as and where that is kept ([`results`]), the paper's Table 1 aggregation
//! ([`table`]), the Markdown report and PNG plots ([`report`], [`plots`]), the PhysDiff
//! plausibility metrics of executed motion ([`physics`]), the root assist's and the furniture's
//! forces in body weights ([`forces`]) and the transition discontinuity of
//! generated motion ([`transition`]), and Table 3's text–motion metrics on evaluator
//! embeddings ([`motion_quality`]) from the project's text–motion evaluator ([`text_motion`]). No DDS here: `bibo eval` runs the
//! episodes as `bibo run` processes and feeds their summaries in.

pub mod episodes;
pub mod forces;
pub mod motion_quality;
pub mod physics;
pub mod plots;
pub mod report;
pub mod results;
pub mod table;
pub mod text_motion;
pub mod transition;

pub use episodes::{episode_list, EpisodeSpec, Shard};
pub use forces::{ForceFigures, ForceLedger};
pub use physics::{plausibility, Plausibility, PlausibilityThresholds};
pub use results::{classify_run, EpisodeResult, Failure, ResultStore};
pub use table::{Table, TABLE_COLUMNS};
