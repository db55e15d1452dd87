//! Scene geometry on the GPU: draws of the caller's own buffers, as an engine holds them, or one
//! draw of buffers uploaded from a [`Mesh`].
//!
//! A draw is an indexed triangle list: positions and normals (`[f32; 3]` each, at any offset and
//! stride in one vertex buffer or two), `u16` or `u32` indices, and one world transform a
//! instance. Every pass that rasterizes (the G-buffer and the voxelization) draws each draw with
//! a pipeline made for its strides, the first time a stride is seen.

use glam::{Mat3, Mat4};

use crate::error::{Error, Result};
use crate::gpu::GpuContext;
use crate::scene::{Bounds, ComponentCounts, Mesh};
use crate::voxel_plan::{Layer, VoxelDraws, VoxelPlan};

/// Where a `[f32; 3]` vertex attribute lies in a vertex buffer: the first vertex's at `offset`
/// bytes, each next one `stride` bytes further. Both are multiples of 4.
#[derive(Clone, Debug)]
pub struct VertexStream {
    pub buffer: wgpu::Buffer,
    pub offset: u64,
    pub stride: u64,
}

impl VertexStream {
    /// Tightly packed `[f32; 3]` from the start of `buffer`.
    pub fn packed(buffer: wgpu::Buffer) -> VertexStream {
        VertexStream { buffer, offset: 0, stride: 12 }
    }
}

/// One indexed draw of a caller's triangles (`VERTEX` and `INDEX` buffer usages). The world grid
/// (`world_grid`) reads `positions` and `indices` as storage buffers: a draw whose
/// buffers lack `STORAGE` usage, or exceed the device's storage binding size, is left out of it
/// (reported in [`crate::world_grid::WorldGridStats::skipped_draws`]); where no draw has them,
/// frames take no world grid and the guard band's rule instead.
#[derive(Clone, Debug)]
pub struct Draw {
    /// Object-space positions.
    pub positions: VertexStream,
    /// Object-space normals (any length; they are normalized after the transform).
    pub normals: VertexStream,
    pub indices: wgpu::Buffer,
    pub index_format: wgpu::IndexFormat,
    /// Which indices of `indices` (counted in indices, not bytes): a triangle list.
    pub index_range: std::ops::Range<u32>,
    /// Added to each index before the vertex is fetched.
    pub base_vertex: i32,
    /// World from object, one a drawn instance: at least one, each invertible.
    pub instances: Vec<Mat4>,
    /// An open surface that bounds no volume (a single-sided wall, a floor plane): voxelized as a
    /// shell behind it instead of by parity (see `voxelize`). Draws that are not sheets
    /// must be closed and apart from each other, as the paper's parity needs.
    pub sheet: bool,
}

/// The geometry the G-buffer and voxelization passes draw.
pub struct SceneGeometry {
    pub draws: Vec<Draw>,
    /// Encloses every instance of every draw in world space (the depth bins are fitted to it).
    pub bounds: Bounds,
    pub voxel: VoxelGeometry,
    /// Every draw's instances in draw order, [`INSTANCE_STRIDE`] bytes each.
    pub(crate) instances: wgpu::Buffer,
    /// Where each draw's instances start in `instances`.
    pub(crate) first_instance: Vec<u32>,
    /// Tells this geometry from every other made in the process: the key of the world grid that
    /// a renderer keeps for it.
    pub(crate) id: u64,
}

/// The next [`SceneGeometry::id`].
static NEXT_GEOMETRY_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

impl Draw {
    /// Whether the world grid's build may read the draw's positions and indices: both have
    /// `STORAGE` usage and fit a storage binding of `max_binding` bytes.
    pub fn world_grid_readable(&self, max_binding: u64) -> bool {
        let readable = |b: &wgpu::Buffer| b.usage().contains(wgpu::BufferUsages::STORAGE) && b.size() <= max_binding;
        readable(&self.positions.buffer) && readable(&self.indices)
    }
}

impl SceneGeometry {
    /// Whether some draw can be read by the world grid's build ([`Draw::world_grid_readable`]),
    /// so that the grid holds something, on a device whose storage bindings hold `max_binding`
    /// bytes.
    pub fn world_grid_readable(&self, max_binding: u64) -> bool {
        self.draws.iter().any(|d| d.world_grid_readable(max_binding))
    }
}

