//! Writes a rosbag2 directory: MCAP with `ros2` profile, `ros2msg` schemas, CDR messages.

use super::metadata::*;
use super::BagError;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// A file in the bag directory while it is being recorded, removed when the recorder
/// finishes: a bag that still has it was left by a recorder that was killed, and readers
/// take its MCAP file up to the last whole record.
pub const RECORDING_MARKER: &str = ".recording";

struct TopicState {
    channel: u16,
    type_name: String,
    qos: QosDict,
    count: u64,
}

/// A bag being recorded.
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap: Option<mcap::Writer<BufWriter<File>>>,
    topics: BTreeMap<String, TopicState>,
    first: Option<u64>,
    last: u64,
    count: u64,
}

impl BagWriter {
    /// Creates `dir` (which must not exist yet, or be empty) with one MCAP file in it.
    pub fn create(dir: &Path) -> Result<BagWriter, BagError> {
        let io = |e: std::io::Error| BagError::Io(dir.to_path_buf(), e.to_string());
        if dir.exists() && std::fs::read_dir(dir).map_err(io)?.next().is_some() {
            return Err(BagError::Invalid(
                dir.to_path_buf(),
                "exists and is not empty".into(),
            ));
        }
        std::fs::create_dir_all(dir).map_err(io)?;
        let stem = dir
            .file_name()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "bag".into());
        let file_name = format!("{stem}_0.mcap");
        let file = File::create(dir.join(&file_name)).map_err(io)?;
        let mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library("bibo")
            .create(BufWriter::new(file))
            .map_err(|e| BagError::Mcap(dir.join(&file_name), e.to_string()))?;
        let writer = BagWriter {
            dir: dir.to_path_buf(),
            file_name,
            mcap: Some(mcap),
            topics: BTreeMap::new(),
            first: None,
            last: 0,
            count: 0,
        };
        // From the start: a recorder killed before its first checkpoint still leaves a bag.
        let marker = dir.join(RECORDING_MARKER);
        std::fs::write(&marker, format!("{}\n", std::process::id()))
            .map_err(|e| BagError::Io(marker, e.to_string()))?;
        writer.write_metadata()?;
        Ok(writer)
    }

    /// Declares a topic before its first message; its type must be registered in bibo_msgs.
    pub fn add_topic(
        &mut self,
        topic: &str,
        type_name: &str,
        qos: QosDict,
    ) -> Result<(), BagError> {
        if self.topics.contains_key(topic) {
            return Ok(());
        }
        let canonical = bibo_msgs::registry::canonical(type_name)
            .ok_or_else(|| BagError::UnknownType(topic.into(), type_name.into()))?;
        let definition = bibo_msgs::definition::full_definition(&canonical)
            .ok_or_else(|| BagError::UnknownType(topic.into(), type_name.into()))?;
        let path = self.mcap_path();
        let mcap = self
            .mcap
            .as_mut()
            .ok_or_else(|| BagError::Invalid(path.clone(), "already finished".into()))?;
        let schema = mcap
            .add_schema(&canonical, "ros2msg", definition.as_bytes())
            .map_err(|e| BagError::Mcap(path.clone(), e.to_string()))?;
        let qos_yaml = serde_yaml::to_string(&vec![qos.clone()]).unwrap_or_default();
        let metadata = BTreeMap::from([("offered_qos_profiles".to_string(), qos_yaml)]);
        let channel = mcap
            .add_channel(schema, topic, "cdr", &metadata)
            .map_err(|e| BagError::Mcap(path, e.to_string()))?;
        self.topics.insert(
            topic.into(),
            TopicState {
                channel,
                type_name: canonical,
                qos,
                count: 0,
            },
        );
        Ok(())
    }

    /// Appends one message (CDR with its encapsulation header) stamped `time_ns`.
    pub fn write(&mut self, topic: &str, time_ns: u64, cdr: &[u8]) -> Result<(), BagError> {
        let path = self.mcap_path();
        let state = self.topics.get_mut(topic).ok_or_else(|| {
            BagError::Invalid(path.clone(), format!("topic {topic} was not added"))
        })?;
        let mcap = self
            .mcap
            .as_mut()
            .ok_or_else(|| BagError::Invalid(path.clone(), "already finished".into()))?;
        mcap.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: state.channel,
                sequence: (self.count + 1) as u32,
                log_time: time_ns,
                publish_time: time_ns,
            },
            cdr,
        )
        .map_err(|e| BagError::Mcap(path, e.to_string()))?;
        state.count += 1;
        self.count += 1;
        self.first = Some(self.first.map_or(time_ns, |f| f.min(time_ns)));
        self.last = self.last.max(time_ns);
        Ok(())
    }

    /// Number of messages written so far.
    pub fn message_count(&self) -> u64 {
        self.count
    }

    /// Closes the MCAP file and writes `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagInfo, BagError> {
        self.close()
    }

    /// Makes everything written so far readable even if this process dies now (SIGKILL):
    /// finishes the MCAP chunk being filled, flushes it to the file and rewrites
    /// `metadata.yaml` with the counts so far. A reader of a bag whose recorder was killed
    /// then finds its metadata and every message up to the last checkpoint.
    pub fn checkpoint(&mut self) -> Result<(), BagError> {
        let path = self.mcap_path();
        if let Some(mcap) = self.mcap.as_mut() {
            mcap.flush()
                .map_err(|e| BagError::Mcap(path, e.to_string()))?;
        }
        self.write_metadata().map(|_| ())
    }

    fn close(&mut self) -> Result<BagInfo, BagError> {
        let path = self.mcap_path();
        if let Some(mut mcap) = self.mcap.take() {
            mcap.finish()
                .map_err(|e| BagError::Mcap(path.clone(), e.to_string()))?;
        }
        let info = self.write_metadata()?;
        let marker = self.dir.join(RECORDING_MARKER);
        std::fs::remove_file(&marker).map_err(|e| BagError::Io(marker, e.to_string()))?;
        Ok(info)
    }

    /// Writes `metadata.yaml` for what was written so far (through a temporary file and a
    /// rename, so a reader never sees half a file).
    fn write_metadata(&self) -> Result<BagInfo, BagError> {
        let start = self.first.unwrap_or(0);
        let info = BagInfo {
            version: 9,
            storage_identifier: "mcap".into(),
            relative_file_paths: vec![self.file_name.clone()],
            duration: Nanoseconds {
                nanoseconds: self.last.saturating_sub(start),
            },
            starting_time: NanosecondsSinceEpoch {
                nanoseconds_since_epoch: start,
            },
            message_count: self.count,
            topics_with_message_count: self
                .topics
                .iter()
                .map(|(name, t)| TopicWithCount {
                    topic_metadata: TopicMetadata {
                        name: name.clone(),
                        type_name: t.type_name.clone(),
                        serialization_format: "cdr".into(),
                        offered_qos_profiles: vec![t.qos.clone()],
                        type_description_hash: String::new(),
                    },
                    message_count: t.count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            ros_distro: "kilted".into(),
        };
        let file = MetadataFile {
            rosbag2_bagfile_information: info.clone(),
        };
        let text = serde_yaml::to_string(&file)
            .map_err(|e| BagError::Invalid(self.dir.clone(), e.to_string()))?;
        let meta = self.dir.join("metadata.yaml");
        let tmp = self.dir.join(".metadata.yaml.tmp");
        std::fs::write(&tmp, text).map_err(|e| BagError::Io(tmp.clone(), e.to_string()))?;
        std::fs::rename(&tmp, &meta).map_err(|e| BagError::Io(meta, e.to_string()))?;
        Ok(info)
    }

    fn mcap_path(&self) -> PathBuf {
        self.dir.join(&self.file_name)
    }
}

impl Drop for BagWriter {
    /// A writer dropped without `finish` (an error path) still leaves a readable bag.
    fn drop(&mut self) {
        if self.mcap.is_some() {
            let _ = self.close();
        }
    }
}
