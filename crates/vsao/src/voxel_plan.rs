//! How the voxelization treats a mesh ("Robust occupancy for real geometry" in
//! [`crate::voxelize`]): its connected components, classified by
//! [`crate::scene::Mesh::components`], grouped into parity layers of closed components, parity
//! layers of nearly closed ones, and the sheets, with the mesh's indices reordered so that each
//! is one range.
//!
//! The plan is made once, on the CPU, when a mesh is uploaded; [`crate::geometry`] keeps it beside
//! the index buffer in plan order (and writes a plan of its own for an engine's draws), and the
//! voxelization pass draws by it every frame. It sits below both, so that the geometry holds a
//! plan without reaching into the pass. Its public items are re-exported from
//! [`crate::voxelize`].

use crate::bounds::Bounds;
use crate::scene::{Component, ComponentCounts, ComponentKind, Mesh};

/// Most parity layers of closed meshes a frame voxelizes apart and unites (see [`crate::voxelize`]),
/// and as many again of nearly closed ones. Components that would need more go in the last
/// layer of their kind, where overlaps cancel as in plain parity; [`VoxelPlan::capped`] says so.
pub const MAX_UNION_LAYERS: usize = 8;

/// One parity layer: components whose bounding boxes are pairwise disjoint, voxelized together.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// Its range in [`VoxelDraws::indices`].
    pub range: std::ops::Range<u32>,
    /// Nearly closed components: the column's tail behind its last surface is cleared when the
    /// parity there is odd (a view ray that came in through a hole).
    pub clip: bool,
    /// The box around its components: the pixels and depths its resolve pass covers.
    pub bounds: Bounds,
}

/// How the voxelization treats a mesh, worked out once per mesh: the parity layers (closed
/// components, then nearly closed ones) and the sheets, as ranges of an index order of its own
/// ([`VoxelDraws::indices`]).
#[derive(Clone, Debug, PartialEq)]
pub struct VoxelPlan {
    pub layers: Vec<Layer>,
    /// The sheets' range in the index order: they get shells.
    pub shell: std::ops::Range<u32>,
    pub counts: ComponentCounts,
    /// More layers were needed than [`MAX_UNION_LAYERS`].
    pub capped: bool,
}

impl VoxelPlan {
    /// Whether voxelizing this needs the union scratch grid: more than one layer, or a clipped one.
    pub fn needs_scratch(&self) -> bool {
        self.layers.len() > 1 || self.layers.iter().any(|l| l.clip)
    }
}

/// A [`VoxelPlan`] and the mesh's indices reordered for it: the closed layers, the clipped
/// layers, the sheets.
#[derive(Clone, Debug, PartialEq)]
pub struct VoxelDraws {
    pub indices: Vec<u32>,
    pub plan: VoxelPlan,
}

impl VoxelDraws {
    /// The plan for `mesh` (see [`crate::scene::Mesh::components`]).
    pub fn plan(mesh: &Mesh) -> VoxelDraws {
        let components = mesh.components();
        let of_kind = |k: ComponentKind| components.iter().filter(|c| c.kind() == k).collect::<Vec<&Component>>();
        let mut indices = Vec::with_capacity(mesh.indices.len());
        let push = |indices: &mut Vec<u32>, c: &Component| {
            for &t in &c.triangles {
                indices.extend_from_slice(&mesh.indices[3 * t as usize..3 * t as usize + 3]);
            }
        };
        let mut layers = Vec::new();
        let mut capped = false;
        for (kind, clip) in [(ComponentKind::Closed, false), (ComponentKind::NearlyClosed, true)] {
            let group = of_kind(kind);
            let (layer_of, over) = union_layers(&group.iter().map(|c| c.bounds).collect::<Vec<_>>());
            capped |= over;
            for l in 0..layer_of.iter().map(|&l| l + 1).max().unwrap_or(0) {
                let start = indices.len() as u32;
                let mut bounds = Bounds::EMPTY;
                for (c, _) in group.iter().zip(&layer_of).filter(|(_, &k)| k == l) {
                    push(&mut indices, c);
                    bounds.grow(c.bounds.min);
                    bounds.grow(c.bounds.max);
                }
                layers.push(Layer { range: start..indices.len() as u32, clip, bounds });
            }
        }
        let shell_start = indices.len() as u32;
        for c in of_kind(ComponentKind::Sheet) {
            push(&mut indices, c);
        }
        let plan = VoxelPlan { shell: shell_start..indices.len() as u32, layers, counts: ComponentCounts::of(&components), capped };
        VoxelDraws { indices, plan }
    }

    /// Every triangle in one parity layer, in the given order: plain parity voxelization, for
    /// geometry whose closedness is the caller's to guarantee.
    pub fn parity_only(indices: &[u32]) -> VoxelDraws {
        VoxelDraws { indices: indices.to_vec(), plan: VoxelPlan::parity_only(indices.len() as u32, Bounds::EMPTY) }
    }
}

impl VoxelPlan {
    /// All `index_count` indices in one parity layer (see [`VoxelDraws::parity_only`]).
    pub fn parity_only(index_count: u32, bounds: Bounds) -> VoxelPlan {
        VoxelPlan {
            layers: vec![Layer { range: 0..index_count, clip: false, bounds }],
            shell: index_count..index_count,
            counts: ComponentCounts::default(),
            capped: false,
        }
    }
}

/// Greedy colouring of boxes so that no two boxes of one colour overlap (touching counts as
/// overlapping), by a sweep along x: each box takes the lowest colour not used by an earlier box
/// it overlaps. Returns each box's colour and whether any needed more than
/// [`MAX_UNION_LAYERS`] (those take the last).
fn union_layers(boxes: &[Bounds]) -> (Vec<usize>, bool) {
    let mut order: Vec<usize> = (0..boxes.len()).collect();
    order.sort_by(|&a, &b| boxes[a].min.x.total_cmp(&boxes[b].min.x));
    let mut colour = vec![0usize; boxes.len()];
    let mut active: Vec<usize> = Vec::new();
    let mut capped = false;
    for &i in &order {
        let b = boxes[i];
        active.retain(|&j| boxes[j].max.x >= b.min.x);
        let mut used = [false; MAX_UNION_LAYERS];
        for &j in &active {
            let o = boxes[j];
            if o.min.cmple(b.max).all() && b.min.cmple(o.max).all() {
                used[colour[j]] = true;
            }
        }
        colour[i] = match used.iter().position(|u| !u) {
            Some(c) => c,
            None => {
                capped = true;
                MAX_UNION_LAYERS - 1
            }
        };
        active.push(i);
    }
    (colour, capped)
}
