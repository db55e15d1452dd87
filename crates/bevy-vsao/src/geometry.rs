//! The scene's geometry for vsao: each Bevy mesh asset uploaded once into buffers of vsao's own
//! (positions, normals and indices, with `STORAGE` usage so that the world grid can read them),
//! and every frame the visible `Mesh3d` entities' transforms as the instances of vsao's draws.
//!
//! Why copies and not Bevy's mesh slabs: the slabs pack many meshes' vertices in layouts of the
//! mesh pipeline's choosing (compressed, or with attributes vsao does not read), and a mesh
//! moves between slabs as the allocator grows; vsao's draws need `[f32; 3]` positions and
//! normals at a fixed offset and stride. The copies cost 28 bytes a vertex and 4 an index.

use std::collections::HashMap;

use bevy_asset::AssetId;
use bevy_mesh::{Indices, Mesh, PrimitiveTopology, VertexAttributeValues};
use vsao::geometry::{Draw, VertexStream};
use vsao::glam::{Mat4, Vec3};
use vsao::scene::{Bounds, ComponentKind};

/// A mesh asset's triangles as vsao takes them, in the mesh's own space: the closed (or nearly
/// closed) components' triangles first, voxelized by parity, then the open ones' (planes,
/// single-sided walls), voxelized as shells.
pub(crate) struct MeshData {
    pub mesh: vsao::Mesh,
    /// Indices of `mesh.indices` from which the open components' triangles lie.
    pub first_sheet_index: u32,
    pub bounds: Bounds,
}

/// Why a mesh asset is left out of the AO.
#[derive(Debug, PartialEq)]
pub(crate) enum Skip {
    NotTriangles(PrimitiveTopology),
    NoPositions,
    /// Its data lives in the render world alone (`RenderAssetUsages::RENDER_WORLD`).
    NotReadable,
    Empty,
}

impl std::fmt::Display for Skip {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Skip::NotTriangles(t) => write!(f, "its topology is {t:?}, not a triangle list"),
            Skip::NoPositions => write!(f, "it has no Float32x3 positions"),
            Skip::NotReadable => write!(f, "its data is not kept in the main world (RenderAssetUsages::MAIN_WORLD)"),
            Skip::Empty => write!(f, "it has no triangles"),
        }
    }
}

/// Reads a Bevy mesh into vsao's form: positions, normals (computed across smooth edges where
/// the mesh has none, as vsao does for files), triangles ordered closed first.
pub(crate) fn mesh_data(mesh: &Mesh) -> Result<MeshData, Skip> {
    if mesh.primitive_topology() != PrimitiveTopology::TriangleList {
        return Err(Skip::NotTriangles(mesh.primitive_topology()));
    }
    let positions = match mesh.try_attribute_option(Mesh::ATTRIBUTE_POSITION) {
        Err(_) => return Err(Skip::NotReadable),
        Ok(Some(VertexAttributeValues::Float32x3(p))) => p.iter().map(|&p| Vec3::from_array(p)).collect::<Vec<_>>(),
        Ok(_) => return Err(Skip::NoPositions),
    };
    let indices: Vec<u32> = match mesh.try_indices_option() {
        Err(_) => return Err(Skip::NotReadable),
        Ok(Some(Indices::U16(i))) => i.iter().map(|&i| i as u32).collect(),
        Ok(Some(Indices::U32(i))) => i.clone(),
        Ok(None) => (0..positions.len() as u32).collect(),
    };
    // Whole triangles of vertices that exist.
    let n = positions.len() as u32;
    let indices: Vec<u32> = indices.chunks_exact(3).filter(|t| t.iter().all(|&i| i < n)).flatten().copied().collect();
    if indices.is_empty() {
        return Err(Skip::Empty);
    }
    let normals = match mesh.try_attribute_option(Mesh::ATTRIBUTE_NORMAL) {
        Ok(Some(VertexAttributeValues::Float32x3(v))) if v.len() == positions.len() => {
            Some(v.iter().map(|&n| Vec3::from_array(n)).collect::<Vec<_>>())
        }
        _ => None,
    };
    let mut m = vsao::Mesh { normals: normals.clone().unwrap_or_default(), positions, indices };
    if normals.is_none() {
        m.compute_normals(vsao::scene::DEFAULT_CREASE_ANGLE_DEG);
    }
    // Closed components first, then the sheets.
    let components = m.components();
    let mut closed = Vec::with_capacity(m.indices.len());
    let mut sheets = Vec::new();
    for c in &components {
        let out = if c.kind() == ComponentKind::Sheet { &mut sheets } else { &mut closed };
        for &t in &c.triangles {
            out.extend_from_slice(&m.indices[3 * t as usize..3 * t as usize + 3]);
        }
    }
    let first_sheet_index = closed.len() as u32;
    closed.extend(sheets);
    m.indices = closed;
    let bounds = m.bounds();
    Ok(MeshData { mesh: m, first_sheet_index, bounds })
}

