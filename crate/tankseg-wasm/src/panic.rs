//! Panics in the browser. A wasm panic aborts: the worker's call throws an opaque
//! `RuntimeError: unreachable`, and in the threaded build a panic on a pool thread would leave the
//! job unfinished for ever. The hook keeps the panic's message; the worker asks for it, reports it
//! in the page and is restarted (a module that aborted is not used again).
//!
//! Running out of memory is no panic: the allocation failure aborts at once. In the threaded build
//! (nightly) an allocation-error hook records the failed size first, so a pool thread that ran
//! out of memory is reported too instead of leaving the job hanging; in the one-thread build the
//! worker's call throws and the worker says what that most likely means.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use wasm_bindgen::prelude::*;

static MESSAGE: Mutex<Option<String>> = Mutex::new(None);
/// Size of the allocation that failed (0: none). An atomic: the hook must not allocate.
static FAILED_ALLOCATION: AtomicUsize = AtomicUsize::new(0);

pub fn install() {
    std::panic::set_hook(Box::new(|info| {
        let text = info.to_string();
        web_sys_console_error(&text);
        if let Ok(mut m) = MESSAGE.lock() {
            m.get_or_insert(text);
        }
    }));
    #[cfg(feature = "threads")]
    std::alloc::set_alloc_error_hook(|layout| {
        FAILED_ALLOCATION.store(layout.size().max(1), Ordering::SeqCst);
    });
}

/// The first panic's message, or the out-of-memory report, if any thread failed.
#[wasm_bindgen]
pub fn take_panic_message() -> Option<String> {
    let failed = FAILED_ALLOCATION.swap(0, Ordering::SeqCst);
    if failed > 0 {
        return Some(format!(
            "the browser ran out of memory for this scan (an allocation of {:.0} MB failed); \
             try a smaller scan or a browser with more memory",
            failed as f64 / 1e6
        ));
    }
    MESSAGE.lock().ok().and_then(|mut m| m.take())
}

/// Tests the out-of-memory path from the page: an allocation failure on a pool thread (threaded
/// build) or on the worker's own thread.
#[wasm_bindgen]
pub fn out_of_memory_for_test() {
    let fail =
        || std::alloc::handle_alloc_error(std::alloc::Layout::from_size_align(3 << 29, 8).unwrap());
    #[cfg(feature = "threads")]
    rayon::spawn(fail);
    #[cfg(not(feature = "threads"))]
    fail();
}

/// Tests the panic path from the page (the browser tests call it).
#[wasm_bindgen]
pub fn panic_for_test() {
    panic!("test panic requested by the page");
}

#[wasm_bindgen]
extern "C" {
    #[wasm_bindgen(js_namespace = console, js_name = error)]
    fn web_sys_console_error(s: &str);
}
