//! Indexed triangle meshes: the one geometry type every loader produces and every pass consumes.

use std::collections::HashMap;

use glam::{Mat4, Vec3};

pub use crate::bounds::Bounds;
use crate::error::{Error, Result};

/// Angle between two faces' normals above which the edge they share is kept sharp when normals
/// are computed. 30° is Blender's auto-smooth default: a box keeps flat faces, a sphere of 24 or
/// more segments shades smoothly.
pub const DEFAULT_CREASE_ANGLE_DEG: f32 = 30.0;

/// An indexed triangle mesh in world space, with one normal per vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// Three indices a triangle into `positions`/`normals`.
    pub indices: Vec<u32>,
}

impl Mesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    pub fn bounds(&self) -> Bounds {
        let mut b = Bounds::EMPTY;
        for &p in &self.positions {
            b.grow(p);
        }
        b
    }

    /// The three corner positions of triangle `t`.
    pub fn triangle(&self, t: usize) -> [Vec3; 3] {
        let i = &self.indices[3 * t..3 * t + 3];
        [self.positions[i[0] as usize], self.positions[i[1] as usize], self.positions[i[2] as usize]]
    }

    /// Appends `other`, offsetting its indices.
    pub fn append(&mut self, other: &Mesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// Applies an affine transform to positions, and its inverse transpose to normals.
    pub fn transform(&mut self, world_from_local: Mat4) {
        let normal_matrix = world_from_local.inverse().transpose();
        for p in &mut self.positions {
            *p = world_from_local.transform_point3(*p);
        }
        for n in &mut self.normals {
            *n = normal_matrix.transform_vector3(*n).normalize_or_zero();
        }
        // A mirroring transform flips the winding; keep faces facing the way their normals do.
        if world_from_local.determinant() < 0.0 {
            for tri in self.indices.chunks_exact_mut(3) {
                tri.swap(1, 2);
            }
        }
    }

    /// Turns over every connected component whose vertex normals point against its winding
    /// (the products of each triangle's normal by winding, area-weighted, and its vertex normals'
    /// sum add to less than zero), and returns how many triangles it turned. The G-buffer and the
    /// reference decide a surface's side by its winding and turn the vertex normals with it, as
    /// renderers do; a file wound the other way round from its normals is then still shaded as its
    /// normals say. A component is turned whole, so it stays closed if it was; the odd triangle
    /// whose normals swing across it is left as the file has it.
    pub fn orient_to_normals(&mut self) -> usize {
        let mut turned = 0;
        for c in self.components() {
            let agreement: f32 = c
                .triangles
                .iter()
                .map(|&t| {
                    let [a, b, c] = self.triangle(t as usize);
                    let sum: Vec3 = self.indices[3 * t as usize..3 * t as usize + 3].iter().map(|&i| self.normals[i as usize]).sum();
                    (b - a).cross(c - a).dot(sum)
                })
                .sum();
            if agreement < 0.0 {
                for &t in &c.triangles {
                    self.indices.swap(3 * t as usize + 1, 3 * t as usize + 2);
                }
                turned += c.triangles.len();
            }
        }
        turned
    }

    /// Checks what every pass relies on: finite positions, indices in range, whole triangles,
    /// at least one triangle, and a normal per vertex.
    pub fn validate(&self) -> Result<()> {
        if self.indices.is_empty() {
            return Err(Error::Scene("the scene has no triangles".into()));
        }
        if self.indices.len() % 3 != 0 {
            return Err(Error::Scene(format!("{} indices is not a whole number of triangles", self.indices.len())));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::Scene(format!("vertex {i} has a non-finite position {:?}", self.positions[i])));
        }
        if self.normals.len() != self.positions.len() {
            return Err(Error::Scene(format!("{} normals for {} vertices", self.normals.len(), self.positions.len())));
        }
        let n = self.positions.len() as u32;
        if let Some(k) = self.indices.iter().position(|&i| i >= n) {
            return Err(Error::Scene(format!("index {} (at position {k}) is out of range for {n} vertices", self.indices[k])));
        }
        check_extent(&self.bounds())
    }

    /// Computes per-vertex normals for a mesh that has none: area-weighted averages of the face
    /// normals around each vertex, taken only across edges whose dihedral angle is below
    /// `crease_angle_deg`. A vertex on a sharp edge is split, so a box keeps flat faces; averaging
    /// across every edge would tilt each face of a box and darken or lighten its AO.
    pub fn compute_normals(&mut self, crease_angle_deg: f32) {
        let cos_crease = crease_angle_deg.to_radians().cos();
        // Topology by position, so that a file which repeats a vertex per face still smooths.
        let (weld, _) = weld_by_position(&self.positions);
        let tri_count = self.triangle_count();
        // Unnormalised cross products: length is twice the area, which gives the area weighting.
        let face_n: Vec<Vec3> = (0..tri_count)
            .map(|t| {
                let [a, b, c] = self.triangle(t);
                (b - a).cross(c - a)
            })
            .collect();
        let mut faces_of: HashMap<u32, Vec<u32>> = HashMap::new();
        for (k, &i) in self.indices.iter().enumerate() {
            faces_of.entry(weld[i as usize]).or_default().push((k / 3) as u32);
        }
        let mut positions = Vec::with_capacity(self.positions.len());
        let mut normals = Vec::with_capacity(self.positions.len());
        let mut indices = Vec::with_capacity(self.indices.len());
        let mut unique: HashMap<(u32, [u32; 3]), u32> = HashMap::new();
        for (k, &i) in self.indices.iter().enumerate() {
            let t = k / 3;
            let nf = face_n[t].normalize_or_zero();
            let mut sum = Vec3::ZERO;
            for &g in &faces_of[&weld[i as usize]] {
                let ng = face_n[g as usize];
                if nf.dot(ng.normalize_or_zero()) >= cos_crease {
                    sum += ng;
                }
            }
            let n = if sum.length_squared() > 0.0 { sum.normalize() } else { nf };
            let key = (i, [n.x.to_bits(), n.y.to_bits(), n.z.to_bits()]);
            let idx = *unique.entry(key).or_insert_with(|| {
                positions.push(self.positions[i as usize]);
                normals.push(n);
                (positions.len() - 1) as u32
            });
            indices.push(idx);
        }
        self.positions = positions;
        self.normals = normals;
        self.indices = indices;
    }

    /// Edges used by exactly one triangle, with vertices identified by position. Parity
    /// voxelization assumes none: each is a hole that a view ray can slip through, flipping the
    /// inside and outside of everything behind it along that ray (paper §9).
    pub fn boundary_edge_count(&self) -> usize {
        self.components().iter().map(|c| c.boundary_edges).sum()
    }
}

