//! The device helpers on a real adapter (lavapipe in CI). Without an adapter these tests fail, naming the package
//! to install; they never pass silently.

use shafts_gpu::{GpuContext, GpuError, SOFTWARE_ADAPTER_PACKAGE};

fn gpu() -> GpuContext {
    GpuContext::headless().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
}

#[test]
fn the_no_adapter_error_names_the_package() {
    let e = GpuError::NoAdapter { backends: "VULKAN".into() };
    assert!(e.to_string().contains(SOFTWARE_ADAPTER_PACKAGE));
}

#[test]
fn clears_read_back_exactly() {
    let gpu = gpu();
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d { width: 67, height: 3, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: None,
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color { r: 0.25, g: 1e-7, b: 3e4, a: 1.0 }),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    gpu.queue.submit([encoder.finish()]);
    let pixels = shafts_gpu::read_rgba32f(&gpu.device, &gpu.queue, &texture).unwrap();
    assert_eq!(pixels.len(), 67 * 3);
    assert!(pixels.iter().all(|p| *p == [0.25, 1e-7, 3e4, 1.0]), "{:?}", pixels[0]);
}

#[test]
fn oversized_textures_are_errors_not_panics() {
    let gpu = gpu();
    let limit = gpu.device.limits().max_texture_dimension_2d;
    assert!(matches!(gpu.check_texture_size(limit + 1, 1), Err(GpuError::OverLimit { .. })));
    let result = gpu.capture("an oversized texture", || {
        gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: limit + 1, height: 1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
    });
    assert!(matches!(result, Err(GpuError::Validation { .. })), "{result:?}");
}

#[test]
fn reports_the_adapter() {
    let gpu = gpu();
    let summary = gpu.adapter_summary();
    eprintln!("adapter: {summary}; features: {:?}", gpu.device.features());
    assert!(!gpu.info.name.is_empty());
}