/// The voxelization's view of the geometry (see [`VoxelDraws`]).
pub struct VoxelGeometry {
    /// For a mesh uploaded by [`SceneGeometry::upload`]: its indices grouped by parity layer,
    /// then the sheets, drawn with the first draw's vertices. `None` for draws: the closed draws
    /// are one parity layer and the sheets get shells.
    pub indices: Option<wgpu::Buffer>,
    pub plan: VoxelPlan,
}

/// One instance in the instance buffer: world from object (4 columns), then the normals'
/// matrix, the inverse transpose of its upper 3 × 3 (3 columns, each padded to 4 floats).
pub(crate) const INSTANCE_STRIDE: u64 = 7 * 16;

fn instance_words(world_from_object: &Mat4) -> [f32; 28] {
    let normal = Mat3::from_mat4(*world_from_object).inverse().transpose();
    let mut w = [0.0; 28];
    w[..16].copy_from_slice(&world_from_object.to_cols_array());
    for (c, col) in [normal.x_axis, normal.y_axis, normal.z_axis].iter().enumerate() {
        w[16 + 4 * c..16 + 4 * c + 3].copy_from_slice(&col.to_array());
    }
    w
}

impl SceneGeometry {
    /// Uploads a mesh as one draw, its components classified so that open and overlapping ones are
    /// voxelized robustly (see `voxelize`).
    pub fn upload(ctx: &GpuContext, mesh: &Mesh) -> Result<SceneGeometry> {
        Self::upload_mesh(ctx, mesh, true)
    }

    /// Uploads a mesh as one draw voxelized by the paper's plain parity, as if every component
    /// were closed and apart (a comparison for the robust voxelization).
    pub fn upload_plain(ctx: &GpuContext, mesh: &Mesh) -> Result<SceneGeometry> {
        Self::upload_mesh(ctx, mesh, false)
    }

    fn upload_mesh(ctx: &GpuContext, mesh: &Mesh, robust: bool) -> Result<SceneGeometry> {
        mesh.validate()?;
        let make = |label, contents: &[u8], usage| {
            ctx.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
        };
        let (draw, voxel) = ctx.scoped("uploading the scene", || {
            // Storage too, for the world grid's build.
            let read = wgpu::BufferUsages::STORAGE;
            let indices = make("vsao_scene_indices", bytemuck::cast_slice(&mesh.indices), wgpu::BufferUsages::INDEX | read);
            let draw = Draw {
                positions: VertexStream::packed(make(
                    "vsao_scene_positions",
                    bytemuck::cast_slice(&mesh.positions),
                    wgpu::BufferUsages::VERTEX | read,
                )),
                normals: VertexStream::packed(make("vsao_scene_normals", bytemuck::cast_slice(&mesh.normals), wgpu::BufferUsages::VERTEX)),
                indices,
                index_format: wgpu::IndexFormat::Uint32,
                index_range: 0..mesh.indices.len() as u32,
                base_vertex: 0,
                instances: vec![Mat4::IDENTITY],
                sheet: false,
            };
            let voxel = if robust {
                let draws = VoxelDraws::plan(mesh);
                VoxelGeometry {
                    indices: Some(make("vsao_scene_voxel_indices", bytemuck::cast_slice(&draws.indices), wgpu::BufferUsages::INDEX)),
                    plan: draws.plan,
                }
            } else {
                VoxelGeometry {
                    indices: Some(draw.indices.clone()),
                    plan: VoxelPlan::parity_only(mesh.indices.len() as u32, mesh.bounds()),
                }
            };
            (draw, voxel)
        })?;
        Self::assemble(ctx, vec![draw], mesh.bounds(), voxel)
    }

