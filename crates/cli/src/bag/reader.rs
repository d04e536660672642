//! Reads a rosbag2 directory written by bibo, rosbag2 or rosbags (uncompressed MCAP).

use super::metadata::{
    BagInfo, MetadataFile, Nanoseconds, NanosecondsSinceEpoch, TopicMetadata, TopicWithCount,
};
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
    notes: Vec<String>,
    /// The recorder did not finish: files are read up to their last whole record.
    unfinished: bool,
}

/// Whether an MCAP file's bytes end as a closed file does (footer, then the magic).
fn is_closed(bytes: &[u8]) -> bool {
    let magic = mcap::MAGIC;
    bytes.len() >= 2 * magic.len() && bytes.ends_with(magic)
}

/// The length of the longest run of whole top-level records from the start of an MCAP
/// file: where a file whose writer was killed can be read up to.
fn complete_prefix(bytes: &[u8]) -> usize {
    let magic = mcap::MAGIC;
    if bytes.len() < magic.len() || bytes[..magic.len()] != *magic {
        return 0;
    }
    let mut pos = magic.len();
    while let Some(len) = bytes
        .get(pos + 1..pos + 9)
        .map(|b| u64::from_le_bytes(b.try_into().unwrap_or_default()))
    {
        match usize::try_from(len)
            .ok()
            .and_then(|l| (pos + 9).checked_add(l))
            .filter(|&e| e <= bytes.len())
        {
            Some(end) => pos = end,
            None => break,
        }
    }
    pos
}

impl BagReader {
    /// Opens a bag directory and checks its metadata. A bag whose recorder was killed (an
    /// MCAP file never closed, or no `metadata.yaml`) is read up to its last whole record,
    /// its metadata rebuilt from the records, and [`BagReader::notes`] says so.
    pub fn open(dir: &Path) -> Result<BagReader, BagError> {
        let meta = dir.join("metadata.yaml");
        if !dir.is_dir() {
            return Err(BagError::Invalid(
                dir.to_path_buf(),
                "not a directory (expected a rosbag2 bag directory)".into(),
            ));
        }
        let recorded = match std::fs::read_to_string(&meta) {
            Ok(text) => {
                let file: MetadataFile = serde_yaml::from_str(&text)
                    .map_err(|e| BagError::Invalid(meta.clone(), e.to_string()))?;
                Some(file.rosbag2_bagfile_information)
            }
            Err(e) => {
                let mcaps = mcap_files(dir);
                if mcaps.is_empty() {
                    return Err(BagError::Io(meta.clone(), e.to_string()));
                }
                None
            }
        };
        if let Some(info) = &recorded {
            if info.storage_identifier != "mcap" {
                return Err(BagError::Invalid(
                    meta,
                    format!(
                        "storage '{}' is not supported (only mcap)",
                        info.storage_identifier
                    ),
                ));
            }
            if !info.compression_mode.is_empty()
                && !info.compression_mode.eq_ignore_ascii_case("none")
            {
                return Err(BagError::Invalid(
                    meta,
                    format!(
                        "compression mode '{}' is not supported",
                        info.compression_mode
                    ),
                ));
            }
        }
        let mut notes = Vec::new();
        let marker = dir.join(super::writer::RECORDING_MARKER);
        if recorded.is_none() {
            notes.push(format!(
                "{}: no metadata.yaml (its recorder did not finish); rebuilt from the MCAP records",
                dir.display()
            ));
        } else if marker.exists() {
            notes.push(format!(
                "{}: its recorder did not finish ({} is still there: killed, or still \
                 recording); counts rebuilt from the MCAP records",
                dir.display(),
                marker.display()
            ));
        }
        // Only an unfinished recording is read leniently: a closed bag cut short was damaged
        // afterwards, and stays an error.
        let unfinished = !notes.is_empty();
        let info = recorded.clone().unwrap_or_else(|| BagInfo {
            version: 9,
            storage_identifier: "mcap".into(),
            relative_file_paths: mcap_files(dir),
            duration: Nanoseconds { nanoseconds: 0 },
            starting_time: NanosecondsSinceEpoch {
                nanoseconds_since_epoch: 0,
            },
            message_count: 0,
            topics_with_message_count: Vec::new(),
            compression_format: String::new(),
            compression_mode: String::new(),
            ros_distro: String::new(),
        });
        let mut reader = BagReader {
            dir: dir.to_path_buf(),
            info,
            notes,
            unfinished,
        };
        for rel in reader
            .info
            .relative_file_paths
            .iter()
            .filter(|_| unfinished)
        {
            let path = reader.file_path(rel);
            let bytes =
                std::fs::read(&path).map_err(|e| BagError::Io(path.clone(), e.to_string()))?;
            if !is_closed(&bytes) {
                reader.notes.push(format!(
                    "{} was not closed (its recorder was killed?): read up to byte {} of {}, \
                     the last whole record",
                    path.display(),
                    complete_prefix(&bytes),
                    bytes.len()
                ));
            }
        }
        if !reader.notes.is_empty() {
            reader.rebuild_info()?;
        }
        Ok(reader)
    }

