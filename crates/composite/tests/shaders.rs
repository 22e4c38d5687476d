//! Every WGSL module of the crate parses and validates with naga (no adapter needed).

#[test]
fn every_shader_validates() {
    for (name, source) in shafts_composite::shader_sources() {
        if let Err(e) = shafts_gpu::validate_wgsl(&source) {
            panic!("{name}.wgsl does not validate:\n{e}");
        }
    }
}
