//! The buffers of the path passes: 64-byte aligned bytes and one path's row of slots.

/// Bytes whose first one is 64-byte aligned, so lane groups never split a cache line
/// (and a load right after the store of the same group forwards).
#[derive(Default)]
pub(crate) struct Aligned {
    buf: Vec<u8>,
    off: usize,
    len: usize,
}

impl Aligned {
    pub(crate) fn resize(&mut self, len: usize, value: u8) {
        self.buf.clear();
        self.buf.resize(len + 64, value);
        self.off = self.buf.as_ptr().align_offset(64).min(64);
        self.len = len;
    }

    /// Exactly `len` bytes, reallocating (and zeroing) only when `len` changes.
    pub(crate) fn ensure(&mut self, len: usize) {
        if self.len != len || self.buf.len() != len + 64 {
            self.resize(len, 0);
        }
    }

    pub(crate) fn as_slice(&self) -> &[u8] {
        &self.buf[self.off..self.off + self.len]
    }

    pub(crate) fn as_mut_slice(&mut self) -> &mut [u8] {
        &mut self.buf[self.off..self.off + self.len]
    }

    pub(crate) fn bytes(&self) -> usize {
        self.buf.capacity()
    }
}

/// One row of one path: `width` slots of `dp` u8 lanes, and each slot's minimum.
#[derive(Default)]
pub(crate) struct PathRow {
    pub(crate) lanes: Aligned,
    pub(crate) mins: Vec<u8>,
}

impl PathRow {
    pub(crate) fn prepare(&mut self, width: usize, dp: usize) {
        self.lanes.resize(width * dp, 0);
        self.mins.clear();
        self.mins.resize(width, 0);
    }

    pub(crate) fn bytes(&self) -> usize {
        self.lanes.bytes() + self.mins.capacity()
    }

    /// Whether the row was prepared for this shape.
    pub(crate) fn fits(&self, width: usize, dp: usize) -> bool {
        self.lanes.len == width * dp && self.mins.len() == width
    }
}
