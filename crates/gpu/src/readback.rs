//! Copying textures and buffers back to the CPU.

use crate::GpuError;

/// Reads an `Rgba32Float` texture's first mip level as RGBA pixels, row by row from the top.
pub fn read_rgba32f(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<Vec<[f32; 4]>, GpuError> {
    let bytes = read_texture(device, queue, texture, TextureRegion::default(), 16, wgpu::TextureAspect::All)?;
    Ok(bytemuck::cast_slice::<u8, [f32; 4]>(&bytes).to_vec())
}

/// Reads an HDR texture, `Rgba32Float` or `Rgba16Float`, as RGBA f32 pixels.
pub fn read_rgba32f_or_16f(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<Vec<[f32; 4]>, GpuError> {
    match texture.format() {
        wgpu::TextureFormat::Rgba16Float => {
            let bytes = read_texture(device, queue, texture, TextureRegion::default(), 8, wgpu::TextureAspect::All)?;
            Ok(bytemuck::cast_slice::<u8, [half::f16; 4]>(&bytes).iter().map(|p| p.map(half::f16::to_f32)).collect())
        }
        _ => read_rgba32f(device, queue, texture),
    }
}

/// Reads an 8-bit RGBA texture (`Rgba8Unorm` or `Rgba8UnormSrgb`), as stored.
pub fn read_rgba8(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<Vec<[u8; 4]>, GpuError> {
    let bytes = read_texture(device, queue, texture, TextureRegion::default(), 4, wgpu::TextureAspect::All)?;
    Ok(bytemuck::cast_slice::<u8, [u8; 4]>(&bytes).to_vec())
}

/// Reads a `Depth32Float` texture (layer 0).
pub fn read_depth32(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture) -> Result<Vec<f32>, GpuError> {
    read_depth32_layer(device, queue, texture, 0)
}

/// Reads one layer of a `Depth32Float` texture array, row by row from the top.
pub fn read_depth32_layer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    layer: u32,
) -> Result<Vec<f32>, GpuError> {
    let bytes =
        read_texture(device, queue, texture, TextureRegion { mip_level: 0, layer }, 4, wgpu::TextureAspect::DepthOnly)?;
    Ok(bytemuck::cast_slice::<u8, f32>(&bytes).to_vec())
}

/// Reads one mip level of an `Rg32Float` texture (layer 0), row by row from the top.
pub fn read_rg32f(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    mip_level: u32,
) -> Result<Vec<[f32; 2]>, GpuError> {
    let bytes =
        read_texture(device, queue, texture, TextureRegion { mip_level, layer: 0 }, 8, wgpu::TextureAspect::All)?;
    Ok(bytemuck::cast_slice::<u8, [f32; 2]>(&bytes).to_vec())
}

/// One mip level of one array layer.
#[derive(Clone, Copy, Debug, Default)]
struct TextureRegion {
    mip_level: u32,
    layer: u32,
}

fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    TextureRegion { mip_level, layer }: TextureRegion,
    texel_bytes: u32,
    aspect: wgpu::TextureAspect,
) -> Result<Vec<u8>, GpuError> {
    let (width, height) = ((texture.width() >> mip_level).max(1), (texture.height() >> mip_level).max(1));
    let row = width * texel_bytes;
    let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = crate::capture(device, "allocating a readback buffer", || {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        })
    })?;
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
    crate::capture(device, "copying a texture for readback", || {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo { texture, mip_level, origin: wgpu::Origin3d { x: 0, y: 0, z: layer }, aspect },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        );
    })?;
    queue.submit([encoder.finish()]);
    let mapped = map_read(device, &buffer)?;
    let mut out = Vec::with_capacity((row * height) as usize);
    for y in 0..height as usize {
        let start = y * padded as usize;
        out.extend_from_slice(&mapped[start..start + row as usize]);
    }
    Ok(out)
}

/// The whole of a buffer created with `COPY_SRC` usage (a compute pass's storage output, say), as bytes.
pub fn read_buffer(device: &wgpu::Device, queue: &wgpu::Queue, source: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
    let staging = crate::capture(device, "allocating a readback buffer", || {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: source.size(),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        })
    })?;
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
    encoder.copy_buffer_to_buffer(source, 0, &staging, 0, source.size());
    queue.submit([encoder.finish()]);
    map_read(device, &staging)
}

/// Waits for the GPU, maps a `MAP_READ` buffer and copies it out.
fn map_read(device: &wgpu::Device, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
    let slice = buffer.slice(..);
    let (sender, receiver) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |result| {
        let _ = sender.send(result);
    });
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Readback(e.to_string()))?;
    receiver.recv().map_err(|e| GpuError::Readback(e.to_string()))?.map_err(|e| GpuError::Readback(e.to_string()))?;
    let out = slice.get_mapped_range().map_err(|e| GpuError::Readback(e.to_string()))?.to_vec();
    buffer.unmap();
    Ok(out)
}
