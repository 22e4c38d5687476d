//! GPU timestamps around passes, where the adapter has them.

/// One pass's GPU time.
#[derive(Clone, Debug, PartialEq)]
pub struct PassTiming {
    /// The pass's name.
    pub name: &'static str,
    /// GPU time in milliseconds.
    pub milliseconds: f64,
}

/// Timestamp queries for up to `capacity` passes of one frame. Absent when the device has no timestamps.
#[derive(Debug)]
pub struct PassTimer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    names: Vec<&'static str>,
    capacity: u32,
    period_ns: f32,
}

impl PassTimer {
    /// A timer for `capacity` passes, or `None` if the device lacks [`wgpu::Features::TIMESTAMP_QUERY`].
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, capacity: u32) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) || capacity == 0 {
            return None;
        }
        let count = capacity * 2;
        let size = u64::from(count) * 8;
        Some(Self {
            queries: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timer"),
                ty: wgpu::QueryType::Timestamp,
                count,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pass timer resolve"),
                size,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pass timer readback"),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            }),
            names: Vec::new(),
            capacity,
            period_ns: queue.get_timestamp_period(),
        })
    }

    /// Forgets the previous frame's passes.
    pub fn begin_frame(&mut self) {
        self.names.clear();
    }

    /// Timestamp writes for a pass named `name`, or `None` when the timer is full.
    pub fn pass(&mut self, name: &'static str) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        let index = self.names.len() as u32;
        if index >= self.capacity {
            return None;
        }
        self.names.push(name);
        Some(wgpu::RenderPassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * index),
            end_of_pass_write_index: Some(2 * index + 1),
        })
    }

    /// Records the resolve of this frame's queries; call once after the last pass, before submitting.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        let count = self.names.len() as u32 * 2;
        if count == 0 {
            return;
        }
        encoder.resolve_query_set(&self.queries, 0..count, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, u64::from(count) * 8);
    }

    /// Waits for the frame and returns each pass's time.
    pub fn read(&self, device: &wgpu::Device) -> Vec<PassTiming> {
        let count = self.names.len() * 2;
        if count == 0 {
            return Vec::new();
        }
        let slice = self.readback.slice(..(count as u64 * 8));
        let (sender, receiver) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = sender.send(r);
        });
        if device.poll(wgpu::PollType::wait_indefinitely()).is_err() || !matches!(receiver.recv(), Ok(Ok(()))) {
            return Vec::new();
        }
        let Ok(mapped) = slice.get_mapped_range() else {
            return Vec::new();
        };
        let stamps: Vec<u64> = bytemuck::cast_slice(&mapped).to_vec();
        drop(mapped);
        self.readback.unmap();
        self.names
            .iter()
            .enumerate()
            .map(|(i, &name)| PassTiming {
                name,
                milliseconds: stamps[2 * i + 1].saturating_sub(stamps[2 * i]) as f64 * f64::from(self.period_ns) * 1e-6,
            })
            .collect()
    }
}
