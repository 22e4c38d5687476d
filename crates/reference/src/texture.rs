//! Base-colour and emissive textures, decoded to linear f64 and filtered as the GPU's sampler filters them.

use glam::{DVec2, DVec3};

/// A base-colour texture decoded to linear f64.
#[derive(Clone, Debug)]
pub(crate) struct LinearTexture {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) texels: Vec<DVec3>,
}

impl LinearTexture {
    pub(crate) fn new(texture: &shafts_scene::gltf::Texture) -> Self {
        let decode = |c: u8| shafts_model::display::srgb_decode(f64::from(c) / 255.0);
        let texels = texture
            .rgba8
            .chunks_exact(4)
            .map(|p| DVec3::new(decode(p[0]), decode(p[1]), decode(p[2])))
            .collect::<Vec<_>>();
        let (width, height) = (texture.width.max(1) as usize, texture.height.max(1) as usize);
        let texels = if texels.len() == width * height { texels } else { vec![DVec3::ONE; width * height] };
        Self { width, height, texels }
    }

    /// Bilinear, repeating, texel centres at (i + ½)/size: the GPU's linear sampler on one mip level.
    pub(crate) fn sample(&self, uv: DVec2) -> DVec3 {
        let x = uv.x * self.width as f64 - 0.5;
        let y = uv.y * self.height as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |i: f64, j: f64| {
            let i = (i as i64).rem_euclid(self.width as i64) as usize;
            let j = (j as i64).rem_euclid(self.height as i64) as usize;
            self.texels[j * self.width + i]
        };
        let top = texel(x0, y0).lerp(texel(x0 + 1.0, y0), fx);
        let bottom = texel(x0, y0 + 1.0).lerp(texel(x0 + 1.0, y0 + 1.0), fx);
        top.lerp(bottom, fy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textures_filter_bilinearly_and_repeat() {
        let t = LinearTexture { width: 2, height: 1, texels: vec![DVec3::ZERO, DVec3::ONE] };
        assert!((t.sample(DVec2::new(0.25, 0.5)) - DVec3::ZERO).length() < 1e-12);
        assert!((t.sample(DVec2::new(0.75, 0.5)) - DVec3::ONE).length() < 1e-12);
        assert!((t.sample(DVec2::new(0.5, 0.5)) - DVec3::splat(0.5)).length() < 1e-12);
        // u = 0 lies halfway between the last texel (repeated) and the first.
        assert!((t.sample(DVec2::new(0.0, 0.5)) - DVec3::splat(0.5)).length() < 1e-12);
        assert!((t.sample(DVec2::new(1.25, 0.5)) - DVec3::ZERO).length() < 1e-12);
    }
}
