//! A `File` read in slices from Rust: the worker passes `read_slice(offset, length)`, which answers
//! synchronously (`FileReaderSync`), so the native readers stream the file unchanged (with seeks,
//! which LAS and E57 need).

use js_sys::{Function, Uint8Array};
use std::io::{BufRead, Read, Seek, SeekFrom};
use wasm_bindgen::{JsCast, JsValue};

/// Bytes fetched from JS per call: large enough that the calls cost nothing, small next to the cloud.
const SLICE_BYTES: usize = 16 << 20;

pub struct JsFile {
    read_slice: Function,
    size: u64,
    /// File offset of `buf[0]`.
    buf_start: u64,
    buf: Vec<u8>,
    pos: usize,
}

impl JsFile {
    pub fn new(read_slice: Function, size: u64) -> JsFile {
        JsFile {
            read_slice,
            size,
            buf_start: 0,
            buf: Vec::new(),
            pos: 0,
        }
    }
}

impl Read for JsFile {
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

impl BufRead for JsFile {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.pos == self.buf.len() {
            let start = self.buf_start + self.buf.len() as u64;
            let len = (self.size.saturating_sub(start)).min(SLICE_BYTES as u64);
            self.buf_start = start;
            self.pos = 0;
            self.buf.clear();
            if len > 0 {
                let bytes = self
                    .read_slice
                    .call2(
                        &JsValue::NULL,
                        &JsValue::from_f64(start as f64),
                        &JsValue::from_f64(len as f64),
                    )
                    .map_err(|e| {
                        std::io::Error::other(format!("the browser could not read the file: {e:?}"))
                    })?;
                // The worker hands a view of the slice it read: copied once, into `buf`.
                let bytes: Uint8Array = bytes.dyn_into().map_err(|v| {
                    std::io::Error::other(format!("the browser read no bytes: {v:?}"))
                })?;
                self.buf.resize(bytes.length() as usize, 0);
                bytes.copy_to(&mut self.buf);
            }
        }
        Ok(&self.buf[self.pos..])
    }

    fn consume(&mut self, amount: usize) {
        self.pos = (self.pos + amount).min(self.buf.len());
    }
}

impl Seek for JsFile {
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

/// The `las` reader asks for `Send + Sync` sources.
pub struct WorkerFile(pub JsFile);

// SAFETY: a `WorkerFile` is created, used and dropped inside one call on the worker's own thread.
// Reading is synchronous, and every reader reads its source on the calling thread: what goes to
// the rayon pool (LAZ chunks, blocks of PLY and LAS records) is bytes already read. So the JS
// function in it is never touched from another thread.
#[allow(unsafe_code)]
unsafe impl Send for WorkerFile {}
// SAFETY: as for `Send` just above: one thread only.
#[allow(unsafe_code)]
unsafe impl Sync for WorkerFile {}

impl Read for WorkerFile {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        self.0.read(out)
    }
}

impl Seek for WorkerFile {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.0.seek(to)
    }
}