    /// Remarks on how the bag was read (a recorder that did not finish), for the user.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    fn file_path(&self, rel: &str) -> PathBuf {
        self.dir
            .join(Path::new(rel).file_name().unwrap_or_default())
    }

    /// Counts, times and topics from the records themselves (QoS kept from the metadata).
    fn rebuild_info(&mut self) -> Result<(), BagError> {
        let messages = self.messages()?;
        let mut topics: BTreeMap<String, TopicWithCount> = self
            .info
            .topics_with_message_count
            .drain(..)
            .map(|mut t| {
                t.message_count = 0;
                (t.topic_metadata.name.clone(), t)
            })
            .collect();
        for m in &messages {
            topics
                .entry(m.topic.clone())
                .or_insert_with(|| TopicWithCount {
                    topic_metadata: TopicMetadata {
                        name: m.topic.clone(),
                        type_name: m.type_name.clone(),
                        serialization_format: "cdr".into(),
                        offered_qos_profiles: Vec::new(),
                        type_description_hash: String::new(),
                    },
                    message_count: 0,
                })
                .message_count += 1;
        }
        let first = messages.first().map_or(0, |m| m.log_time);
        let last = messages.last().map_or(0, |m| m.log_time);
        self.info.topics_with_message_count = topics.into_values().collect();
        self.info.message_count = messages.len() as u64;
        self.info.starting_time.nanoseconds_since_epoch = first;
        self.info.duration.nanoseconds = last.saturating_sub(first);
        Ok(())
    }

    /// The bag's metadata.
    pub fn info(&self) -> &BagInfo {
        &self.info
    }

    /// Every message of every data file, sorted by time stamp.
    pub fn messages(&self) -> Result<Vec<RecordedMessage>, BagError> {
        let mut out = Vec::new();
        for rel in &self.info.relative_file_paths {
            let path = self.file_path(rel);
            let bytes =
                std::fs::read(&path).map_err(|e| BagError::Io(path.clone(), e.to_string()))?;
            verify_crcs(&path, &bytes)?;
            let mut options = mcap::read::Options::ValidateChunkCrcs.into();
            let whole = if is_closed(&bytes) || !self.unfinished {
                &bytes[..]
            } else {
                // A recorder that was killed: its whole records, with no footer.
                options |= mcap::read::Options::IgnoreEndMagic;
                &bytes[..complete_prefix(&bytes)]
            };
            check_string_lengths(&path, whole)?;
            let stream = mcap::MessageStream::new_with_options(whole, options)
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

/// The MCAP files of a bag directory, by name.
fn mcap_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".mcap"))
        .collect();
    names.sort();
    names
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

/// Checks that every length-prefixed string of the MCAP records that have them (at the top
/// level and inside uncompressed chunks) fits in its record. The `mcap` crate reserves a
/// string's stated length (up to 4 GiB) before reading it, so one corrupt length in a
/// small file is a huge allocation, an abort where memory is short. Other structural
/// damage is left to the MCAP reader, which reports it.
pub fn check_string_lengths(path: &Path, bytes: &[u8]) -> Result<(), BagError> {
    let magic = mcap::MAGIC;
    if bytes.len() < magic.len() || bytes[..magic.len()] != *magic {
        return Ok(());
    }
    check_records(bytes, magic.len(), 0, false).map_err(|(offset, record)| {
        BagError::Mcap(
            path.to_path_buf(),
            format!("{record} at byte offset {offset}"),
        )
    })
}

