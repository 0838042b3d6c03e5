//! A source read in slices: how the page reads a `File` (its worker asks the browser for one slice
//! at a time, synchronously), written against [`Slices`] so that the same buffering and seeking is
//! tested natively, every reader across slice boundaries.

use std::io::{BufRead, Read, Seek, SeekFrom};

/// Bytes the page asks the browser for per call: large enough that the calls cost nothing, small
/// next to the cloud.
pub const PAGE_SLICE_BYTES: usize = 16 << 20;

/// Where the slices come from: in the page the browser's `File`, in the tests memory.
pub trait Slices {
    /// Replaces `into` with bytes `start .. start + len` of the source (`len` bytes are there).
    fn read_slice(&mut self, start: u64, len: usize, into: &mut Vec<u8>) -> std::io::Result<()>;
}

/// A source of `size` bytes read `slice_bytes` at a time, with the seeks LAS and E57 need.
pub struct Sliced<S> {
    slices: S,
    size: u64,
    slice_bytes: usize,
    /// Source offset of `buf[0]`.
    buf_start: u64,
    buf: Vec<u8>,
    pos: usize,
}

impl<S: Slices> Sliced<S> {
    pub fn new(slices: S, size: u64, slice_bytes: usize) -> Sliced<S> {
        Sliced {
            slices,
            size,
            slice_bytes: slice_bytes.max(1),
            buf_start: 0,
            buf: Vec::new(),
            pos: 0,
        }
    }
}

impl<S: Slices> Read for Sliced<S> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let n = {
            let available = self.fill_buf()?;
            let n = available.len().min(out.len());
            out[..n].copy_from_slice(&available[..n]);
            n
        };
        self.consume(n);
        Ok(n)
    }
}

impl<S: Slices> BufRead for Sliced<S> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.pos == self.buf.len() {
            let start = self.buf_start + self.buf.len() as u64;
            let len = self.size.saturating_sub(start).min(self.slice_bytes as u64) as usize;
            self.buf_start = start;
            self.pos = 0;
            self.buf.clear();
            if len > 0 {
                self.slices.read_slice(start, len, &mut self.buf)?;
            }
        }
        Ok(&self.buf[self.pos..])
    }

    fn consume(&mut self, amount: usize) {
        self.pos = (self.pos + amount).min(self.buf.len());
    }
}

impl<S: Slices> Seek for Sliced<S> {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        let here = self.buf_start + self.pos as u64;
        let target = match to {
            SeekFrom::Start(p) => Some(p),
            SeekFrom::Current(d) => here.checked_add_signed(d),
            SeekFrom::End(d) => self.size.checked_add_signed(d),
        }
        .ok_or_else(|| {
            std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "seek before the start of the file",
            )
        })?;
        let buffered = self.buf_start..self.buf_start + self.buf.len() as u64;
        if buffered.contains(&target) {
            self.pos = (target - self.buf_start) as usize;
        } else {
            self.buf_start = target;
            self.buf.clear();
            self.pos = 0;
        }
        Ok(target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{read, write_path, Budget};
    use glam::DVec3;

    struct Memory(Vec<u8>);

    impl Slices for Memory {
        fn read_slice(
            &mut self,
            start: u64,
            len: usize,
            into: &mut Vec<u8>,
        ) -> std::io::Result<()> {
            into.extend_from_slice(&self.0[start as usize..start as usize + len]);
            Ok(())
        }
    }

    /// Every format read in slices gives what it gives read whole: slices of an odd few KiB cross
    /// records, lines, LAZ chunks and E57 pages everywhere; and a PLY above 16 MiB read in the
    /// page's own slices.
    #[test]
    fn every_format_reads_the_same_across_slices() {
        let dir = std::env::temp_dir().join(format!("tankseg-sliced-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cloud_of = |n: usize| -> Vec<DVec3> {
            (0..n)
                .map(|i| {
                    let f = |k: f64| (i as f64 * k).fract() * 20.0;
                    DVec3::new(
                        512_000.0 + f(0.618_034),
                        6_100_000.0 + f(0.414_214),
                        f(0.732_051),
                    )
                })
                .collect()
        };
        let small = cloud_of(60_000);
        let mut cases: Vec<(String, usize)> = ["ply", "las", "laz", "e57", "pcd", "xyz"]
            .iter()
            .flat_map(|ext| [(ext.to_string(), 4_099), (ext.to_string(), 65_539)])
            .collect();
        cases.push(("big.ply".into(), PAGE_SLICE_BYTES));
        for (name, slice) in cases {
            let points = if name == "big.ply" {
                cloud_of(1_500_000)
            } else {
                small.clone()
            };
            let path = dir.join(format!("points.{name}"));
            write_path(&path, &points).unwrap();
            let bytes = std::fs::read(&path).unwrap();
            let len = bytes.len() as u64;
            assert!(
                len > 2 * slice as u64,
                "{name}: {len} bytes hold no slice boundary"
            );
            let whole = crate::read_bytes(&bytes, &name).unwrap();
            let sliced = read(
                Sliced::new(Memory(bytes), len, slice),
                len,
                &name,
                &Budget::default(),
                &mut |_, _| {},
            )
            .unwrap_or_else(|e| panic!("{name} in slices of {slice}: {e}"));
            assert_eq!(sliced.offset, whole.offset, "{name}");
            assert_eq!(sliced.points, whole.points, "{name} in slices of {slice}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn seeks_within_and_beyond_the_slice() {
        let data: Vec<u8> = (0..=255).collect();
        let mut s = Sliced::new(Memory(data.clone()), 256, 10);
        let mut b = [0u8; 4];
        s.seek(SeekFrom::Start(8)).unwrap();
        s.read_exact(&mut b).unwrap();
        assert_eq!(b, [8, 9, 10, 11]);
        s.seek(SeekFrom::Current(-3)).unwrap();
        s.read_exact(&mut b).unwrap();
        assert_eq!(b, [9, 10, 11, 12]);
        s.seek(SeekFrom::End(-2)).unwrap();
        let mut rest = Vec::new();
        s.read_to_end(&mut rest).unwrap();
        assert_eq!(rest, [254, 255]);
        assert!(s.seek(SeekFrom::Current(-1000)).is_err());
    }
}
