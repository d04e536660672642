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
    /// A CRC stored in the MCAP file does not match the bytes it covers: the file is corrupted.
    #[error(
        "{path}: {what} checksum mismatch (record at byte offset {offset}): stored CRC \
         {saved:#010x}, computed {calculated:#010x}; the file is corrupted, refusing to read it"
    )]
    Crc {
        /// The MCAP file.
        path: PathBuf,
        /// `Chunk`, `Data section` or `Summary section`.
        what: &'static str,
        /// Byte offset of the record (the chunk, the data end or the footer) in the file.
        offset: u64,
        /// The CRC the file stores.
        saved: u32,
        /// The CRC of the bytes as read.
        calculated: u32,
    },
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
            verify_crcs(&path, &bytes)?;
            let stream = mcap::MessageStream::new_with_options(
                &bytes,
                mcap::read::Options::ValidateChunkCrcs.into(),
            )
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

/// Checks every CRC an MCAP file stores before any of its messages is used: each chunk's
/// (over its uncompressed records; bibo reads only uncompressed chunks), the data section's
/// (in the data end record) and the summary section's (in the footer). A stored CRC of 0
/// means "not computed" in MCAP and is skipped. Structural damage (a truncated record, a bad
/// magic) is left to the MCAP reader, which reports it.
pub fn verify_crcs(path: &Path, bytes: &[u8]) -> Result<(), BagError> {
    const CHUNK: u8 = 0x06;
    const DATA_END: u8 = 0x0F;
    const FOOTER: u8 = 0x02;
    let magic = mcap::MAGIC;
    if bytes.len() < magic.len() || bytes[..magic.len()] != *magic {
        return Ok(());
    }
    let u32_at = |b: &[u8], at: usize| -> Option<u32> {
        Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
    };
    let u64_at = |b: &[u8], at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
    };
    let mismatch = |what, offset: usize, saved, calculated| BagError::Crc {
        path: path.to_path_buf(),
        what,
        offset: offset as u64,
        saved,
        calculated,
    };
    let mut pos = magic.len();
    let mut summary_from = None;
    while let (Some(&op), Some(len)) = (bytes.get(pos), u64_at(bytes, pos + 1)) {
        let body_start = pos + 9;
        let Some(body_end) = usize::try_from(len)
            .ok()
            .and_then(|l| body_start.checked_add(l))
            .filter(|&e| e <= bytes.len())
        else {
            return Ok(());
        };
        let body = &bytes[body_start..body_end];
        match op {
            CHUNK => {
                // start time, end time, uncompressed size (3 × u64), uncompressed CRC (u32),
                // compression (u32-prefixed string), records (u64-prefixed bytes).
                let (Some(saved), Some(comp_len)) = (u32_at(body, 24), u32_at(body, 28)) else {
                    return Ok(());
                };
                let comp_end = 32 + comp_len as usize;
                let Some(compression) = body.get(32..comp_end) else {
                    return Ok(());
                };
                let records = u64_at(body, comp_end)
                    .and_then(|n| usize::try_from(n).ok())
                    .and_then(|n| body.get(comp_end + 8..(comp_end + 8).checked_add(n)?));
                if let (Some(records), true) = (records, compression.is_empty() && saved != 0) {
                    let calculated = crc32(records);
                    if calculated != saved {
                        return Err(mismatch("Chunk", pos, saved, calculated));
                    }
                }
            }
            DATA_END => {
                let saved = u32_at(body, 0).unwrap_or(0);
                if saved != 0 {
                    let calculated = crc32(&bytes[..pos]);
                    if calculated != saved {
                        return Err(mismatch("Data section", pos, saved, calculated));
                    }
                }
                summary_from = Some(body_end);
            }
            FOOTER => {
                let saved = u32_at(body, 16).unwrap_or(0);
                if let (Some(from), true) = (summary_from, saved != 0 && body.len() >= 16) {
                    let calculated = crc32(&bytes[from..body_start + 16]);
                    if calculated != saved {
                        return Err(mismatch("Summary section", pos, saved, calculated));
                    }
                }
                return Ok(());
            }
            _ => {}
        }
        pos = body_end;
    }
    Ok(())
}

/// CRC-32 (IEEE 802.3, the polynomial MCAP uses), table-driven.
fn crc32(bytes: &[u8]) -> u32 {
    static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        let mut t = [0u32; 256];
        for (i, e) in t.iter_mut().enumerate() {
            let mut c = i as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
            *e = c;
        }
        t
    });
    !bytes.iter().fold(!0u32, |c, &b| {
        table[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }
}