/// Walks the records of `bytes` from `pos` (`base`: the offset of `bytes` in the file);
/// the first record with a string that does not fit, as (file offset, record name).
/// `whole`: `bytes` are a chunk's entire records, so a record running past their end is an
/// error (the mcap crate panics on one), not a file cut short.
fn check_records(
    bytes: &[u8],
    mut pos: usize,
    base: usize,
    whole: bool,
) -> Result<(), (usize, &'static str)> {
    while let (Some(&op), Some(len)) = (bytes.get(pos), bytes.get(pos + 1..pos + 9)) {
        let len = u64::from_le_bytes(len.try_into().expect("8 bytes"));
        let body_start = pos + 9;
        let end = usize::try_from(len).map_or(usize::MAX, |l| body_start.saturating_add(l));
        if whole && end > bytes.len() {
            return Err((base + pos, "a record running past the end of its chunk"));
        }
        // The reader streams a chunk's records before the whole chunk is there, so a chunk
        // cut short is checked as far as it goes; any other cut record is the reader's error.
        let truncated = end > bytes.len();
        if truncated {
            // mcap is given whole records only (a killed recorder's file is cut to its last
            // whole record), so this file was damaged; mcap's streaming reader panics on
            // some such chunks.
            return Err((base + pos, "a record running past the end of the file"));
        }
        let body = &bytes[body_start.min(bytes.len())..end.min(bytes.len())];
        let mut c = Fields { body, at: 0 };
        let fits = match op {
            0x01 => c.string() && c.string(),              // header
            0x03 => c.skip(2) && c.string() && c.string(), // schema
            0x04 => c.skip(4) && c.string() && c.string() && c.string_map(), // channel
            0x06 => {
                // chunk: its records too, when they are stored uncompressed
                let fits = c.skip(28) && c.string();
                let compressed = c.at != 32;
                let records = body
                    .get(c.at..c.at + 8)
                    .map(|n| u64::from_le_bytes(n.try_into().expect("8 bytes")));
                if let (true, false, Some(n)) = (fits, compressed, records) {
                    let from = c.at + 8;
                    let to = usize::try_from(n).map_or(usize::MAX, |n| from.saturating_add(n));
                    let region = &body[from.min(body.len())..to.min(body.len())];
                    check_records(region, 0, base + body_start + from, !truncated)?;
                }
                fits
            }
            0x08 => c.skip(32) && c.bytes_u32() && c.skip(8) && c.string(), // chunk index
            0x09 => c.skip(16) && c.string() && c.string(),                 // attachment
            0x0A => c.skip(40) && c.string() && c.string(),                 // attachment index
            0x0C => c.string() && c.string_map(),                           // metadata
            0x0D => c.skip(16) && c.string(),                               // metadata index
            _ => true,
        };
        if !fits && truncated {
            return Ok(());
        }
        if !fits {
            let name = match op {
                0x01 => "a string running past the end of the Header record",
                0x03 => "a string running past the end of the Schema record",
                0x04 => "a string running past the end of the Channel record",
                0x06 => "a string running past the end of the Chunk record",
                0x08 => "a string running past the end of the Chunk index record",
                0x09 => "a string running past the end of the Attachment record",
                0x0A => "a string running past the end of the Attachment index record",
                0x0C => "a string running past the end of the Metadata record",
                _ => "a string running past the end of the Metadata index record",
            };
            return Err((base + pos, name));
        }
        pos = body_start + body.len();
    }
    if whole && pos < bytes.len() {
        return Err((base + pos, "a record running past the end of its chunk"));
    }
    Ok(())
}

/// A cursor over a record's body; each step says whether the field fit.
struct Fields<'a> {
    body: &'a [u8],
    at: usize,
}

