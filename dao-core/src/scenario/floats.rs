//! [`Floats`]: little-endian `f64` values borrowed from the received bytes.

use core::fmt;

use serde::de::{self, Deserializer, Visitor};
use serde::ser::{SerializeSeq, Serializer};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::field::{self};

/// Little-endian `f64` values borrowed from the received bytes.
///
/// Binary formats (postcard) carry it as one byte string; human-readable ones as a list of
/// numbers, which only the host's owning array type can receive.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Floats<'a>(&'a [u8]);

impl<'a> Floats<'a> {
    /// Wraps little-endian `f64` bytes; fails unless the length is a multiple of 8.
    pub fn new(bytes: &'a [u8]) -> Result<Self> {
        if bytes.len().is_multiple_of(8) {
            Ok(Self(bytes))
        } else {
            Err(Error::Decode { reason: "an f64 array's byte length is not a multiple of 8" })
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.0.len() / 8
    }

    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Value `i` (zero past the end).
    pub fn get(&self, i: usize) -> f64 {
        field::encoded(self.0, i)
    }

    /// The raw bytes.
    pub fn bytes(&self) -> &'a [u8] {
        self.0
    }
}

impl Serialize for Floats<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> core::result::Result<S::Ok, S::Error> {
        if s.is_human_readable() {
            let mut seq = s.serialize_seq(Some(self.len()))?;
            for i in 0..self.len() {
                seq.serialize_element(&self.get(i))?;
            }
            seq.end()
        } else {
            s.serialize_bytes(self.0)
        }
    }
}

impl<'de: 'a, 'a> Deserialize<'de> for Floats<'a> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> core::result::Result<Self, D::Error> {
        struct Borrow;
        impl<'de> Visitor<'de> for Borrow {
            type Value = Floats<'de>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a byte string of little-endian f64 values")
            }
            fn visit_borrowed_bytes<E: de::Error>(self, v: &'de [u8]) -> core::result::Result<Self::Value, E> {
                Floats::new(v).map_err(|_| E::custom("f64 array length is not a multiple of 8"))
            }
        }
        if d.is_human_readable() {
            return Err(de::Error::custom("borrowed f64 arrays cannot be read from a human-readable format"));
        }
        d.deserialize_bytes(Borrow)
    }
}