    /// A caller's draws, as an engine holds them (see [`Draw`]); `bounds` must enclose every
    /// instance in world space. Refused by name: a stride or offset that is not a multiple of 4 or
    /// leaves no room for three floats, an index range that is not whole triangles, a draw with no
    /// instance, a transform that is not finite or cannot be inverted.
    pub fn from_draws(ctx: &GpuContext, draws: Vec<Draw>, bounds: Bounds) -> Result<SceneGeometry> {
        let max_stride = ctx.device.limits().max_vertex_buffer_array_stride as u64;
        for (k, d) in draws.iter().enumerate() {
            for (name, s) in [("positions", &d.positions), ("normals", &d.normals)] {
                if s.stride % 4 != 0 || s.stride < 12 || s.stride > max_stride {
                    return Err(Error::Setting(format!(
                        "`draws[{k}].{name}.stride` {}: must be a multiple of 4 in [12, {max_stride}]",
                        s.stride
                    )));
                }
                if s.offset % 4 != 0 {
                    return Err(Error::Setting(format!("`draws[{k}].{name}.offset` {}: must be a multiple of 4", s.offset)));
                }
            }
            if d.index_range.start > d.index_range.end || (d.index_range.end - d.index_range.start) % 3 != 0 {
                return Err(Error::Setting(format!("`draws[{k}].index_range` {:?}: must be whole triangles", d.index_range)));
            }
            if d.instances.is_empty() {
                return Err(Error::Setting(format!("`draws[{k}].instances`: a draw needs at least one instance")));
            }
            if let Some(i) = d.instances.iter().position(|m| !invertible(m)) {
                return Err(Error::Setting(format!("`draws[{k}].instances[{i}]`: not a finite, invertible transform")));
            }
        }
        check_bounds(&bounds)?;
        let sheets: Vec<bool> = draws.iter().map(|d| d.sheet).collect();
        Self::assemble(ctx, draws, bounds, draws_voxel(&sheets, bounds))
    }

    /// Moves the draws' instances in place: `instances[k]` are draw `k`'s new world transforms,
    /// as many as it has; `bounds` must enclose them all. The geometry stays the same one, so a
    /// renderer keeps the world grid it built for it (the occluders out of view, where the
    /// instances were when it was built) until [`crate::Renderer::update_world_grid`] or a bounds
    /// that change the grid's layout: an engine's moving objects move on screen at once without a
    /// new grid each frame, and their occlusion out of view lags until the grid is rebuilt.
    /// Refused by name, the geometry unchanged: a count that differs, a transform that is not
    /// finite or cannot be inverted, bounds that are not a box, a geometry not made by
    /// [`SceneGeometry::from_draws`].
    pub fn set_instances(&mut self, ctx: &GpuContext, instances: &[Vec<Mat4>], bounds: Bounds) -> Result<()> {
        if self.voxel.indices.is_some() {
            return Err(Error::Setting("`set_instances`: for the draws of `from_draws`; an uploaded mesh's voxel plan is its own".into()));
        }
        if instances.len() != self.draws.len() {
            return Err(Error::Setting(format!("`instances`: {} draws' instances for {} draws", instances.len(), self.draws.len())));
        }
        for (k, (new, d)) in instances.iter().zip(&self.draws).enumerate() {
            if new.len() != d.instances.len() {
                return Err(Error::Setting(format!("`instances[{k}]`: {} instances for a draw of {}", new.len(), d.instances.len())));
            }
            if let Some(i) = new.iter().position(|m| !invertible(m)) {
                return Err(Error::Setting(format!("`instances[{k}][{i}]`: not a finite, invertible transform")));
            }
        }
        check_bounds(&bounds)?;
        let words: Vec<f32> = instances.iter().flatten().flat_map(instance_words).collect();
        ctx.queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&words));
        for (d, new) in self.draws.iter_mut().zip(instances) {
            d.instances.clone_from(new);
        }
        self.bounds = bounds;
        for layer in &mut self.voxel.plan.layers {
            layer.bounds = bounds;
        }
        Ok(())
    }

    fn assemble(ctx: &GpuContext, draws: Vec<Draw>, bounds: Bounds, voxel: VoxelGeometry) -> Result<SceneGeometry> {
        let mut words = Vec::new();
        let mut first_instance = Vec::with_capacity(draws.len());
        for d in &draws {
            first_instance.push((words.len() / 28) as u32);
            for m in &d.instances {
                words.extend_from_slice(&instance_words(m));
            }
        }
        let instances = ctx.scoped("uploading the instances", || {
            ctx.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("vsao_scene_instances"),
                contents: bytemuck::cast_slice(&words),
                // COPY_DST: `set_instances` writes them in place.
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            })
        })?;
        let id = NEXT_GEOMETRY_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(SceneGeometry { draws, bounds, voxel, instances, first_instance, id })
    }

    /// Records `draw`'s instances into `pass`; its pipeline and bind groups are set.
    pub(crate) fn draw_instances(&self, pass: &mut wgpu::RenderPass<'_>, k: usize, with_normals: bool) {
        let d = &self.draws[k];
        pass.set_vertex_buffer(0, d.positions.buffer.slice(d.positions.offset..));
        pass.set_vertex_buffer(1, self.instances.slice(..));
        if with_normals {
            pass.set_vertex_buffer(2, d.normals.buffer.slice(d.normals.offset..));
        }
        pass.set_index_buffer(d.indices.slice(..), d.index_format);
        let first = self.first_instance[k];
        pass.draw_indexed(d.index_range.clone(), d.base_vertex, first..first + d.instances.len() as u32);
    }
}

