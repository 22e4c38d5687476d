//! Meshes on the GPU, shared by the passes that draw scene geometry (surfaces, shadow maps).

use glam::{Mat4, Vec3};

/// One vertex of a scene mesh, in the mesh's own space. 32 bytes: position at 0, normal at 12, uv at 24.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MeshVertex {
    /// Position, metres.
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
    /// Texture coordinates.
    pub uv: [f32; 2],
}

impl MeshVertex {
    /// The vertex layout: locations 0 (position), 1 (normal), 2 (uv).
    pub const LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<MeshVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2],
    };
}

/// A mesh uploaded to the GPU, with its bounds in its own space.
#[derive(Debug)]
pub struct GpuMesh {
    /// The vertices.
    pub vertices: wgpu::Buffer,
    /// u32 triangle indices.
    pub indices: wgpu::Buffer,
    /// How many indices.
    pub index_count: u32,
    /// Its bounds, mesh space.
    pub bounds: MeshBounds,
}

/// A mesh's bounds in its own space: what shadow maps are fitted to and casters culled by, on the GPU's meshes and
/// on the CPU's alike.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshBounds {
    /// Centre of the bounding sphere: the box's centre.
    pub center: Vec3,
    /// Radius of the bounding sphere.
    pub radius: f32,
    /// The axis-aligned bounding box (min, max).
    pub aabb: (Vec3, Vec3),
}

impl MeshBounds {
    /// The bounds of these positions; all zero for none.
    pub fn from_positions(positions: impl IntoIterator<Item = Vec3> + Clone) -> Self {
        let (min, max) = positions
            .clone()
            .into_iter()
            .fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), p| (lo.min(p), hi.max(p)));
        if min.cmpgt(max).any() {
            return Self::default();
        }
        let center = 0.5 * (min + max);
        let radius = positions.into_iter().map(|p| (p - center).length()).fold(0.0f32, f32::max);
        Self { center, radius, aabb: (min, max) }
    }

    /// The bounding sphere in world space under `transform` (its radius scaled by the largest axis scale).
    pub fn world_sphere(&self, transform: &Mat4) -> (Vec3, f32) {
        let center = transform.transform_point3(self.center);
        let scale = transform
            .x_axis
            .truncate()
            .length()
            .max(transform.y_axis.truncate().length())
            .max(transform.z_axis.truncate().length());
        (center, self.radius * scale)
    }

    /// The eight corners of the bounding box in world space under `transform`.
    pub fn world_corners(&self, transform: &Mat4) -> [Vec3; 8] {
        let (lo, hi) = self.aabb;
        std::array::from_fn(|i| {
            let corner = Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            transform.transform_point3(corner)
        })
    }
}

impl GpuMesh {
    /// Uploads `vertices` and `indices`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        label: &str,
        vertices: &[MeshVertex],
        indices: &[u32],
    ) -> Self {
        let bounds = MeshBounds::from_positions(vertices.iter().map(|v| Vec3::from(v.position)));
        Self {
            vertices: crate::buffer_with_data(
                device,
                queue,
                label,
                bytemuck::cast_slice(if vertices.is_empty() { &[MeshVertex::ZERO] } else { vertices }),
                wgpu::BufferUsages::VERTEX,
            ),
            indices: crate::buffer_with_data(
                device,
                queue,
                label,
                bytemuck::cast_slice(if indices.is_empty() { &[0u32] } else { indices }),
                wgpu::BufferUsages::INDEX,
            ),
            index_count: indices.len() as u32,
            bounds,
        }
    }

    /// The bounding sphere (centre, radius) in world space under `transform`.
    pub fn world_bounds(&self, transform: &Mat4) -> (Vec3, f32) {
        self.bounds.world_sphere(transform)
    }

    /// The eight corners of the bounding box in world space under `transform`.
    pub fn world_corners(&self, transform: &Mat4) -> [Vec3; 8] {
        self.bounds.world_corners(transform)
    }
}

impl MeshVertex {
    const ZERO: Self = Self { position: [0.0; 3], normal: [0.0; 3], uv: [0.0; 2] };
}