/// A mesh asset's buffers on the GPU.
pub(crate) struct UploadedMesh {
    positions: wgpu::Buffer,
    normals: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    first_sheet_index: u32,
    pub bounds: Bounds,
}

impl UploadedMesh {
    pub fn new(device: &wgpu::Device, data: &MeshData) -> UploadedMesh {
        use wgpu::util::DeviceExt;
        let make = |label, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
        };
        let storage = wgpu::BufferUsages::STORAGE;
        UploadedMesh {
            positions: make("bevy_vsao_positions", bytemuck::cast_slice(&data.mesh.positions), wgpu::BufferUsages::VERTEX | storage),
            normals: make("bevy_vsao_normals", bytemuck::cast_slice(&data.mesh.normals), wgpu::BufferUsages::VERTEX),
            indices: make("bevy_vsao_indices", bytemuck::cast_slice(&data.mesh.indices), wgpu::BufferUsages::INDEX | storage),
            index_count: data.mesh.indices.len() as u32,
            first_sheet_index: data.first_sheet_index,
            bounds: data.bounds,
        }
    }

    /// The index ranges the mesh draws, each with whether it is a sheet: its closed part and its
    /// sheets, those it has.
    fn parts(&self) -> impl Iterator<Item = (std::ops::Range<u32>, bool)> {
        let parts = [(0..self.first_sheet_index, false), (self.first_sheet_index..self.index_count, true)];
        parts.into_iter().filter(|(r, _)| !r.is_empty())
    }

    /// The mesh's draws, one a part, with `instances`.
    fn draws(&self, instances: &[Mat4]) -> impl Iterator<Item = Draw> + '_ {
        let instances = instances.to_vec();
        self.parts().map(move |(index_range, sheet)| Draw {
            positions: VertexStream::packed(self.positions.clone()),
            normals: VertexStream::packed(self.normals.clone()),
            indices: self.indices.clone(),
            index_format: wgpu::IndexFormat::Uint32,
            index_range,
            base_vertex: 0,
            instances: instances.clone(),
            sheet,
        })
    }
}

/// A frame's instances by mesh asset: the assets in the order they first appear, each one's
/// transforms, and the bounds of them all.
struct Grouped {
    order: Vec<AssetId<Mesh>>,
    by_mesh: HashMap<AssetId<Mesh>, Vec<Mat4>>,
    bounds: Bounds,
}

/// One visible mesh entity this frame: the entity (in the main world), its asset and its world
/// transform.
pub(crate) type Instance = (bevy_ecs::entity::Entity, AssetId<Mesh>, Mat4);