/// Whether an instance's transform can be drawn: finite, and invertible (its normals' matrix is
/// the inverse transpose).
pub fn invertible(world_from_object: &Mat4) -> bool {
    let det = Mat3::from_mat4(*world_from_object).determinant();
    world_from_object.is_finite() && det != 0.0 && det.is_finite()
}

/// Refuses geometry bounds that are not a finite box.
fn check_bounds(bounds: &Bounds) -> Result<()> {
    if !bounds.min.is_finite() || !bounds.max.is_finite() || bounds.min.cmpgt(bounds.max).any() {
        return Err(Error::Setting("`bounds`: must be a finite box, min ≤ max".into()));
    }
    Ok(())
}

/// The plan for draws: the closed draws are one parity layer, the sheets get shells. The ranges
/// only say which parts exist (a draw's own indices are drawn, not the plan's).
fn draws_voxel(sheets: &[bool], bounds: Bounds) -> VoxelGeometry {
    let closed = sheets.iter().filter(|&&s| !s).count();
    let open = sheets.len() - closed;
    let plan = VoxelPlan {
        layers: if closed > 0 { vec![Layer { range: 0..closed as u32, clip: false, bounds }] } else { Vec::new() },
        shell: 0..open as u32,
        counts: ComponentCounts { closed, open, nearly_closed: 0 },
        capped: false,
    };
    VoxelGeometry { indices: None, plan }
}

/// The positions stream at location 0; `stride` from the draw.
pub(crate) fn position_layout(stride: u64) -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: stride,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &[wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 0 }],
    }
}

/// The normals stream at location 1; `stride` from the draw.
pub(crate) fn normal_layout(stride: u64) -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: stride,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &[wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 1 }],
    }
}

/// The instances at locations 2–8: world from object (2–5), the normals' matrix (6–8).
pub(crate) const INSTANCE_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: INSTANCE_STRIDE,
    step_mode: wgpu::VertexStepMode::Instance,
    attributes: &wgpu::vertex_attr_array![2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4, 8 => Float32x4],
};

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The instance's normal matrix keeps a normal perpendicular to its surface under rotation,
    /// non-uniform scale and translation, and the world matrix is stored as it is.
    #[test]
    fn instance_normals_stay_perpendicular_to_their_surface() {
        let t = Mat4::from_translation(Vec3::new(1.0, -2.0, 3.0))
            * Mat4::from_rotation_z(0.7)
            * Mat4::from_rotation_x(-0.4)
            * Mat4::from_scale(Vec3::new(1.0, 3.0, 0.5));
        let w = instance_words(&t);
        assert_eq!(&w[..16], &t.to_cols_array());
        let normal = Mat3::from_cols(Vec3::from_slice(&w[16..19]), Vec3::from_slice(&w[20..23]), Vec3::from_slice(&w[24..27]));
        for (a, b) in [(Vec3::X, Vec3::Y), (Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 2.0)), (Vec3::new(-0.3, 0.2, 0.9), Vec3::Z)] {
            let n = (normal * a.cross(b)).normalize();
            for tangent in [a, b] {
                let moved = t.transform_vector3(tangent).normalize();
                assert!(n.dot(moved).abs() < 1e-5, "n · t = {}", n.dot(moved));
            }
        }
        // The plain rotation-and-scale matrix would not do: it tilts the normal off the surface.
        let naive = (Mat3::from_mat4(t) * Vec3::X.cross(Vec3::new(0.0, 1.0, 2.0))).normalize();
        assert!(naive.dot(t.transform_vector3(Vec3::new(0.0, 1.0, 2.0)).normalize()).abs() > 0.1);
    }
}
