//! The ply loader on arbitrary bytes: it may refuse them, never panic, hang or run out of memory.
#![no_main]

use libfuzzer_sys::fuzz_target;
use vsao::scene::{Format, Scene};

fuzz_target!(|data: &[u8]| {
    let _ = Scene::from_bytes(Format::Ply, data, "fuzz.ply");
});
