//! The Mitsuba XML loader on arbitrary text: it must answer with a scene or an error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let opts = caustica::scene::build::LoadOptions { max_memory: Some(256 << 20), ..Default::default() };
        let _ = caustica::session::Session::load_str(text, std::path::Path::new("/nonexistent/fuzz.xml"), &opts);
    }
});