/// The render world's copies of the meshes, and the vsao geometry of the last frame's instances.
#[derive(Default)]
pub(crate) struct Geometry {
    pub meshes: HashMap<AssetId<Mesh>, UploadedMesh>,
    /// The instances `scene` was made of, to tell what moved.
    instances: Vec<Instance>,
    pub scene: Option<vsao::SceneGeometry>,
    /// Where the geometry changed this frame (see [`Geometry::update`]).
    pub changed: Vec<Bounds>,
    /// Whether this frame's geometry has nothing to do with the last's (a mesh asset changed):
    /// the views' histories are dropped.
    pub cut: bool,
    /// Meshes moved in place since the world grid was built: it still holds their old places.
    pub grid_stale: bool,
}

impl Geometry {
    /// Brings the geometry to `instances` (those whose mesh is uploaded), with
    /// [`Geometry::changed`] the world boxes of what moved (where it was and where it is), came or
    /// went: where only transforms changed the instances move in place, else the geometry is
    /// made anew; `None` when nothing is visible.
    pub fn update(&mut self, ctx: &vsao::GpuContext, instances: Vec<Instance>) -> vsao::Result<Option<&vsao::SceneGeometry>> {
        let instances: Vec<Instance> =
            instances.into_iter().filter(|(_, id, m)| self.meshes.contains_key(id) && vsao::geometry::invertible(m)).collect();
        self.changed.clear();
        self.cut = self.scene.is_none() && !self.instances.is_empty();
        if instances != self.instances || self.scene.is_none() {
            if !self.cut {
                self.changed = self.moved(&instances);
            }
            let same_entities =
                instances.len() == self.instances.len() && instances.iter().zip(&self.instances).all(|(a, b)| (a.0, a.1) == (b.0, b.1));
            let grouped = self.grouped(&instances);
            match self.scene.as_mut() {
                // Only transforms changed: the instances move in place, and the geometry (with the
                // world grid the renderer keeps for it) stays; the grid is rebuilt once the
                // meshes come to rest (`grid_stale`).
                Some(scene) if same_entities => {
                    let per_draw: Vec<Vec<Mat4>> =
                        grouped.order.iter().flat_map(|id| self.meshes[id].parts().map(|_| grouped.by_mesh[id].clone())).collect();
                    let mut bounds = grouped.bounds;
                    bounds.grow(scene.bounds.min);
                    bounds.grow(scene.bounds.max);
                    scene.set_instances(ctx, &per_draw, bounds)?;
                    self.grid_stale = true;
                }
                _ => {
                    self.scene = self.build(ctx, grouped)?;
                    self.grid_stale = false;
                }
            }
            self.instances = instances;
        }
        Ok(self.scene.as_ref())
    }

    /// The instances grouped by mesh asset, in the order the assets first appear, and their
    /// world bounds.
    fn grouped(&self, instances: &[Instance]) -> Grouped {
        let mut order: Vec<AssetId<Mesh>> = Vec::new();
        let mut by_mesh: HashMap<AssetId<Mesh>, Vec<Mat4>> = HashMap::new();
        let mut bounds = Bounds::EMPTY;
        for (_, id, m) in instances {
            by_mesh.entry(*id).or_insert_with(|| {
                order.push(*id);
                Vec::new()
            });
            by_mesh.get_mut(id).expect("just inserted").push(*m);
            let b = self.world_bounds(*id, m);
            bounds.grow(b.min);
            bounds.grow(b.max);
        }
        Grouped { order, by_mesh, bounds }
    }

    /// Drops a mesh asset's copy (it changed or went away): the next frame uploads it again.
    pub fn forget(&mut self, id: AssetId<Mesh>) {
        if self.meshes.remove(&id).is_some() {
            self.scene = None;
        }
    }

    /// The world bounds of instance `(id, m)`.
    fn world_bounds(&self, id: AssetId<Mesh>, m: &Mat4) -> Bounds {
        let mut b = Bounds::EMPTY;
        for c in self.meshes[&id].bounds.corners() {
            b.grow(m.transform_point3(c));
        }
        b
    }

