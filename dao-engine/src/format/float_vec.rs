//! The host's owning array type of the scenario format.
//!
//! On a device, the per-cell arrays and control sequences of a [`dao_core::scenario::Scenario`]
//! are [`dao_core::scenario::Floats`]: little-endian `f64` bytes borrowed from the received
//! buffer. The host needs an array it can build, edit and read from JSON, so it uses
//! [`FloatVec`], which serializes exactly like `Floats`:
//!
//! - in human-readable formats (JSON), as a list of numbers, `[1.0, 0.5, ...]`;
//! - in binary formats (postcard), as one byte string holding 8 little-endian bytes per value.
//!
//! So a `Scenario<FloatVec>` written with postcard on the host is read on a device as a
//! `Scenario<Floats>`, and the other way round.

use std::fmt;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, Serializer};
use serde::{Deserialize, Serialize};

/// An owned array of `f64`, serialized as numbers (JSON) or little-endian bytes (postcard).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FloatVec(pub Vec<f64>);

impl FloatVec {
    /// The values as little-endian `f64` bytes, 8 per value (the wire form).
    pub fn to_le_bytes(&self) -> Vec<u8> {
        self.0.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    /// The values of little-endian `f64` bytes; `None` unless the length is a multiple of 8.
    pub fn from_le_bytes(bytes: &[u8]) -> Option<Self> {
        if !bytes.len().is_multiple_of(8) {
            return None;
        }
        let values = bytes
            .chunks_exact(8)
            .map(|c| {
                let mut b = [0u8; 8];
                b.copy_from_slice(c);
                f64::from_le_bytes(b)
            })
            .collect();
        Some(Self(values))
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl From<Vec<f64>> for FloatVec {
    fn from(values: Vec<f64>) -> Self {
        Self(values)
    }
}

impl Serialize for FloatVec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if s.is_human_readable() {
            let mut seq = s.serialize_seq(Some(self.0.len()))?;
            for v in &self.0 {
                seq.serialize_element(v)?;
            }
            seq.end()
        } else {
            s.serialize_bytes(&self.to_le_bytes())
        }
    }
}

impl<'de> Deserialize<'de> for FloatVec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        if d.is_human_readable() { d.deserialize_seq(Numbers) } else { d.deserialize_byte_buf(Bytes) }
    }
}

/// Reads a list of numbers.
struct Numbers;

impl<'de> Visitor<'de> for Numbers {
    type Value = FloatVec;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a list of numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 20));
        while let Some(v) = seq.next_element::<f64>()? {
            out.push(v);
        }
        Ok(FloatVec(out))
    }
}

/// Reads a byte string of little-endian `f64` values.
struct Bytes;

impl<'de> Visitor<'de> for Bytes {
    type Value = FloatVec;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a byte string of little-endian f64 values")
    }

    fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<Self::Value, E> {
        FloatVec::from_le_bytes(v).ok_or_else(|| E::custom("f64 array length is not a multiple of 8"))
    }

    fn visit_byte_buf<E: de::Error>(self, v: Vec<u8>) -> Result<Self::Value, E> {
        self.visit_bytes(&v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_are_little_endian_f64() {
        let v = FloatVec(vec![1.0, -0.5]);
        let bytes = v.to_le_bytes();
        assert_eq!(&bytes[..8], &1.0f64.to_le_bytes());
        assert_eq!(FloatVec::from_le_bytes(&bytes), Some(v));
        assert_eq!(FloatVec::from_le_bytes(&bytes[..7]), None);
    }

    #[test]
    fn postcard_matches_the_device_type() {
        let v = FloatVec(vec![0.1, 2.5e-300, -7.0]);
        let wire = postcard::to_stdvec(&v).unwrap();
        let floats: dao_core::scenario::Floats<'_> = postcard::from_bytes(&wire).unwrap();
        assert_eq!(floats.len(), 3);
        assert_eq!(floats.get(1), 2.5e-300);
        assert_eq!(postcard::to_stdvec(&floats).unwrap(), wire);
        assert_eq!(postcard::from_bytes::<FloatVec>(&wire).unwrap(), v);
    }

    #[test]
    fn json_is_a_list_of_numbers() {
        let v = FloatVec(vec![0.1, 1.0, 1e-7]);
        let text = serde_json::to_string(&v).unwrap();
        assert_eq!(text, "[0.1,1.0,1e-7]");
        assert_eq!(serde_json::from_str::<FloatVec>(&text).unwrap(), v);
    }
}
