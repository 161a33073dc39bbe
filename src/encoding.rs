//! The binary encodings that checkpoints ([`crate::checkpoint`]) and farm parts
//! ([`crate::farm::part`]) share: zig-zag LEB128 varints for the film's 128-bit fixed-point sums,
//! and a writer that keeps the CRC-32 (IEEE) of everything written through it.
//!
//! Both file formats are fixed on disk, so these encodings may never change; they live in one
//! place so that the two formats cannot drift apart by accident.

use std::io::{self, Write};

/// Longest LEB128 encoding of a 128-bit value: ⌈128 / 7⌉ bytes.
pub const MAX_VARINT_BYTES: usize = 19;

/// Maps signed to unsigned so that small magnitudes of either sign get short varints.
#[inline]
pub fn zigzag(v: i128) -> u128 {
    ((v << 1) ^ (v >> 127)) as u128
}

/// The inverse of [`zigzag`].
#[inline]
pub fn unzigzag(v: u128) -> i128 {
    ((v >> 1) as i128) ^ -((v & 1) as i128)
}

/// Appends `v` as LEB128: 7 bits a byte, low bits first, the top bit set on all but the last.
#[inline]
pub fn push_varint(out: &mut Vec<u8>, mut v: u128) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// Reads one LEB128 value, taking bytes from `next`; `Ok(None)` when it is over-long (more than
/// [`MAX_VARINT_BYTES`] bytes, or bits beyond 128), so each format words that error its own way.
#[inline]
pub fn read_varint<E>(mut next: impl FnMut() -> Result<u8, E>) -> Result<Option<u128>, E> {
    let mut value = 0u128;
    for i in 0..MAX_VARINT_BYTES {
        let byte = next()?;
        let bits = (byte & 0x7f) as u128;
        // the 19th byte may only carry the top two bits of 128
        if i == MAX_VARINT_BYTES - 1 && bits > 0b11 {
            break;
        }
        value |= bits << (7 * i);
        if byte & 0x80 == 0 {
            return Ok(Some(value));
        }
    }
    Ok(None)
}

/// A writer that computes the CRC-32 of everything written through it.
pub struct HashingWriter<W> {
    inner: W,
    hasher: crc32fast::Hasher,
}

impl<W: Write> HashingWriter<W> {
    /// Wraps `inner`, with the checksum of nothing.
    pub fn new(inner: W) -> Self {
        HashingWriter {
            inner,
            hasher: crc32fast::Hasher::new(),
        }
    }

    /// The CRC-32 of every byte written so far.
    pub fn checksum(&self) -> u32 {
        self.hasher.clone().finalize()
    }

    /// The wrapped writer.
    pub fn into_inner(self) -> W {
        self.inner
    }
}

impl<W: Write> Write for HashingWriter<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hasher.update(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(bytes: &[u8]) -> Option<u128> {
        let mut it = bytes.iter();
        read_varint(|| it.next().copied().ok_or(())).unwrap()
    }

    #[test]
    fn varints_have_the_documented_bytes_and_round_trip_at_the_extremes() {
        // 300 = 0b10_0101100: low seven bits first with the continuation bit, then 0b10
        let mut bytes = Vec::new();
        push_varint(&mut bytes, 300);
        assert_eq!(bytes, [0xac, 0x02]);
        assert_eq!((zigzag(0), zigzag(-1), zigzag(1), zigzag(-2)), (0, 1, 2, 3));
        for v in [
            0i128,
            1,
            -1,
            63,
            -64,
            64,
            i64::MAX as i128,
            i128::MAX,
            i128::MIN,
        ] {
            let mut bytes = Vec::new();
            push_varint(&mut bytes, zigzag(v));
            assert!(bytes.len() <= MAX_VARINT_BYTES);
            assert_eq!(read(&bytes).map(unzigzag), Some(v));
        }
        let mut longest = Vec::new();
        push_varint(&mut longest, u128::MAX);
        assert_eq!(longest.len(), MAX_VARINT_BYTES);
        assert_eq!(*longest.last().unwrap(), 0b11);
        // a 19th byte with bits beyond 128, and 19 bytes that all continue, are over-long
        longest[MAX_VARINT_BYTES - 1] = 0b111;
        assert_eq!(read(&longest), None);
        assert_eq!(read(&[0xff; 20]), None);
        // a short input is the source's own error
        let mut it = [0x80u8].iter();
        assert_eq!(
            read_varint(|| it.next().copied().ok_or("short")),
            Err("short")
        );
    }

    #[test]
    fn the_hashing_writer_checksums_what_passes_through() {
        let mut out = HashingWriter::new(Vec::new());
        out.write_all(b"123456789").unwrap();
        // the CRC-32 (IEEE) check value
        assert_eq!(out.checksum(), 0xcbf4_3926);
        assert_eq!(out.into_inner(), b"123456789");
    }
}