/// One connected piece of a mesh (triangles joined through shared, welded vertices) and
/// whether it is closed.
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    /// Its triangles, as indices into the mesh's triangle list, ascending.
    pub triangles: Vec<u32>,
    /// Every edge is shared by exactly two of its triangles with opposite winding, after welding
    /// equal positions: a watertight, consistently oriented surface, which parity voxelizes right.
    pub closed: bool,
    pub bounds: Bounds,
    /// Distinct edges, and those used by one triangle only (holes' rims).
    pub edges: usize,
    pub boundary_edges: usize,
    /// Edges used by an odd number of triangles, three or more: a sheet joined to the rest along
    /// them, as a partition meets a wall in a T. Parity flips once at such a sheet, so every
    /// column through it is inverted behind it, wherever the holes are.
    pub branching_edges: usize,
}

/// An open component whose boundary edges are at most this fraction of its edges, and which has no
/// branching edges ([`Component::branching_edges`]), is taken for a solid with a few holes (a scan
/// with an open base, a game model with seams): it is voxelized by parity with its inverted tail
/// clipped. Measured on the shared models: the bunny 0.2%, the helmet's two large parts 0.1% and
/// 0.4%, the teapot's parts 3–5%; the open pieces of the built-in scenes (planes, lidless boxes,
/// open slabs) 23–80%. A building welded into one mesh can have as few (Dabrovic's Sponza: 3.3%)
/// and still bound no volume: its 78 edges shared by three triangles make it a sheet.
pub const NEARLY_CLOSED_FRACTION: f64 = 0.05;

