#![no_main]

#[path = "../entries.rs"]
mod entries;

// libfuzzer-sys installs a panic hook that aborts at once, even on a panic the code
// under test catches. The glTF loader deliberately catches one (the mikktspace crate
// can panic on degenerate geometry; src/scene/gltf.rs, `mikk_tangents`), so this
// target restores the default hook: a caught panic is then no find, while a panic
// that escapes the loader still aborts (libfuzzer-sys's catch_unwind around each
// input) and is reported as a crash.
libfuzzer_sys::fuzz_target!(
    init: {
        let _aborting_hook = std::panic::take_hook();
    },
    |data: &[u8]| entries::gltf(data)
);
