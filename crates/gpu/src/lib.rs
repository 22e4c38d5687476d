#![doc = include_str!("../README.md")]

mod mesh;
mod readback;
mod timer;
mod wgsl;

pub use mesh::{GpuMesh, MeshBounds, MeshVertex};
pub use readback::{
    read_buffer, read_depth32, read_depth32_layer, read_rg32f, read_rgba8, read_rgba32f, read_rgba32f_or_16f,
};
pub use timer::{PassTimer, PassTiming};
pub use wgsl::{compose_wgsl, validate_wgsl};

use std::fmt;

/// The Debian package that provides a software Vulkan adapter (Mesa's lavapipe).
pub const SOFTWARE_ADAPTER_PACKAGE: &str = "mesa-vulkan-drivers";

/// Errors from the GPU: none of them panics.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GpuError {
    /// No adapter could be found.
    #[error(
        "no GPU adapter found (tried {backends}). On a machine without a GPU install Mesa's software Vulkan driver, \
         lavapipe: `apt-get install {SOFTWARE_ADAPTER_PACKAGE}`"
    )]
    NoAdapter {
        /// The backends that were tried.
        backends: String,
    },
    /// The adapter refused to create a device.
    #[error("the adapter {adapter} could not create a device: {source}")]
    RequestDevice {
        /// The adapter's name and backend.
        adapter: String,
        /// The cause.
        source: wgpu::RequestDeviceError,
    },
    /// The GPU ran out of memory.
    #[error("the GPU ran out of memory during {during}: {description}")]
    OutOfMemory {
        /// What was being done.
        during: String,
        /// The driver's description.
        description: String,
    },
    /// wgpu rejected a command: a resource over the device's limits, or a bug.
    #[error("the GPU rejected {during}: {description}")]
    Validation {
        /// What was being done.
        during: String,
        /// wgpu's description.
        description: String,
    },
    /// A request exceeds a device limit, found before any GPU call.
    #[error("{what} of {requested} exceeds this device's limit of {limit}")]
    OverLimit {
        /// What was requested.
        what: &'static str,
        /// The requested size.
        requested: u64,
        /// The device's limit.
        limit: u64,
    },
    /// Reading a buffer back failed.
    #[error("reading back from the GPU failed: {0}")]
    Readback(String),
}

/// An adapter, device and queue.
#[derive(Clone)]
pub struct GpuContext {
    /// The adapter's description.
    pub info: wgpu::AdapterInfo,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GpuContext").field("adapter", &self.adapter_summary()).finish_non_exhaustive()
    }
}

impl GpuContext {
    /// Optional features the renderer uses when the adapter has them: GPU timestamps and blendable f32 targets.
    pub const OPTIONAL_FEATURES: wgpu::Features = wgpu::Features::TIMESTAMP_QUERY
        .union(wgpu::Features::FLOAT32_BLENDABLE)
        .union(wgpu::Features::FLOAT32_FILTERABLE);

    /// A device on the best adapter available, with no window: a hardware GPU if there is one, otherwise a
    /// software adapter such as lavapipe. Set `WGPU_BACKEND` (e.g. `vulkan`) or `WGPU_ADAPTER_NAME` to choose.
    pub fn headless() -> Result<Self, GpuError> {
        pollster::block_on(Self::headless_async())
    }

    async fn headless_async() -> Result<Self, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        desc.flags = wgpu::InstanceFlags::from_build_config().with_env();
        let backends = format!("{:?}", desc.backends);
        let instance = wgpu::Instance::new(desc);
        let adapter = match wgpu::util::initialize_adapter_from_env(&instance, None).await {
            Ok(adapter) => adapter,
            Err(_) => {
                let mut options = wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::HighPerformance,
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    apply_limit_buckets: false,
                };
                match instance.request_adapter(&options).await {
                    Ok(adapter) => adapter,
                    Err(_) => {
                        options.force_fallback_adapter = true;
                        instance.request_adapter(&options).await.map_err(|_| GpuError::NoAdapter { backends })?
                    }
                }
            }
        };
        Self::from_adapter(&adapter).await
    }

    /// A device on `adapter`, with the limits the adapter offers and the [`Self::OPTIONAL_FEATURES`] it supports.
    pub async fn from_adapter(adapter: &wgpu::Adapter) -> Result<Self, GpuError> {
        let info = adapter.get_info();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("shafts"),
                required_features: adapter.features() & Self::OPTIONAL_FEATURES,
                required_limits: adapter.limits(),
                ..Default::default()
            })
            .await
            .map_err(|source| GpuError::RequestDevice {
                adapter: format!("{} ({:?})", info.name, info.backend),
                source,
            })?;
        Ok(Self { info, device, queue })
    }

    /// A context around a device made by someone else (the editor's eframe device).
    pub fn from_parts(info: wgpu::AdapterInfo, device: wgpu::Device, queue: wgpu::Queue) -> Self {
        Self { info, device, queue }
    }

    /// "name (backend, device type)", for logs and benchmark tables.
    pub fn adapter_summary(&self) -> String {
        format!(
            "{} ({:?}, {:?}, driver {})",
            self.info.name, self.info.backend, self.info.device_type, self.info.driver_info
        )
    }

    /// Whether the device has GPU timestamp queries.
    pub fn has_timestamps(&self) -> bool {
        self.device.features().contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    /// Runs `f`, turning any validation or out-of-memory error it causes on the device into a [`GpuError`].
    pub fn capture<T>(&self, during: &str, f: impl FnOnce() -> T) -> Result<T, GpuError> {
        capture(&self.device, during, f)
    }

    /// Checks a 2D texture size against the device's limits.
    pub fn check_texture_size(&self, width: u32, height: u32) -> Result<(), GpuError> {
        let limit = self.device.limits().max_texture_dimension_2d;
        for requested in [width, height] {
            if requested > limit {
                return Err(GpuError::OverLimit {
                    what: "a texture dimension",
                    requested: u64::from(requested),
                    limit: u64::from(limit),
                });
            }
        }
        Ok(())
    }
}

/// Runs `f` inside error scopes on `device` and returns the first out-of-memory or validation error as a value.
pub fn capture<T>(device: &wgpu::Device, during: &str, f: impl FnOnce() -> T) -> Result<T, GpuError> {
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let value = f();
    let validation = pollster::block_on(validation.pop());
    let oom = pollster::block_on(oom.pop());
    match (oom, validation) {
        (Some(e), _) => Err(GpuError::OutOfMemory { during: during.to_owned(), description: e.to_string() }),
        (None, Some(e)) => Err(GpuError::Validation { during: during.to_owned(), description: e.to_string() }),
        (None, None) => Ok(value),
    }
}

/// The layout entry of a `texture_2d<f32>` read with `textureLoad` only (a float texture that is not filtered).
pub fn unfilterable_texture_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    texture_2d_entry(binding, visibility, false)
}

/// The layout entry of a `texture_2d<f32>` sampled through a filtering sampler.
pub fn filterable_texture_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    texture_2d_entry(binding, visibility, true)
}

fn texture_2d_entry(binding: u32, visibility: wgpu::ShaderStages, filterable: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A buffer holding `contents`, created unmapped and filled through the queue: unlike
/// `wgpu::util::DeviceExt::create_buffer_init`, which maps at creation, it cannot panic when the device is lost.
pub fn buffer_with_data(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let size = (contents.len() as u64).max(4).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    if !contents.is_empty() {
        let mut padded = contents.to_vec();
        padded.resize(size as usize, 0);
        queue.write_buffer(&buffer, 0, &padded);
    }
    buffer
}
