//! The embedded scenes: the default one (the stage lit by one spot light), opened when the editor starts without a
//! scene so that the main command works from any directory, and the other samples of `shafts_scene::embedded`.

use crate::document::{Document, Source};
use shafts_scene::embedded;
use std::path::PathBuf;

/// A document on the embedded scene `name` (`default`, `figure6a`, …), whose relative references resolve among
/// the embedded assets; `None` when there is no such scene or it does not parse.
pub fn sample(name: &str) -> Option<Document> {
    let path = PathBuf::from(embedded::scene_path(name));
    let bytes = embedded::FILES.iter().find(|(p, _)| path.to_str() == Some(p)).map(|(_, b)| *b)?;
    let scene = shafts_scene::parse(std::str::from_utf8(bytes).ok()?, &path).ok()?;
    let mut doc = Document::new(scene, Vec::new(), None);
    doc.unsaved_base = path;
    doc.source = Source::Embedded;
    doc.maps.clear();
    doc.sync_maps();
    doc.mark_clean();
    Some(doc)
}

/// A document on the embedded default scene. The embedded scene is valid (a test checks it); were it not, the
/// document would be an empty scene.
pub fn document() -> Document {
    sample("default").unwrap_or_else(|| Document::new(shafts_scene::Scene::default(), Vec::new(), None))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_default_scene_loads_with_its_assets() {
        let doc = document();
        assert!(!doc.scene.lights.is_empty(), "the default scene has lights");
        assert!(!doc.scene.geometry.is_empty(), "and geometry");
        assert!(doc.maps.iter().all(|m| m.error.is_none()), "{:?}", doc.maps);
        assert!(doc.maps[0].pixels.is_some(), "its map is read from the embedded assets");
        let (loaded, _) = shafts_scene::load_scene(
            doc.scene.clone(),
            Path::new(&embedded::scene_path("default")),
            &embedded::Embedded,
            &shafts_scene::LoadOptions::default(),
        )
        .expect("the embedded scene loads");
        assert!(loaded.triangle_count() > 0);
        assert!(!doc.is_dirty());
    }

    #[test]
    fn every_sample_opens() {
        for name in embedded::scene_names() {
            let doc = sample(name).unwrap_or_else(|| panic!("sample {name}"));
            assert!(doc.maps.iter().all(|m| m.error.is_none()), "{name}: {:?}", doc.maps);
        }
        assert!(sample("no-such-scene").is_none());
    }
}
