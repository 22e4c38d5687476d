//! The IES LM-63 reader and its conversion to maps: any input gives a profile or an error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use shafts_scene::ies::IesProfile;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(profile) = IesProfile::from_bytes(data, Path::new("fuzz.ies")) {
        let spot = profile.to_spot_map(0.6, 8);
        assert!(spot.peak_candela.is_finite() && spot.peak_candela >= 0.0);
        assert!(spot.map.max_value() <= 1.0 + 1e-6);
        let _ = profile.to_latlong_map(4);
    }
});
