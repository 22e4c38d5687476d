//! The RON scene loader: any input gives a scene or an error, and a scene that parses survives a save round trip.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shafts_scene::{check_source, parse_unchecked, to_ron_string};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let file = Path::new("fuzz.ron");
    let _ = check_source(text, file);
    if let Ok(scene) = parse_unchecked(text, file) {
        let saved = to_ron_string(&scene).expect("a parsed scene serialises");
        let again = parse_unchecked(&saved, file).expect("a saved scene parses");
        assert_eq!(to_ron_string(&again).expect("serialises"), saved, "the round trip changed the scene");
    }
});