impl Fields<'_> {
    fn skip(&mut self, n: usize) -> bool {
        self.at += n;
        self.at <= self.body.len()
    }

    fn u32(&mut self) -> Option<usize> {
        let v = self.body.get(self.at..self.at + 4)?;
        self.at += 4;
        Some(u32::from_le_bytes(v.try_into().expect("4 bytes")) as usize)
    }

    /// A u32 length and that many bytes (a string, or a map given by its byte length).
    fn bytes_u32(&mut self) -> bool {
        self.u32().is_some_and(|n| self.skip(n))
    }

    fn string(&mut self) -> bool {
        self.bytes_u32()
    }

    /// A map of strings to strings: its byte length, then key and value strings within it.
    fn string_map(&mut self) -> bool {
        let Some(n) = self.u32() else { return false };
        let end = self.at + n;
        if end > self.body.len() {
            return false;
        }
        while self.at < end {
            if !(self.string() && self.string()) || self.at > end {
                return false;
            }
        }
        true
    }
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
    fn regression_huge_string_length_is_an_error_not_an_allocation() {
        // Found by the mcap fuzzer: one flipped byte in a channel's topic length made the
        // mcap crate reserve 1.9 GB for a 66 KB bag.
        let record = |op: u8, body: &[u8]| {
            let mut r = vec![op];
            r.extend_from_slice(&(body.len() as u64).to_le_bytes());
            r.extend_from_slice(body);
            r
        };
        let string = |s: &str| [&(s.len() as u32).to_le_bytes()[..], s.as_bytes()].concat();
        let header = record(0x01, &[string("ros2"), string("bibo")].concat());
        let mut channel = vec![1, 0, 1, 0];
        channel.extend_from_slice(&0x7554_0000u32.to_le_bytes());
        channel.extend_from_slice(b"/motion/raw");
        let bytes = [&mcap::MAGIC[..], &header, &record(0x04, &channel)].concat();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bag_0.mcap");
        let err = check_string_lengths(&path, &bytes).unwrap_err().to_string();
        let at = mcap::MAGIC.len() + header.len();
        assert!(
            err.contains(&format!("Channel record at byte offset {at}"))
                && err.contains("bag_0.mcap"),
            "{err}"
        );
        // The same bytes as a bag whose recorder was killed: an error, not an abort.
        std::fs::write(&path, &bytes).unwrap();
        let Err(err) = BagReader::open(dir.path()) else {
            panic!("a channel whose topic runs past its record was read");
        };
        let err = err.to_string();
        assert!(err.contains("Channel record"), "{err}");
        // A chunk cut short (a recorder killed mid-chunk, or a damaged file) holding that
        // channel: the reader streams the chunk's records, so it is checked too.
        let mut chunk = vec![0u8; 24];
        chunk.extend_from_slice(&1u32.to_le_bytes()); // records CRC
        chunk.extend_from_slice(&string("")); // no compression
        let records = record(0x04, &channel);
        chunk.extend_from_slice(&(records.len() as u64 + 100).to_le_bytes());
        chunk.extend_from_slice(&records);
        let mut cut = record(0x06, &chunk);
        let chunk_len = (chunk.len() as u64 + 100).to_le_bytes();
        cut[1..9].copy_from_slice(&chunk_len);
        let bytes = [&mcap::MAGIC[..], &header, &cut].concat();
        let err = check_string_lengths(&path, &bytes).unwrap_err().to_string();
        assert!(err.contains("past the end of the file"), "{err}");
        // A well-formed file passes.
        let fine = [&mcap::MAGIC[..], &header].concat();
        assert!(check_string_lengths(&path, &fine).is_ok());
    }

    #[test]
    fn regression_a_record_running_past_its_chunk_is_an_error_not_a_panic() {
        // Found by the mcap fuzzer: a chunk whose records length ends inside a record made
        // the mcap crate slice past its buffer ("range start index 9 out of range").
        let mut chunk = vec![0u8; 24];
        chunk.extend_from_slice(&0u32.to_le_bytes());
        chunk.extend_from_slice(&0u32.to_le_bytes()); // no compression
        let inner = [&[0x05u8][..], &20u64.to_le_bytes(), &[0u8; 20]].concat();
        chunk.extend_from_slice(&7u64.to_le_bytes()); // records: 7 of its 29 bytes
        chunk.extend_from_slice(&inner);
        let mut record = vec![0x06u8];
        record.extend_from_slice(&(chunk.len() as u64).to_le_bytes());
        record.extend_from_slice(&chunk);
        let bytes = [&mcap::MAGIC[..], &record].concat();
        let err = check_string_lengths(Path::new("x.mcap"), &bytes)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("a record running past the end of its chunk"),
            "{err}"
        );
    }

    #[test]
    fn crc32_matches_the_standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }
}
