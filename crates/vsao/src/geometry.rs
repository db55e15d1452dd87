//! Scene geometry on the GPU: the caller's own buffers, or ones uploaded from a [`Mesh`].

use crate::error::Result;
use crate::gpu::GpuContext;
use crate::scene::{Bounds, Mesh};
use crate::voxelize::{VoxelDraws, VoxelPlan};

/// Vertex and index buffers the G-buffer and voxelization passes draw.
///
/// The contract for a caller's own buffers: `positions` and `normals` hold tightly packed
/// `[f32; 3]` in world space (stride 12 bytes) with `VERTEX` usage, `indices` holds `u32`
/// triangle-list indices with `INDEX` usage, and `bounds` encloses the geometry (used to fit the
/// depth bins). [`SceneGeometry::from_buffers`] voxelizes a caller's triangles by plain parity, so
/// they must form closed, non-overlapping surfaces; [`SceneGeometry::upload`] classifies a mesh's
/// components and voxelizes open and overlapping ones robustly (see [`crate::voxelize`]).
pub struct SceneGeometry {
    pub positions: wgpu::Buffer,
    pub normals: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    pub index_count: u32,
    pub bounds: Bounds,
    /// What the voxelization draws: its own index order, layer and shell ranges.
    pub voxel: VoxelGeometry,
}

/// The voxelization's view of the geometry (see [`VoxelDraws`]).
pub struct VoxelGeometry {
    /// The indices grouped by parity layer, then the sheets.
    pub indices: wgpu::Buffer,
    pub plan: VoxelPlan,
}

impl SceneGeometry {
    /// Uploads a mesh.
    pub fn upload(ctx: &GpuContext, mesh: &Mesh) -> Result<SceneGeometry> {
        mesh.validate()?;
        ctx.scoped("uploading the scene", || {
            let make = |label, contents: &[u8], usage| {
                ctx.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
            };
            let draws = VoxelDraws::plan(mesh);
            let voxel = VoxelGeometry {
                indices: make("vsao_scene_voxel_indices", bytemuck::cast_slice(&draws.indices), wgpu::BufferUsages::INDEX),
                plan: draws.plan,
            };
            SceneGeometry {
                positions: make("vsao_scene_positions", bytemuck::cast_slice(&mesh.positions), wgpu::BufferUsages::VERTEX),
                normals: make("vsao_scene_normals", bytemuck::cast_slice(&mesh.normals), wgpu::BufferUsages::VERTEX),
                indices: make("vsao_scene_indices", bytemuck::cast_slice(&mesh.indices), wgpu::BufferUsages::INDEX),
                index_count: mesh.indices.len() as u32,
                bounds: mesh.bounds(),
                voxel,
            }
        })
    }

    /// A caller's own buffers (see the type's contract), voxelized by plain parity over all
    /// `index_count` indices in their order.
    pub fn from_buffers(
        positions: wgpu::Buffer,
        normals: wgpu::Buffer,
        indices: wgpu::Buffer,
        index_count: u32,
        bounds: Bounds,
    ) -> SceneGeometry {
        let voxel = VoxelGeometry { indices: indices.clone(), plan: VoxelPlan::parity_only(index_count, bounds) };
        SceneGeometry { positions, normals, indices, index_count, bounds, voxel }
    }
}

/// Layout of the positions stream: one `vec3f` at location 0.
pub(crate) const POSITION_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 12,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &[wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 0 }],
};

/// Layout of the normals stream: one `vec3f` at location 1.
pub(crate) const NORMAL_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 12,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &[wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 1 }],
};
