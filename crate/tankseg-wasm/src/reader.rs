//! A `File` read in slices from Rust: the worker passes `read_slice(offset, length)`, which answers
//! synchronously (`FileReaderSync`), so the native PLY reader streams the file unchanged.

use js_sys::{Function, Uint8Array};
use std::io::{BufRead, Read};
use wasm_bindgen::JsValue;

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
                let bytes = Uint8Array::new(&bytes);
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
