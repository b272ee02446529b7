//! CDR (XCDR1, as rmw_fastrtps and rmw_cyclonedds use it) with the 4-byte
//! encapsulation header that rosbag2 stores and `rclpy.serialization` produces.

use byteorder::{BigEndian, LittleEndian};

/// Encapsulation identifier of plain CDR, big-endian.
const CDR_BE: [u8; 2] = [0x00, 0x00];
/// Encapsulation identifier of plain CDR, little-endian (what we write).
const CDR_LE: [u8; 2] = [0x00, 0x01];
/// Bytes of padding a writer may append to reach a 4-byte multiple.
const MAX_PADDING: usize = 3;

/// Why a CDR payload could not be encoded or decoded.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    #[error("CDR payload of {0} bytes is shorter than the 4-byte encapsulation header")]
    TooShort(usize),
    #[error("unsupported CDR encapsulation {0:#04x} {1:#04x} (only plain CDR, LE or BE)")]
    Encapsulation(u8, u8),
    #[error("CDR payload does not decode as {type_name}: {source}")]
    Decode {
        type_name: &'static str,
        #[source]
        source: cdr_encoding::Error,
    },
    #[error("CDR payload has {trailing} bytes left after a complete {type_name}")]
    Trailing {
        type_name: &'static str,
        trailing: usize,
    },
    #[error("cannot encode {type_name} as CDR: {source}")]
    Encode {
        type_name: &'static str,
        #[source]
        source: cdr_encoding::Error,
    },
}

/// Serialises `message` as little-endian CDR behind its encapsulation header.
pub fn encode<M: crate::RosMessage>(message: &M) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(&CDR_LE);
    out.extend_from_slice(&[0, 0]);
    cdr_encoding::to_writer::<M, LittleEndian, _>(&mut out, message).map_err(|source| {
        CdrError::Encode {
            type_name: M::TYPE_NAME,
            source,
        }
    })?;
    Ok(out)
}

/// Decodes a CDR payload with encapsulation header (either byte order). Up to three
/// bytes of alignment padding may follow the message; more is an error, since it
/// means the payload is of another type than `M`.
pub fn decode<M: crate::RosMessage>(payload: &[u8]) -> Result<M, CdrError> {
    if payload.len() < 4 {
        return Err(CdrError::TooShort(payload.len()));
    }
    let body = &payload[4..];
    let decode_error = |source| CdrError::Decode {
        type_name: M::TYPE_NAME,
        source,
    };
    let (message, used) = match [payload[0], payload[1]] {
        CDR_LE => cdr_encoding::from_bytes::<M, LittleEndian>(body).map_err(decode_error)?,
        CDR_BE => cdr_encoding::from_bytes::<M, BigEndian>(body).map_err(decode_error)?,
        _ => return Err(CdrError::Encapsulation(payload[0], payload[1])),
    };
    let trailing = body.len() - used;
    if trailing > MAX_PADDING {
        return Err(CdrError::Trailing {
            type_name: M::TYPE_NAME,
            trailing,
        });
    }
    Ok(message)
}
