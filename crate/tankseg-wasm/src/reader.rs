//! A `File` read in slices from Rust: the worker passes `read_slice(offset, length)`, which answers
//! synchronously (`FileReaderSync`), so the native readers stream the file unchanged, through
//! `tankseg_formats::sliced` (its buffering and seeks tested natively).

use js_sys::{Function, Uint8Array};
use std::io::{Read, Seek, SeekFrom};
use tankseg_formats::sliced::{Sliced, Slices, PAGE_SLICE_BYTES};
use wasm_bindgen::{JsCast, JsValue};

/// The worker's `read_slice(offset, length)`: a view of the bytes it read, copied once.
pub struct JsSlices(pub Function);

impl Slices for JsSlices {
    fn read_slice(&mut self, start: u64, len: usize, into: &mut Vec<u8>) -> std::io::Result<()> {
        let bytes = self
            .0
            .call2(
                &JsValue::NULL,
                &JsValue::from_f64(start as f64),
                &JsValue::from_f64(len as f64),
            )
            .map_err(|e| {
                std::io::Error::other(format!("the browser could not read the file: {e:?}"))
            })?;
        let bytes: Uint8Array = bytes
            .dyn_into()
            .map_err(|v| std::io::Error::other(format!("the browser read no bytes: {v:?}")))?;
        into.resize(bytes.length() as usize, 0);
        bytes.copy_to(into);
        Ok(())
    }
}

/// A `File` of `size` bytes, read in the page's slices.
pub fn js_file(read_slice: Function, size: u64) -> Sliced<JsSlices> {
    Sliced::new(JsSlices(read_slice), size, PAGE_SLICE_BYTES)
}

/// The `las` reader asks for `Send + Sync` sources.
pub struct WorkerFile(pub Sliced<JsSlices>);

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
