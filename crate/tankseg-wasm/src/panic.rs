//! Panics in the browser. A wasm panic aborts: the worker's call throws an opaque
//! `RuntimeError: unreachable`, and in the threaded build a panic on a pool thread would leave the
//! job unfinished for ever. The hook keeps the panic's message; the worker asks for it, reports it
//! in the page and is restarted (a module that aborted is not used again).

use std::sync::Mutex;
use wasm_bindgen::prelude::*;

static MESSAGE: Mutex<Option<String>> = Mutex::new(None);

pub fn install() {
    std::panic::set_hook(Box::new(|info| {
        let text = info.to_string();
        web_sys_console_error(&text);
        if let Ok(mut m) = MESSAGE.lock() {
            m.get_or_insert(text);
        }
    }));
}

/// The first panic's message, if any thread panicked.
#[wasm_bindgen]
pub fn take_panic_message() -> Option<String> {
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
    fn web_sys_console_error(s: &str);
}