/// What a component is, for its voxelization (see `voxelize`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ComponentKind {
    /// Watertight: parity, exactly as the paper.
    Closed,
    /// A few holes and no branching edges: parity, its tail past the last surface clipped.
    NearlyClosed,
    /// A surface that bounds no volume (a plane, a lidless box, an open slab): shells only.
    Sheet,
}

impl Component {
    pub fn kind(&self) -> ComponentKind {
        if self.closed {
            ComponentKind::Closed
        } else if self.branching_edges == 0 && self.boundary_edges as f64 <= NEARLY_CLOSED_FRACTION * self.edges as f64 {
            ComponentKind::NearlyClosed
        } else {
            ComponentKind::Sheet
        }
    }
}

/// How many components of each kind a mesh has ([`Mesh::components`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ComponentCounts {
    pub closed: usize,
    /// Every component that is not closed: the nearly closed ones and the sheets.
    pub open: usize,
    /// Of the open ones, those with a few holes ([`ComponentKind::NearlyClosed`]).
    pub nearly_closed: usize,
}

impl ComponentCounts {
    pub fn of(components: &[Component]) -> ComponentCounts {
        let count = |k: ComponentKind| components.iter().filter(|c| c.kind() == k).count();
        let closed = count(ComponentKind::Closed);
        ComponentCounts { closed, open: components.len() - closed, nearly_closed: count(ComponentKind::NearlyClosed) }
    }

    /// The open components that bound no volume.
    pub fn sheets(&self) -> usize {
        self.open - self.nearly_closed
    }
}

impl Mesh {
    /// The mesh's connected components, classified closed or open (see [`Component::closed`]).
    /// Degenerate triangles (two corners at one position) join their vertices but have no edges
    /// of their own. Components come in the order of their first triangle.
    pub fn components(&self) -> Vec<Component> {
        let (weld, _) = weld_by_position(&self.positions);
        // Union-find over welded vertices, joined along every triangle.
        let mut parent: Vec<u32> = (0..self.positions.len() as u32).collect();
        fn find(parent: &mut [u32], mut i: u32) -> u32 {
            while parent[i as usize] != i {
                parent[i as usize] = parent[parent[i as usize] as usize];
                i = parent[i as usize];
            }
            i
        }
        for tri in self.indices.chunks_exact(3) {
            let a = find(&mut parent, weld[tri[0] as usize]);
            for &v in &tri[1..] {
                let b = find(&mut parent, weld[v as usize]);
                if a != b {
                    parent[b as usize] = a;
                }
            }
        }
        // Per undirected edge: how many triangles use it, and the sum of its directions (+1 for
        // a → b with a < b, −1 for b → a). Opposite winding in exactly two triangles sums to 0.
        let mut edges: HashMap<(u32, u32), (u32, i32)> = HashMap::new();
        for tri in self.indices.chunks_exact(3) {
            for e in 0..3 {
                let (a, b) = (weld[tri[e] as usize], weld[tri[(e + 1) % 3] as usize]);
                if a == b {
                    continue;
                }
                let entry = edges.entry((a.min(b), a.max(b))).or_default();
                entry.0 += 1;
                entry.1 += if a < b { 1 } else { -1 };
            }
        }
        let mut of_root: HashMap<u32, usize> = HashMap::new();
        let mut out: Vec<Component> = Vec::new();
        for (t, tri) in self.indices.chunks_exact(3).enumerate() {
            let root = find(&mut parent, weld[tri[0] as usize]);
            let k = *of_root.entry(root).or_insert_with(|| {
                out.push(Component {
                    triangles: Vec::new(),
                    closed: true,
                    bounds: Bounds::EMPTY,
                    edges: 0,
                    boundary_edges: 0,
                    branching_edges: 0,
                });
                out.len() - 1
            });
            let c = &mut out[k];
            c.triangles.push(t as u32);
            for e in 0..3 {
                c.bounds.grow(self.positions[tri[e] as usize]);
                let (a, b) = (weld[tri[e] as usize], weld[tri[(e + 1) % 3] as usize]);
                if a != b && edges[&(a.min(b), a.max(b))] != (2, 0) {
                    c.closed = false;
                }
            }
        }
        for (&(a, _), &(uses, _)) in &edges {
            let c = &mut out[of_root[&find(&mut parent, a)]];
            c.edges += 1;
            c.boundary_edges += usize::from(uses == 1);
            c.branching_edges += usize::from(uses >= 3 && uses % 2 == 1);
        }
        out
    }
}

