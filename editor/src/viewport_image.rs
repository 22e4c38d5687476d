//! The viewport's image: the renderer's display texture drawn into egui's render pass by a paint callback, as an
//! opaque copy of its pixels. egui's own image primitive blends, and dithers every pixel it draws, which costs
//! about 17 ms a frame at 960×550 on lavapipe (`docs/benchmarks.md`, "The editor while dragging").
//!
//! The texture is read through the view whose encoding matches egui's target, so that its bytes arrive there as
//! they are: the linear-format view into a linear target, the sRGB view into an sRGB one (decoded, then encoded
//! again). The pipeline draws one sample per pixel and no depth, as egui's render pass has (eframe's default
//! options: no multisampling, no depth buffer).

const SHADER: &str = include_str!("viewport_image.wgsl");

/// The pass's WGSL: the composite passes' full-screen triangle and the copy.
pub fn shader_source() -> String {
    shafts_gpu::compose_wgsl(&[shafts_composite::FULLSCREEN_WGSL, SHADER])
}

/// The pipeline for egui's target format, and what each display texture is bound with.
#[derive(Debug)]
pub struct ViewportImagePass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    target_format: wgpu::TextureFormat,
}

impl ViewportImagePass {
    /// The pass drawing into egui's `target_format`.
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("viewport image"),
            entries: &[
                shafts_gpu::filterable_texture_entry(0, wgpu::ShaderStages::FRAGMENT),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("viewport image"),
            source: wgpu::ShaderSource::Wgsl(shader_source().into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("viewport image"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("viewport image"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_fullscreen"),
                buffers: &[],
                compilation_options: Default::default(),
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_image"),
                targets: &[Some(wgpu::ColorTargetState {
                    format: target_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
                compilation_options: Default::default(),
            }),
            multiview_mask: None,
            cache: None,
        });
        // Linear filtering, as egui's image of a native texture had: exact where the image and the viewport have
        // the same size, smooth for the frame or two of a resize before the renderer catches up.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("viewport image"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Self { pipeline, layout, sampler, target_format }
    }

    /// The bind group reading `texture`, the renderer's display target, through the view that matches the target's
    /// encoding (the display target allows both its sRGB format and the linear one).
    pub fn bind(&self, device: &wgpu::Device, texture: &wgpu::Texture) -> wgpu::BindGroup {
        let format = if self.target_format.is_srgb() {
            texture.format().add_srgb_suffix()
        } else {
            texture.format().remove_srgb_suffix()
        };
        let view = texture.create_view(&wgpu::TextureViewDescriptor { format: Some(format), ..Default::default() });
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("viewport image"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.sampler) },
            ],
        })
    }

    /// The paint callback that draws the texture of `group` ([`Self::bind`]) over `rect`.
    pub fn callback(&self, rect: egui::Rect, group: &wgpu::BindGroup) -> egui::PaintCallback {
        egui_wgpu::Callback::new_paint_callback(
            rect,
            ViewportImage { pipeline: self.pipeline.clone(), group: group.clone() },
        )
    }
}

/// One frame's draw of the image.
struct ViewportImage {
    pipeline: wgpu::RenderPipeline,
    group: wgpu::BindGroup,
}

impl egui_wgpu::CallbackTrait for ViewportImage {
    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        _resources: &egui_wgpu::CallbackResources,
    ) {
        render_pass.set_pipeline(&self.pipeline);
        render_pass.set_bind_group(0, &self.group, &[]);
        render_pass.draw(0..3, 0..1);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_shader_validates() {
        assert_eq!(shafts_gpu::validate_wgsl(&super::shader_source()), Ok(()));
    }
}
