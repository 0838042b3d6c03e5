//! Panics in tankseg's wasm modules: the compute worker's (`tankseg-wasm`) and the page's
//! (`tankseg-page`, on the main thread). A wasm panic aborts: the call under way throws an opaque
//! `RuntimeError: unreachable`, and the module is left as the abort found it (an object in use
//! stays borrowed), so it is not used again; in the threaded build a panic on a pool thread
//! would leave the job unfinished for ever. The hook keeps the first panic's message for the JS
//! to ask for and report: the worker is then restarted, the page asks to be reloaded.
//!
//! Running out of memory is no panic: the allocation failure aborts at once. With
//! `alloc-error-hook` (nightly: the threaded build) an allocation-error hook records the failed
//! size first, so a pool thread that ran out of memory is reported too instead of leaving the job
//! hanging; elsewhere the call throws and the JS says what that most likely means.

#![cfg_attr(feature = "alloc-error-hook", feature(alloc_error_hook))]

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use wasm_bindgen::prelude::*;

static MESSAGE: Mutex<Option<String>> = Mutex::new(None);
/// Size of the allocation that failed (0: none). An atomic: the hook must not allocate.
static FAILED_ALLOCATION: AtomicUsize = AtomicUsize::new(0);

/// Installs the hooks (a module's start function calls it).
pub fn install() {
    std::panic::set_hook(Box::new(|info| {
        let text = info.to_string();
        console_error(&text);
        if let Ok(mut m) = MESSAGE.lock() {
            m.get_or_insert(text);
        }
    }));
    #[cfg(feature = "alloc-error-hook")]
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

/// Tests the panic path from the page (the browser tests call it).
#[wasm_bindgen]
pub fn panic_for_test() {
    panic!("test panic requested by the page");
}

#[wasm_bindgen]
extern "C" {
    #[wasm_bindgen(js_namespace = console, js_name = error)]
    fn console_error(s: &str);
}
