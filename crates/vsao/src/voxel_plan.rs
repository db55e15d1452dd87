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

/// Most parity layers of closed meshes a frame voxelizes apart and unites (see `voxelize`),
/// and as many again of nearly closed ones. Components that would need more go in the last
/// layer of their kind, where overlaps cancel as in plain parity; `VoxelPlan::capped` says so.
pub const MAX_UNION_LAYERS: usize = 8;

/// One parity layer: components that cannot share volume (`solids_may_overlap`: pairwise
/// disjoint bounding boxes, or one clear of and outside the other), voxelized together.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// Its range in [`VoxelDraws::indices`].
    pub range: std::ops::Range<u32>,
    /// Nearly closed components: the column's tail behind its last surface is cleared when the
    /// parity there is odd (a view ray that came in through a hole).
    pub clip: bool,
    /// The box around its components: the pixels its resolve pass covers.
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

/// A `VoxelPlan` and the mesh's indices reordered for it: the closed layers, the clipped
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
            let boxes: Vec<Bounds> = group.iter().map(|c| c.bounds).collect();
            // Inside and outside are defined for watertight components only.
            let (layer_of, over) =
                union_layers(&boxes, |i, j| kind != ComponentKind::Closed || solids_may_overlap(mesh, group[i], group[j]));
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

/// Most triangles two components may have together for [`solids_may_overlap`] to look at them;
/// beyond it, overlapping bounding boxes are taken for overlapping solids.
const OVERLAP_TEST_TRIANGLES: usize = 1 << 20;

/// Whether two solids whose bounding boxes overlap may share volume. They do not when one's
/// surface stays clear of the other's bounding box and a point of the other lies outside it: the
/// other's box, which no surface of the first crosses, is then outside the first solid whole. So
/// a sphere resting on a floor that is one solid with the walls around it (whose box holds the
/// whole scene) shares a parity layer with them. Touching counts as overlapping, as in
/// [`union_layers`]; components too large to test are taken to overlap.
fn solids_may_overlap(mesh: &Mesh, a: &Component, b: &Component) -> bool {
    if a.triangles.len() + b.triangles.len() > OVERLAP_TEST_TRIANGLES {
        return true;
    }
    let clear_of = |c: &Component, other: &Component| {
        let surface_clear = c.triangles.iter().all(|&t| {
            let [p, q, r] = mesh.triangle(t as usize);
            let (lo, hi) = (p.min(q).min(r), p.max(q).max(r));
            !(lo.cmple(other.bounds.max).all() && other.bounds.min.cmple(hi).all())
        });
        let probe = mesh.triangle(other.triangles[0] as usize)[0];
        surface_clear && point_is_outside(mesh, c, probe)
    };
    !(clear_of(a, b) || clear_of(b, a))
}

/// Whether `p` lies outside the watertight component `c`, by the parity of a ray's crossings of its
/// surface. The ray's direction has no simple ratio to the axes, so that it meets edges and
/// vertices of axis-aligned meshes only by accident; a crossing within 1e-5 of a triangle's edge
/// (in barycentric terms) answers "not known to be outside".
fn point_is_outside(mesh: &Mesh, c: &Component, p: glam::Vec3) -> bool {
    let dir = glam::Vec3::new(0.5773, 0.6213, 0.5301).normalize();
    let mut crossings = 0u32;
    for &t in &c.triangles {
        let [a, b, q] = mesh.triangle(t as usize);
        let (e1, e2) = (b - a, q - a);
        let h = dir.cross(e2);
        let det = e1.dot(h);
        if det.abs() < 1e-12 {
            continue;
        }
        let s = p - a;
        let u = s.dot(h) / det;
        let qv = s.cross(e1);
        let v = dir.dot(qv) / det;
        let dist = e2.dot(qv) / det;
        if u < -1e-5 || v < -1e-5 || u + v > 1.0 + 1e-5 || dist <= 0.0 {
            continue;
        }
        if u < 1e-5 || v < 1e-5 || u + v > 1.0 - 1e-5 {
            return false;
        }
        crossings += 1;
    }
    crossings % 2 == 0
}

/// Greedy colouring of boxes so that no two of one colour overlap (touching counts as
/// overlapping) unless `may_overlap` says their solids cannot, by a sweep along x: each box
/// takes the lowest colour not used by an earlier box it overlaps. Returns each box's colour and
/// whether any needed more than [`MAX_UNION_LAYERS`] (those take the last).
fn union_layers(boxes: &[Bounds], may_overlap: impl Fn(usize, usize) -> bool) -> (Vec<usize>, bool) {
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
            if o.min.cmple(b.max).all() && b.min.cmple(o.max).all() && may_overlap(i, j) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::shapes;
    use glam::Vec3;

    fn layers_of(mesh: &Mesh) -> usize {
        VoxelDraws::plan(mesh).plan.layers.len()
    }

    /// Solids inside another's bounding box but outside the solid share its layer; solids that
    /// interpenetrate, touch, or lie inside another do not.
    #[test]
    fn layers_part_only_solids_that_may_overlap() {
        // A floor and a wall as one solid, a sphere on the floor in the corner they make.
        let mut m = shapes::box_union(&[
            (Vec3::new(-2.0, -0.2, -2.0), Vec3::new(2.0, 0.0, 2.0)),
            (Vec3::new(-2.0, 0.0, -2.0), Vec3::new(2.0, 2.0, -1.8)),
        ]);
        m.append(&shapes::uv_sphere(Vec3::new(0.0, 0.51, 0.0), 0.5, 16, 8));
        assert_eq!(layers_of(&m), 1, "a sphere clear of the floor and the wall");
        // The same sphere sunk into the floor.
        let mut sunk = shapes::box_union(&[
            (Vec3::new(-2.0, -0.2, -2.0), Vec3::new(2.0, 0.0, 2.0)),
            (Vec3::new(-2.0, 0.0, -2.0), Vec3::new(2.0, 2.0, -1.8)),
        ]);
        sunk.append(&shapes::uv_sphere(Vec3::new(0.0, 0.3, 0.0), 0.5, 16, 8));
        assert_eq!(layers_of(&sunk), 2, "a sphere through the floor");
        // A box standing on a slab: their faces touch.
        let mut touching = shapes::cuboid(Vec3::new(-2.0, -0.2, -2.0), Vec3::new(2.0, 0.0, 2.0));
        touching.append(&shapes::cuboid(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5)));
        assert_eq!(layers_of(&touching), 2, "touching solids");
        // A small box wholly inside a big one: no surface meets, but the small one is inside.
        let mut inside = shapes::cuboid(Vec3::splat(-2.0), Vec3::splat(2.0));
        inside.append(&shapes::cuboid(Vec3::splat(-0.5), Vec3::splat(0.5)));
        assert_eq!(layers_of(&inside), 2, "a solid inside another");
        // The default scene's sphere and torus rest on its floor solid: one layer.
        assert_eq!(layers_of(&crate::scene::builtin("default").unwrap().mesh), 1);
    }
}
