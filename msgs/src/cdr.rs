//! CDR encoding as ROS 2 puts it on the wire and in bags: a 4-byte encapsulation header
//! (`00 01 00 00` for little-endian CDR) followed by the CDR body.

use byteorder::{BigEndian, LittleEndian};
use serde::{de::DeserializeOwned, Serialize};

/// Encapsulation header of little-endian plain CDR, as rclpy and rclcpp write it.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Why bytes could not be decoded as a message.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// Fewer than 4 bytes: no encapsulation header.
    #[error("CDR payload of {0} bytes is too short for the 4-byte encapsulation header")]
    TooShort(usize),
    /// The header names an encoding other than plain CDR.
    #[error("unsupported CDR encapsulation {0:02x} {1:02x} (expected 00 00 or 00 01)")]
    UnsupportedEncapsulation(u8, u8),
    /// The body does not decode as the type.
    #[error("malformed CDR body: {0}")]
    Malformed(String),
    /// Bytes were left over after the message.
    #[error("CDR body has {0} bytes left over after the message")]
    TrailingBytes(usize),
}

/// Serialises a message to CDR with its encapsulation header.
pub fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    let body = cdr_encoding::to_vec::<T, LittleEndian>(value)
        .expect("CDR serialisation of bibo message types cannot fail: every field has a CDR form");
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&CDR_LE_HEADER);
    out.extend_from_slice(&body);
    out
}

/// Deserialises a message from CDR with its encapsulation header.
///
/// Up to 3 trailing bytes are accepted: writers pad the payload to a multiple of 4.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CdrError> {
    if bytes.len() < 4 {
        return Err(CdrError::TooShort(bytes.len()));
    }
    let body = &bytes[4..];
    let (value, used) = match (bytes[0], bytes[1]) {
        (0x00, 0x01) => cdr_encoding::from_bytes::<T, LittleEndian>(body),
        (0x00, 0x00) => cdr_encoding::from_bytes::<T, BigEndian>(body),
        (a, b) => return Err(CdrError::UnsupportedEncapsulation(a, b)),
    }
    .map_err(|e| CdrError::Malformed(e.to_string()))?;
    let left = body.len() - used;
    if left > 3 {
        return Err(CdrError::TrailingBytes(left));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::std_msgs;

    #[test]
    fn string_matches_the_bytes_rclpy_sends() {
        // std_msgs/String "hi": header, length 3 (with the NUL), 'h' 'i' NUL.
        let bytes = encode(&std_msgs::String { data: "hi".into() });
        assert_eq!(bytes, [0, 1, 0, 0, 3, 0, 0, 0, b'h', b'i', 0]);
        let back: std_msgs::String = decode(&bytes).unwrap();
        assert_eq!(back.data, "hi");
    }

    #[test]
    fn truncated_and_foreign_payloads_are_errors_not_panics() {
        let bytes = encode(&std_msgs::String {
            data: "hello".into(),
        });
        assert!(matches!(
            decode::<std_msgs::String>(&bytes[..2]),
            Err(CdrError::TooShort(2))
        ));
        assert!(matches!(
            decode::<std_msgs::String>(&bytes[..7]),
            Err(CdrError::Malformed(_))
        ));
        let mut foreign = bytes.clone();
        foreign[1] = 0x07;
        assert!(matches!(
            decode::<std_msgs::String>(&foreign),
            Err(CdrError::UnsupportedEncapsulation(0, 7))
        ));
    }
}
