//! The one place that serializes: serde + postcard, for the rare,
//! variable-sized records (the plan in force, published for a later
//! `coordinator attach`). Hot-path messages never come here.
//!
//! Why postcard and not bincode: bincode's maintainers ended it (its last
//! release is a `compile_error!`, RUSTSEC-2025-0141 marks every version
//! unmaintained). postcard is maintained, serde-based, and has a documented,
//! stable wire format.

use serde::{Serialize, de::DeserializeOwned};

/// Largest record [`decode`] accepts, bytes.
pub const MAX_RECORD_BYTES: usize = 1 << 20;

/// Why a record could not be encoded.
#[derive(Debug, thiserror::Error)]
pub enum EncodeError {
    #[error("could not encode the record: {0}")]
    Postcard(#[from] postcard::Error),
    #[error("the record is {0} bytes, more than the {MAX_RECORD_BYTES}-byte limit")]
    TooLarge(usize),
}

/// Why a record could not be decoded.
#[derive(Debug, thiserror::Error)]
pub enum DecodeError {
    #[error("the record is malformed: {0}")]
    Postcard(#[from] postcard::Error),
    #[error("the record is {0} bytes, more than the {MAX_RECORD_BYTES}-byte limit")]
    TooLarge(usize),
}

pub fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, EncodeError> {
    let bytes = postcard::to_stdvec(value)?;
    if bytes.len() > MAX_RECORD_BYTES {
        return Err(EncodeError::TooLarge(bytes.len()));
    }
    Ok(bytes)
}

pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, DecodeError> {
    if bytes.len() > MAX_RECORD_BYTES {
        return Err(DecodeError::TooLarge(bytes.len()));
    }
    Ok(postcard::from_bytes(bytes)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Rec {
        a: Vec<[f64; 2]>,
        b: u32,
    }

    #[test]
    fn round_trip() {
        let r = Rec {
            a: vec![[1.0, -2.5]],
            b: 7,
        };
        let bytes = encode(&r).unwrap();
        assert_eq!(decode::<Rec>(&bytes).unwrap(), r);
    }

    #[test]
    fn truncated_is_an_error() {
        let bytes = encode(&Rec {
            a: vec![[1.0, 2.0]; 3],
            b: 1,
        })
        .unwrap();
        assert!(decode::<Rec>(&bytes[..bytes.len() - 3]).is_err());
    }
}
