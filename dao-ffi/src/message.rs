//! The context's last error message: a fixed buffer of [`DAO_ERROR_CAPACITY`] bytes written with
//! `core::fmt` (dao-core's `Error` Display, which names the field), cut when longer.

use core::fmt::{self, Write};
use core::mem::MaybeUninit;

use crate::capacity::DAO_ERROR_CAPACITY;

/// Text of at most `DAO_ERROR_CAPACITY - 1` bytes (room for C's terminating NUL).
#[derive(Debug, Clone)]
pub struct Message {
    bytes: [u8; DAO_ERROR_CAPACITY],
    len: usize,
}

impl Message {
    /// No text.
    pub const fn new() -> Self {
        Self { bytes: [0; DAO_ERROR_CAPACITY], len: 0 }
    }

    /// Replaces the text by `args`, formatted (cut at the capacity).
    pub fn set(&mut self, args: fmt::Arguments<'_>) {
        self.len = 0;
        let _ = self.write_fmt(args);
    }

    /// Empties the text.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// The text's bytes (no NUL).
    pub fn as_bytes(&self) -> &[u8] {
        self.bytes.get(..self.len).unwrap_or(&[])
    }

    /// Copies the text into `out` as a C string: at most `out.len() - 1` bytes and a NUL (nothing
    /// when `out` is empty). Returns the whole text's length in bytes, so that a caller can tell
    /// that it was cut (as `snprintf` does).
    pub fn copy_to(&self, out: &mut [MaybeUninit<u8>]) -> usize {
        copy_c_string(self.as_bytes(), out)
    }
}

impl Default for Message {
    fn default() -> Self {
        Self::new()
    }
}

impl Write for Message {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = DAO_ERROR_CAPACITY.saturating_sub(1).saturating_sub(self.len);
        // Cut on a character boundary, so the text stays UTF-8.
        let mut n = s.len().min(room);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        let end = self.len + n;
        if let (Some(dst), Some(src)) = (self.bytes.get_mut(self.len..end), s.as_bytes().get(..n)) {
            dst.copy_from_slice(src);
            self.len = end;
        }
        Ok(())
    }
}

/// Copies `text` into `out` (possibly uninitialised caller memory) as a NUL-terminated C
/// string, cut to fit; returns `text.len()`.
pub fn copy_c_string(text: &[u8], out: &mut [MaybeUninit<u8>]) -> usize {
    let Some(room) = out.len().checked_sub(1) else { return text.len() };
    let n = text.len().min(room);
    for (d, s) in out.iter_mut().zip(text.iter().take(n)) {
        d.write(*s);
    }
    if let Some(nul) = out.get_mut(n) {
        nul.write(0);
    }
    text.len()
}
