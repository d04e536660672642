//! rosbag2 directories: `metadata.yaml` plus one MCAP file with CDR messages and `ros2msg`
//! schemas, in the layout rosbag2 and the Python `rosbags` library read.

pub mod forces;
pub mod metadata;
pub mod play;
pub mod reader;
pub mod record;
pub mod writer;

pub use reader::{BagError, BagReader, RecordedMessage};
pub use writer::BagWriter;