/// Maps each vertex to the first vertex with bit-identical position; returns the map and the
/// number of distinct positions.
fn weld_by_position(positions: &[Vec3]) -> (Vec<u32>, usize) {
    let mut first: HashMap<[u32; 3], u32> = HashMap::with_capacity(positions.len());
    let map = positions
        .iter()
        .enumerate()
        .map(|(i, p)| *first.entry([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).or_insert(i as u32))
        .collect();
    (map, first.len())
}

/// The smallest scene, by its bounding box's diagonal, that vsao renders as it renders the same
/// scene at unit size (docs/estimator.md, "Scale").
pub const MIN_EXTENT: f32 = 5e-3;
/// The largest coordinate, and the largest diagonal, that vsao renders as it renders the same
/// scene at unit size (docs/estimator.md, "Scale").
pub const MAX_EXTENT: f32 = 1e10;

/// Refuses a scene too small or too large for f32, naming its extent.
pub(crate) fn check_extent(bounds: &Bounds) -> Result<()> {
    // In f64: a diagonal of f32 corners can underflow to 0 or overflow to infinity in f32.
    let diagonal = bounds.extent().as_dvec3().length();
    let farthest = bounds.min.abs().max(bounds.max.abs()).max_element();
    if !farthest.is_finite() || diagonal > f64::from(MAX_EXTENT) || farthest > MAX_EXTENT {
        return Err(Error::Scene(format!(
            "the scene's extent is too large: its bounding box's diagonal is {diagonal:.3e} and its farthest coordinate {farthest:.3e}, over the {MAX_EXTENT:e} vsao renders; scale it down"
        )));
    }
    if diagonal < f64::from(MIN_EXTENT) {
        return Err(Error::Scene(format!(
            "the scene's extent is too small: its bounding box's diagonal is {diagonal:.3e}, under the {MIN_EXTENT:e} vsao renders; scale it up"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_beyond_f32s_range_are_refused_naming_their_extent() {
        let cube = |s: f32| Bounds { min: Vec3::splat(s), max: Vec3::splat(2.0 * s) };
        for s in [MIN_EXTENT, 1.0, MAX_EXTENT / 4.0] {
            check_extent(&cube(s)).unwrap();
        }
        // A triangle at 1e-30 has a diagonal that squares to 0 in f32; at 1e30 one that squares
        // to infinity: both are named as they are.
        let tiny = check_extent(&cube(1e-30)).unwrap_err().to_string();
        assert!(tiny.contains("too small") && tiny.contains("1.732e-30"), "{tiny}");
        let huge = check_extent(&cube(1e30)).unwrap_err().to_string();
        assert!(huge.contains("too large") && huge.contains("1.732e30"), "{huge}");
    }

    fn quad() -> Mesh {
        Mesh { positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y], normals: vec![], indices: vec![0, 1, 2, 0, 2, 3] }
    }

    #[test]
    fn flat_quad_normals_point_along_winding() {
        let mut m = quad();
        m.compute_normals(DEFAULT_CREASE_ANGLE_DEG);
        assert_eq!(m.positions.len(), 4, "a flat quad needs no split vertices");
        for n in &m.normals {
            assert!((*n - Vec3::Z).length() < 1e-6, "{n:?}");
        }
    }

    /// A fin welded to a sphere along one of its edges leaves the sphere nearly closed by its holes'
    /// share (3 boundary edges of about 1,500) but branches it: a sheet. Two closed boxes sharing an
    /// edge use it four times, which parity voxelizes right: they stay unbranched.
    #[test]
    fn a_sheet_joined_along_an_edge_makes_its_component_a_sheet() {
        let sphere = crate::scene::shapes::uv_sphere(Vec3::ZERO, 1.0, 32, 16);
        let t = &sphere.indices[3 * 100..3 * 100 + 3];
        let (a, b) = (sphere.positions[t[0] as usize], sphere.positions[t[1] as usize]);
        let out = 0.5 * (a + b).normalize();
        let mut finned = sphere.clone();
        let n = finned.positions.len() as u32;
        finned.positions.extend([a, b, b + out, a + out]);
        finned.indices.extend([n, n + 1, n + 2, n, n + 2, n + 3]);
        let c = finned.components();
        assert_eq!(c.len(), 1, "the fin is welded to the sphere");
        assert_eq!((c[0].boundary_edges, c[0].branching_edges), (3, 1));
        assert!(c[0].boundary_edges as f64 <= NEARLY_CLOSED_FRACTION * c[0].edges as f64, "nearly closed by its holes alone");
        assert_eq!(c[0].kind(), ComponentKind::Sheet);
        let mut holed = sphere.clone();
        holed.indices.truncate(holed.indices.len() - 3);
        assert_eq!(holed.components()[0].kind(), ComponentKind::NearlyClosed);
        let boxes = crate::scene::shapes::cuboid(Vec3::ZERO, Vec3::ONE);
        let shared = crate::scene::shapes::transformed(boxes.clone(), Mat4::from_translation(Vec3::new(1.0, 1.0, 0.0)));
        let mut edge_to_edge = boxes;
        edge_to_edge.append(&shared);
        let c = edge_to_edge.components();
        assert_eq!(c.len(), 1, "the boxes share the edge x = y = 1");
        assert_eq!(c[0].branching_edges, 0);
        assert_eq!(c[0].kind(), ComponentKind::NearlyClosed);
    }

    #[test]
    fn quad_has_four_boundary_edges() {
        assert_eq!(quad().boundary_edge_count(), 4);
    }

    #[test]
    fn validate_rejects_bad_indices_and_nan() {
        let mut m = quad();
        m.compute_normals(30.0);
        assert!(m.validate().is_ok());
        let mut bad = m.clone();
        bad.indices[4] = 99;
        assert!(bad.validate().unwrap_err().to_string().contains("out of range"));
        let mut nan = m.clone();
        nan.positions[1].y = f32::NAN;
        assert!(nan.validate().unwrap_err().to_string().contains("non-finite"));
        let empty = Mesh::default();
        assert!(empty.validate().unwrap_err().to_string().contains("no triangles"));
    }

    #[test]
    fn mirroring_transform_keeps_faces_outward() {
        let mut m = quad();
        m.compute_normals(30.0);
        m.transform(Mat4::from_scale(Vec3::new(1.0, 1.0, -1.0)));
        let [a, b, c] = m.triangle(0);
        let face = (b - a).cross(c - a).normalize();
        assert!(face.dot(m.normals[0]) > 0.99);
        assert!((m.normals[0] + Vec3::Z).length() < 1e-6);
    }

    /// A box wound inside out from its normals is turned over whole, and stays closed; a box
    /// whose one vertex normal swings across its face keeps its winding; a well-wound one is left
    /// alone.
    #[test]
    fn components_wound_against_their_normals_are_turned_over() {
        let agree = |m: &Mesh| {
            (0..m.triangle_count()).all(|t| {
                let [a, b, c] = m.triangle(t);
                let sum: Vec3 = m.indices[3 * t..3 * t + 3].iter().map(|&i| m.normals[i as usize]).sum();
                (b - a).cross(c - a).dot(sum) > 0.0
            })
        };
        let good = crate::scene::shapes::cuboid(Vec3::ZERO, Vec3::ONE);
        assert!(agree(&good));
        let mut inside_out = good.clone();
        inside_out.append(&crate::scene::shapes::cuboid(Vec3::splat(2.0), Vec3::splat(3.0)));
        for tri in inside_out.indices[..36].chunks_exact_mut(3) {
            tri.swap(0, 1);
        }
        assert!(!agree(&inside_out));
        assert_eq!(inside_out.orient_to_normals(), 12, "the inside-out box only");
        assert!(agree(&inside_out));
        assert!(inside_out.components().iter().all(|c| c.closed));
        let mut swinging = good.clone();
        swinging.normals[0] = -swinging.normals[0];
        let before = swinging.indices.clone();
        assert_eq!(swinging.orient_to_normals(), 0);
        assert_eq!(swinging.indices, before);
        let mut unchanged = good.clone();
        assert_eq!(unchanged.orient_to_normals(), 0);
    }
}
