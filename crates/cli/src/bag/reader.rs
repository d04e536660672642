//! Reads a rosbag2 directory written by bibo, rosbag2 or rosbags (uncompressed MCAP).

use super::metadata::{BagInfo, MetadataFile};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why a bag could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// A file could not be read or written.
    #[error("{0}: {1}")]
    Io(PathBuf, String),
    /// The directory or its metadata is not a usable rosbag2 bag.
    #[error("{0}: {1}")]
    Invalid(PathBuf, String),
    /// The MCAP file is truncated, foreign or malformed.
    #[error("{0}: not a readable MCAP file: {1}")]
    Mcap(PathBuf, String),
    /// A topic's type is not one bibo knows.
    #[error("topic {0}: unknown message type '{1}'")]
    UnknownType(String, String),
}

/// One message read back from a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedMessage {
    /// Topic name.
    pub topic: String,
    /// Message type, `pkg/msg/Type`.
    pub type_name: String,
    /// Recording time stamp, nanoseconds.
    pub log_time: u64,
    /// CDR bytes with the encapsulation header.
    pub data: Vec<u8>,
}

/// An opened bag: its metadata and its messages in time order.
pub struct BagReader {
    dir: PathBuf,
    info: BagInfo,
}

impl BagReader {
    /// Opens a bag directory and checks its metadata.
    pub fn open(dir: &Path) -> Result<BagReader, BagError> {
        let meta = dir.join("metadata.yaml");
        if !dir.is_dir() {
            return Err(BagError::Invalid(
                dir.to_path_buf(),
                "not a directory (expected a rosbag2 bag directory)".into(),
            ));
        }
        let text = std::fs::read_to_string(&meta)
            .map_err(|e| BagError::Io(meta.clone(), e.to_string()))?;
        let file: MetadataFile = serde_yaml::from_str(&text)
            .map_err(|e| BagError::Invalid(meta.clone(), e.to_string()))?;
        let info = file.rosbag2_bagfile_information;
        if info.storage_identifier != "mcap" {
            return Err(BagError::Invalid(
                meta,
                format!(
                    "storage '{}' is not supported (only mcap)",
                    info.storage_identifier
                ),
            ));
        }
        if !info.compression_mode.is_empty() && !info.compression_mode.eq_ignore_ascii_case("none")
        {
            return Err(BagError::Invalid(
                meta,
                format!(
                    "compression mode '{}' is not supported",
                    info.compression_mode
                ),
            ));
        }
        Ok(BagReader {
            dir: dir.to_path_buf(),
            info,
        })
    }

    /// The bag's metadata.
    pub fn info(&self) -> &BagInfo {
        &self.info
    }

    /// Every message of every data file, sorted by time stamp.
    pub fn messages(&self) -> Result<Vec<RecordedMessage>, BagError> {
        let mut out = Vec::new();
        for rel in &self.info.relative_file_paths {
            let path = self
                .dir
                .join(Path::new(rel).file_name().unwrap_or_default());
            let bytes =
                std::fs::read(&path).map_err(|e| BagError::Io(path.clone(), e.to_string()))?;
            let stream = mcap::MessageStream::new(&bytes)
                .map_err(|e| BagError::Mcap(path.clone(), e.to_string()))?;
            for m in stream {
                let m = m.map_err(|e| BagError::Mcap(path.clone(), e.to_string()))?;
                let type_name = m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default();
                out.push(RecordedMessage {
                    topic: m.channel.topic.clone(),
                    type_name,
                    log_time: m.log_time,
                    data: m.data.into_owned(),
                });
            }
        }
        out.sort_by_key(|m| m.log_time);
        Ok(out)
    }

    /// Messages per topic, counted from the data itself.
    pub fn counts(&self) -> Result<BTreeMap<String, u64>, BagError> {
        let mut counts = BTreeMap::new();
        for m in self.messages()? {
            *counts.entry(m.topic).or_insert(0) += 1;
        }
        Ok(counts)
    }
}
