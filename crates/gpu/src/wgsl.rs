//! WGSL composition and validation.

/// Joins WGSL fragments into one module. WGSL has no `#include`; passes that share code (the shading model, the
/// shadow lookup) list the files they need, each embedded with `include_str!` beside its pass.
pub fn compose_wgsl(parts: &[&str]) -> String {
    parts.join("\n")
}

/// Parses and validates a WGSL module with naga, the shader compiler wgpu uses, returning a readable error.
pub fn validate_wgsl(source: &str) -> Result<(), String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .map_err(|e| e.emit_to_string(source))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_reports_errors() {
        assert!(validate_wgsl("@fragment fn main() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }").is_ok());
        let err = validate_wgsl("fn f() -> f32 { return x; }").unwrap_err();
        assert!(err.contains('x'), "{err}");
    }
}