    /// The boxes of what differs between the last frame's instances and `now`: an entity whose
    /// mesh or transform changed (both places, as one box), one that came, one that went.
    fn moved(&self, now: &[Instance]) -> Vec<Bounds> {
        let before: HashMap<_, _> = self.instances.iter().map(|(e, id, m)| (*e, (*id, *m))).collect();
        let after: HashMap<_, _> = now.iter().map(|(e, id, m)| (*e, (*id, *m))).collect();
        let mut changed = Vec::new();
        for (e, (id, m)) in &after {
            match before.get(e) {
                Some(old) if old == &(*id, *m) => {}
                Some((old_id, old_m)) if self.meshes.contains_key(old_id) => {
                    let mut b = self.world_bounds(*old_id, old_m);
                    let new = self.world_bounds(*id, m);
                    b.grow(new.min);
                    b.grow(new.max);
                    changed.push(b);
                }
                _ => changed.push(self.world_bounds(*id, m)),
            }
        }
        for (e, (id, m)) in &before {
            if !after.contains_key(e) && self.meshes.contains_key(id) {
                changed.push(self.world_bounds(*id, m));
            }
        }
        changed
    }

    /// One draw (or two: closed and sheets) a mesh asset, with every entity that shows it, in
    /// the order the assets first appear.
    fn build(&self, ctx: &vsao::GpuContext, grouped: Grouped) -> vsao::Result<Option<vsao::SceneGeometry>> {
        let Grouped { order, by_mesh, bounds } = grouped;
        if order.is_empty() {
            return Ok(None);
        }
        let draws = order.iter().flat_map(|id| self.meshes[id].draws(&by_mesh[id]).collect::<Vec<_>>()).collect();
        vsao::SceneGeometry::from_draws(ctx, draws, bounds).map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy_asset::RenderAssetUsages;
    use bevy_mesh::{MeshBuilder, Meshable};

    #[test]
    fn a_cuboid_is_closed_and_a_plane_is_a_sheet() {
        let cuboid = mesh_data(&bevy::prelude::Cuboid::new(1.0, 2.0, 3.0).mesh().build()).unwrap();
        assert_eq!(cuboid.first_sheet_index as usize, cuboid.mesh.indices.len(), "every triangle of a box is parity's");
        assert!((cuboid.bounds.max - Vec3::new(0.5, 1.0, 1.5)).abs().max_element() < 1e-6);
        let plane = mesh_data(&bevy::prelude::Plane3d::default().mesh().size(4.0, 4.0).build()).unwrap();
        assert_eq!(plane.first_sheet_index, 0, "a plane bounds no volume: a sheet");
        assert_eq!(plane.mesh.indices.len(), 6);
    }

    #[test]
    fn meshes_vsao_cannot_draw_are_skipped_by_name() {
        let lines = Mesh::new(PrimitiveTopology::LineList, RenderAssetUsages::default());
        assert_eq!(mesh_data(&lines).err(), Some(Skip::NotTriangles(PrimitiveTopology::LineList)));
        let empty = Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::default());
        assert_eq!(mesh_data(&empty).err(), Some(Skip::NoPositions));
        let out_of_range = Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::default())
            .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, vec![[0.0f32; 3]; 3])
            .with_inserted_indices(Indices::U32(vec![0, 1, 7]));
        assert_eq!(mesh_data(&out_of_range).err(), Some(Skip::Empty), "a triangle naming a vertex that does not exist is dropped");
    }

    #[test]
    fn normals_are_computed_where_a_mesh_has_none() {
        let mut m = bevy::prelude::Cuboid::new(1.0, 1.0, 1.0).mesh().build();
        m.remove_attribute(Mesh::ATTRIBUTE_NORMAL);
        let d = mesh_data(&m).unwrap();
        assert_eq!(d.mesh.normals.len(), d.mesh.positions.len());
        // A box's faces keep their own normals (its edges are sharp): each is a unit axis.
        assert!(d.mesh.normals.iter().all(|n| (n.abs().max_element() - 1.0).abs() < 1e-5));
    }
}
