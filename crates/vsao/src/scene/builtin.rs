//! Built-in procedural scenes. In the paper's scenes (`default`, `sphere`, `box`, `torus`, `wall`,
//! `plane`) and in `fins` every solid is closed and no two touch or overlap (boxes standing on
//! each other are one solid), so plain parity voxelizes them right. The open-geometry scenes
//! (`room`, `open-box`, `overlap`, `flipped-floor`) are as real files are: single-sided planes,
//! open slabs, overlapping solids and a floor wound upside down.

use std::f32::consts::TAU;

use glam::{Mat4, Vec3};

use super::{Mesh, Scene, DEFAULT_CREASE_ANGLE_DEG};
use crate::camera::Camera;

/// Names accepted by [`builtin`].
pub const BUILTIN_SCENES: &[&str] =
    &["default", "sphere", "box", "torus", "wall", "plane", "fins", "room", "cellar", "open-box", "overlap", "flipped-floor"];
/// The built-in scenes made of closed, non-overlapping solids only.
pub const CLOSED_SCENES: &[&str] = &["default", "sphere", "box", "torus", "wall", "plane", "fins"];

/// Gap left under curved solids resting on a floor, which would otherwise touch it along a point
/// or a circle, in world units (scenes are a few units big). Boxes stand on the floor without one:
/// in the paper's scenes they and the floor are one solid ([`shapes::box_union`]); in the open
/// scenes they are solids or sheets of their own whose bottoms lie on the floor. A slit between
/// a box and the floor would be seen as a dark line along the crease, truly so.
const GAP: f32 = 0.01;

/// The built-in scene `name`, or `None` if there is no such scene.
///
/// - `default`: a floor with a back and a side wall, a sphere and a torus resting on the floor, a
///   crate in the crevice by the back wall and a pillar standing in front of the far wall — contact
///   occlusion, a corner, and the depth edge where screen-space AO draws halos;
/// - `sphere`, `box`, `torus`: one solid each, for tests;
/// - `wall`: a floor slab and a tall wall, the closed-form test case;
/// - `plane`: a floor slab alone;
/// - `fins`: a block on a floor with a dozen thin fins on top, their gaps from 1/75 to 1/10 of
///   the fins' height (`FIN_GAPS`): thin gaps a coarse texel spans, and whose faces see little
///   of the sky;
/// - `room`: a long interior of single-sided planes (floor, three walls, ceiling, each facing in;
///   the end behind the camera open), 26 long, a
///   table (an open slab: a top without an underside, on four closed legs) and chairs (open seats,
///   single-sided backs), seen across the room so that most of its length is out of view;
/// - `cellar`: a closed room of single-sided planes, 8 × 8 under a low ceiling (2.4), with a
///   crate by the far wall, seen from near the other wall: the ceiling above the camera, the
///   walls beside and behind it, are out of view and occlude most of what it sees;
/// - `open-box`: a box without its lid, four single-sided walls standing on a single-sided floor,
///   seen from above;
/// - `overlap`: two closed boxes that interpenetrate, on a floor slab;
/// - `flipped-floor`: a single-sided floor whose winding and normals both point down, away from
///   the camera above it, with a box and a sphere on it.
pub fn builtin(name: &str) -> Option<Scene> {
    let (mesh, camera) = match name {
        "default" => default_scene(),
        "sphere" => (shapes::uv_sphere(Vec3::ZERO, 1.0, 48, 24), None),
        "box" => (shapes::cuboid(Vec3::splat(-1.0), Vec3::splat(1.0)), None),
        "torus" => (shapes::torus(Vec3::ZERO, 1.0, 0.35, 64, 24), None),
        "wall" => wall_scene(),
        "plane" => (shapes::cuboid(Vec3::new(-4.0, -0.2, -4.0), Vec3::new(4.0, 0.0, 4.0)), None),
        "fins" => fins_scene(),
        "room" => room_scene(),
        "cellar" => cellar_scene(),
        "open-box" => open_box_scene(),
        "overlap" => overlap_scene(),
        "flipped-floor" => flipped_floor_scene(),
        _ => return None,
    };
    let mut scene = Scene::from_mesh(name, mesh).expect("built-in scenes are valid");
    scene.camera = camera;
    Some(scene)
}

fn default_scene() -> (Mesh, Option<Camera>) {
    let mut m = Mesh::default();
    // Floor slab (its top at y = 0), back wall, left wall, a crate close to the back wall (the
    // crevice between them) and a tall pillar well in front of it (a depth discontinuity against
    // a far surface): one solid, so that each stands on the floor with a crease at its foot.
    m.append(&shapes::box_union(&[
        (Vec3::new(-5.0, -0.3, -4.0), Vec3::new(5.0, 0.0, 4.0)),
        (Vec3::new(-5.0, 0.0, -4.0), Vec3::new(5.0, 3.5, -3.6)),
        (Vec3::new(-5.0, 0.0, -3.6), Vec3::new(-4.6, 3.5, 4.0)),
        (Vec3::new(1.0, 0.0, -3.6 + 0.25), Vec3::new(2.4, 1.4, -3.6 + 1.65)),
        (Vec3::new(-0.6, 0.0, 0.2), Vec3::new(0.0, 2.6, 0.8)),
    ]));
    // A sphere resting on the floor: contact occlusion under it.
    m.append(&shapes::uv_sphere(Vec3::new(-2.2, 0.9 + GAP, 0.6), 0.9, 64, 32));
    // A torus lying on the floor: occlusion inside its hole.
    m.append(&shapes::torus(Vec3::new(1.9, 0.3 + GAP, 1.2), 0.8, 0.3, 64, 24));
    let camera =
        Camera { eye: Vec3::new(0.8, 2.6, 8.0), target: Vec3::new(-0.2, 0.9, -0.5), up: Vec3::Y, fov_y_deg: 50.0, near: 0.5, far: 30.0 };
    (m, Some(camera))
}

/// The gaps between consecutive fins of the `fins` scene, front to back, in world units; the fins
/// are 0.02 thick and 0.6 tall.
pub const FIN_GAPS: [f32; 11] = [0.06, 0.05, 0.04, 0.035, 0.03, 0.025, 0.02, 0.016, 0.013, 0.01, 0.008];

/// A block on a floor slab with twelve fins standing on it across its width, facing the camera,
/// which looks down at them from the front: each gap is seen as a slit from a few pixels wide
/// down to under one at 512² (and from several depth bins deep down to one), and the fins' front
/// faces deep in the narrow gaps are dark while their tops are open.
fn fins_scene() -> (Mesh, Option<Camera>) {
    let (thickness, height, top) = (0.02, 0.6, 0.5);
    let mut boxes = vec![(Vec3::new(-3.0, -0.2, -2.0), Vec3::new(3.0, 0.0, 2.0)), (Vec3::new(-1.5, 0.0, -1.0), Vec3::new(1.5, top, 1.0))];
    let mut z = 0.8;
    for gap in std::iter::once(0.0).chain(FIN_GAPS) {
        z -= gap;
        boxes.push((Vec3::new(-1.4, top, z - thickness), Vec3::new(1.4, top + height, z)));
        z -= thickness;
    }
    let camera =
        Camera { eye: Vec3::new(1.4, 3.4, 5.2), target: Vec3::new(0.0, 0.5, 0.1), up: Vec3::Y, fov_y_deg: 40.0, near: 0.5, far: 20.0 };
    (shapes::box_union(&boxes), Some(camera))
}

/// A floor and a tall, long wall standing on it, for the half-space closed form: seen from above
/// so the floor at distance d from the wall is visible for a range of d.
fn wall_scene() -> (Mesh, Option<Camera>) {
    let m = shapes::box_union(&[
        (Vec3::new(-6.0, -0.5, -3.0), Vec3::new(6.0, 0.0, 6.0)),
        (Vec3::new(-6.0, 0.0, -3.0), Vec3::new(6.0, 8.0, -2.0)),
    ]);
    let camera =
        Camera { eye: Vec3::new(0.0, 9.0, 4.0), target: Vec3::new(0.0, 0.0, 0.0), up: Vec3::Y, fov_y_deg: 40.0, near: 1.0, far: 20.0 };
    (m, Some(camera))
}

/// A table with an open top slab (no underside) on four closed legs, its top `height` above
/// `center.y` (the floor), `size.x` by `size.z`.
fn table(m: &mut Mesh, center: Vec3, size: Vec3, height: f32) {
    let (hx, hz, top) = (size.x / 2.0, size.z / 2.0, 0.04);
    let c = Vec3::new(center.x, center.y + height, center.z);
    m.append(&shapes::cuboid_without(c - Vec3::new(hx, top, hz), c + Vec3::new(hx, 0.0, hz), &[shapes::Face::Bottom]));
    let leg = 0.05;
    for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let p = Vec3::new(center.x + sx * (hx - 2.0 * leg), center.y, center.z + sz * (hz - 2.0 * leg));
        m.append(&shapes::cuboid(p - Vec3::new(leg / 2.0, 0.0, leg / 2.0), p + Vec3::new(leg / 2.0, height - top, leg / 2.0)));
    }
}

/// A chair facing `facing` (+1: its back towards −z, −1: towards +z): an open seat on four
/// legs and a single-sided back.
fn chair(m: &mut Mesh, center: Vec3, facing: f32) {
    table(m, center, Vec3::new(0.45, 0.0, 0.45), 0.46);
    let back_z = center.z - facing * 0.24;
    // Facing the seat: u × v = +z·facing.
    m.append(&shapes::quad(
        Vec3::new(center.x - 0.22 * facing, center.y + 0.5, back_z),
        Vec3::new(0.44 * facing, 0.0, 0.0),
        Vec3::new(0.0, 0.45, 0.0),
    ));
}

/// The inside of the box from `min` to `max` as single-sided planes facing in: floor, ceiling, the
/// walls at min.x, max.x and min.z, and with `near_wall` the one at max.z.
fn inward_planes(min: Vec3, max: Vec3, near_wall: bool) -> Mesh {
    let (x0, x1, y0, y1, z0, z1) = (min.x, max.x, min.y, max.y, min.z, max.z);
    let (dx, dy, dz) = (x1 - x0, y1 - y0, z1 - z0);
    let mut m = Mesh::default();
    m.append(&shapes::quad(Vec3::new(x0, y0, z1), Vec3::new(dx, 0.0, 0.0), Vec3::new(0.0, 0.0, -dz)));
    m.append(&shapes::quad(Vec3::new(x0, y1, z0), Vec3::new(dx, 0.0, 0.0), Vec3::new(0.0, 0.0, dz)));
    m.append(&shapes::quad(Vec3::new(x0, y0, z0), Vec3::new(0.0, dy, 0.0), Vec3::new(0.0, 0.0, dz)));
    m.append(&shapes::quad(Vec3::new(x1, y0, z1), Vec3::new(0.0, dy, 0.0), Vec3::new(0.0, 0.0, -dz)));
    m.append(&shapes::quad(Vec3::new(x1, y0, z0), Vec3::new(0.0, dy, 0.0), Vec3::new(-dx, 0.0, 0.0)));
    if near_wall {
        m.append(&shapes::quad(Vec3::new(x0, y0, z1), Vec3::new(0.0, dy, 0.0), Vec3::new(dx, 0.0, 0.0)));
    }
    m
}

fn room_scene() -> (Mesh, Option<Camera>) {
    // The end behind the camera is open.
    let mut m = inward_planes(Vec3::new(-3.0, 0.0, -24.0), Vec3::new(3.0, 3.0, 2.0), false);
    // A table with chairs, in view; another, far down the room, out of it.
    for z in [-2.5, -16.5] {
        table(&mut m, Vec3::new(-1.2, 0.0, z), Vec3::new(1.8, 0.0, 0.9), 0.75);
        chair(&mut m, Vec3::new(-1.6, 0.0, z - 0.75), 1.0);
        chair(&mut m, Vec3::new(-0.8, 0.0, z + 0.75), -1.0);
    }
    let camera =
        Camera { eye: Vec3::new(2.4, 1.7, 0.8), target: Vec3::new(-3.0, 0.6, -1.6), up: Vec3::Y, fov_y_deg: 60.0, near: 0.1, far: 40.0 };
    (m, Some(camera))
}

fn cellar_scene() -> (Mesh, Option<Camera>) {
    let mut m = inward_planes(Vec3::new(-4.0, 0.0, -4.0), Vec3::new(4.0, 2.4, 4.0), true);
    m.append(&shapes::cuboid(Vec3::new(-1.6, 0.0, -3.6), Vec3::new(-0.6, 0.8, -2.8)));
    let camera =
        Camera { eye: Vec3::new(0.4, 1.3, 3.2), target: Vec3::new(0.0, 1.0, -4.0), up: Vec3::Y, fov_y_deg: 60.0, near: 0.1, far: 20.0 };
    (m, Some(camera))
}

fn open_box_scene() -> (Mesh, Option<Camera>) {
    let mut m = shapes::quad(Vec3::new(-4.0, 0.0, 4.0), Vec3::new(8.0, 0.0, 0.0), Vec3::new(0.0, 0.0, -8.0));
    // Four walls standing on the floor, which is the box's bottom: a bottom face of its own would
    // lie on the floor's plane, and two coincident surfaces seen through the open top would each
    // occlude the other's every ray.
    m.append(&shapes::cuboid_without(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 1.2, 1.0), &[shapes::Face::Top, shapes::Face::Bottom]));
    let camera =
        Camera { eye: Vec3::new(1.5, 4.5, 4.0), target: Vec3::new(0.0, 0.3, 0.0), up: Vec3::Y, fov_y_deg: 45.0, near: 0.5, far: 30.0 };
    (m, Some(camera))
}

fn overlap_scene() -> (Mesh, Option<Camera>) {
    let mut m = shapes::cuboid(Vec3::new(-4.0, -0.3, -4.0), Vec3::new(4.0, 0.0, 4.0));
    // Standing on the floor, each a solid of its own: their bottoms coincide with the floor's top.
    m.append(&shapes::cuboid(Vec3::new(-1.2, 0.0, -1.0), Vec3::new(0.4, 1.4, 0.6)));
    m.append(&shapes::cuboid(Vec3::new(-0.3, 0.0, -0.3), Vec3::new(1.3, 0.8, 1.3)));
    let camera =
        Camera { eye: Vec3::new(2.5, 3.0, 4.5), target: Vec3::new(0.0, 0.4, 0.0), up: Vec3::Y, fov_y_deg: 45.0, near: 0.5, far: 30.0 };
    (m, Some(camera))
}

fn flipped_floor_scene() -> (Mesh, Option<Camera>) {
    // Wound (and so normalled) downwards: its face looks away from the camera.
    let mut m = shapes::quad(Vec3::new(-4.0, 0.0, -4.0), Vec3::new(8.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 8.0));
    m.append(&shapes::cuboid(Vec3::new(-1.5, 0.0, -1.0), Vec3::new(-0.3, 1.0, 0.2)));
    m.append(&shapes::uv_sphere(Vec3::new(1.0, 0.7 + GAP, 0.3), 0.7, 48, 24));
    let camera =
        Camera { eye: Vec3::new(1.0, 3.5, 4.5), target: Vec3::new(0.0, 0.3, 0.0), up: Vec3::Y, fov_y_deg: 45.0, near: 0.5, far: 30.0 };
    (m, Some(camera))
}

/// Procedural solids with outward normals, and the open pieces real files are made of.
pub mod shapes {
    use super::*;

    /// A face of an axis-aligned box.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Face {
        Back,
        Front,
        Left,
        Right,
        Bottom,
        Top,
    }

    /// An axis-aligned box from `min` to `max`, with flat faces.
    pub fn cuboid(min: Vec3, max: Vec3) -> Mesh {
        box_faces(min, max, &[])
    }

    /// An axis-aligned box without the `missing` faces: an open, single-sided shell.
    pub fn cuboid_without(min: Vec3, max: Vec3, missing: &[Face]) -> Mesh {
        box_faces(min, max, missing)
    }

    /// A single-sided parallelogram from `origin` along `u` and `v`, facing `u × v`.
    pub fn quad(origin: Vec3, u: Vec3, v: Vec3) -> Mesh {
        with_normals(vec![origin, origin + u, origin + u + v, origin + v], vec![0, 1, 2, 0, 2, 3])
    }

    fn box_faces(min: Vec3, max: Vec3, missing: &[Face]) -> Mesh {
        let p = [
            Vec3::new(min.x, min.y, min.z),
            Vec3::new(max.x, min.y, min.z),
            Vec3::new(max.x, max.y, min.z),
            Vec3::new(min.x, max.y, min.z),
            Vec3::new(min.x, min.y, max.z),
            Vec3::new(max.x, min.y, max.z),
            Vec3::new(max.x, max.y, max.z),
            Vec3::new(min.x, max.y, max.z),
        ];
        // Counter-clockwise seen from outside, in the order of `Face`.
        let quads = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 4, 7, 3], [1, 2, 6, 5], [0, 1, 5, 4], [3, 7, 6, 2]];
        let faces = [Face::Back, Face::Front, Face::Left, Face::Right, Face::Bottom, Face::Top];
        let mut indices = Vec::with_capacity(36);
        for (q, f) in quads.iter().zip(faces) {
            if !missing.contains(&f) {
                indices.extend_from_slice(&[q[0], q[1], q[2], q[0], q[2], q[3]]);
            }
        }
        with_normals(p.to_vec(), indices)
    }

    /// The union of axis-aligned boxes, each `(min, max)`, as one closed solid with flat faces.
    /// Boxes that touch or overlap become one surface, so that where a wall stands on a floor
    /// there is a crease, and neither a slit between two solids nor two coincident faces. The
    /// boxes' bounds split space into a grid of cells; every face between a cell inside some box
    /// and one outside all of them is emitted, facing out. Faces meet along the grid's lines only,
    /// so the surface has no T-junctions.
    pub fn box_union(boxes: &[(Vec3, Vec3)]) -> Mesh {
        let axis = |a: usize| {
            let mut v: Vec<f32> = boxes.iter().flat_map(|(lo, hi)| [lo[a], hi[a]]).collect();
            v.sort_by(f32::total_cmp);
            v.dedup();
            v
        };
        let g = [axis(0), axis(1), axis(2)];
        let n = [g[0].len() - 1, g[1].len() - 1, g[2].len() - 1];
        let inside = |c: [i64; 3]| {
            if (0..3).any(|a| c[a] < 0 || c[a] >= n[a] as i64) {
                return false;
            }
            let centre = Vec3::from_array(std::array::from_fn(|a| 0.5 * (g[a][c[a] as usize] + g[a][c[a] as usize + 1])));
            boxes.iter().any(|(lo, hi)| centre.cmpgt(*lo).all() && centre.cmplt(*hi).all())
        };
        let mut m = Mesh::default();
        for i in 0..n[0] as i64 {
            for j in 0..n[1] as i64 {
                for k in 0..n[2] as i64 {
                    if !inside([i, j, k]) {
                        continue;
                    }
                    let c = [i as usize, j as usize, k as usize];
                    // A corner of the cell, by its grid indices along each axis: taken from the
                    // grid itself, so that faces which share a corner share its exact position.
                    let corner = |idx: [usize; 3]| Vec3::new(g[0][idx[0]], g[1][idx[1]], g[2][idx[2]]);
                    for a in 0..3 {
                        // The two other axes, in the order that makes the (b, d) winding face +a.
                        let (b, d) = ((a + 1) % 3, (a + 2) % 3);
                        for side in [-1i64, 1] {
                            let mut q = [i, j, k];
                            q[a] += side;
                            if inside(q) {
                                continue;
                            }
                            let at = |db: usize, dd: usize| {
                                let mut idx = c;
                                idx[a] += (side > 0) as usize;
                                idx[b] += db;
                                idx[d] += dd;
                                corner(idx)
                            };
                            let corners = if side > 0 {
                                vec![at(0, 0), at(1, 0), at(1, 1), at(0, 1)]
                            } else {
                                vec![at(0, 0), at(0, 1), at(1, 1), at(1, 0)]
                            };
                            m.append(&with_normals(corners, vec![0, 1, 2, 0, 2, 3]));
                        }
                    }
                }
            }
        }
        m
    }

    /// A latitude–longitude sphere, closed at the poles by triangle fans.
    pub fn uv_sphere(center: Vec3, radius: f32, segments: u32, rings: u32) -> Mesh {
        let mut positions = vec![center + Vec3::Y * radius];
        for r in 1..rings {
            let theta = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..segments {
                let phi = TAU * s as f32 / segments as f32;
                let d = Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin());
                positions.push(center + d * radius);
            }
        }
        positions.push(center - Vec3::Y * radius);
        let south = positions.len() as u32 - 1;
        let ring = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
        let mut indices = Vec::new();
        for s in 0..segments {
            indices.extend_from_slice(&[0, ring(1, s), ring(1, s + 1)]);
            indices.extend_from_slice(&[south, ring(rings - 1, s + 1), ring(rings - 1, s)]);
        }
        for r in 1..rings - 1 {
            for s in 0..segments {
                let (a, b, c, d) = (ring(r, s), ring(r, s + 1), ring(r + 1, s), ring(r + 1, s + 1));
                indices.extend_from_slice(&[a, c, d, a, d, b]);
            }
        }
        with_normals(positions, indices)
    }

    /// A torus around the +y axis, lying in the xz plane.
    pub fn torus(center: Vec3, major: f32, minor: f32, segments: u32, sides: u32) -> Mesh {
        let mut positions = Vec::new();
        for s in 0..segments {
            let phi = TAU * s as f32 / segments as f32;
            let axis = Vec3::new(phi.cos(), 0.0, -phi.sin());
            for k in 0..sides {
                let theta = TAU * k as f32 / sides as f32;
                positions.push(center + axis * (major + minor * theta.cos()) + Vec3::Y * minor * theta.sin());
            }
        }
        let at = |s: u32, k: u32| (s % segments) * sides + k % sides;
        let mut indices = Vec::new();
        for s in 0..segments {
            for k in 0..sides {
                let (a, b, c, d) = (at(s, k), at(s + 1, k), at(s, k + 1), at(s + 1, k + 1));
                indices.extend_from_slice(&[a, b, d, a, d, c]);
            }
        }
        with_normals(positions, indices)
    }

    /// Any mesh moved by `transform`.
    pub fn transformed(mut mesh: Mesh, transform: Mat4) -> Mesh {
        mesh.transform(transform);
        mesh
    }

    fn with_normals(positions: Vec<Vec3>, indices: Vec<u32>) -> Mesh {
        let mut m = Mesh { positions, normals: Vec::new(), indices };
        m.compute_normals(DEFAULT_CREASE_ANGLE_DEG);
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_solids_are_closed_and_outward() {
        for name in CLOSED_SCENES {
            let s = builtin(name).unwrap();
            assert_eq!(s.boundary_edges, 0, "{name} has holes");
            // Outward: the signed volume (divergence theorem) is positive.
            let vol: f32 = (0..s.mesh.triangle_count())
                .map(|t| {
                    let [a, b, c] = s.mesh.triangle(t);
                    a.dot(b.cross(c)) / 6.0
                })
                .sum();
            assert!(vol > 0.0, "{name} volume {vol}");
        }
    }

    /// Boxes that overlap, touch face to face or stand on each other unite into one closed,
    /// outward solid whose volume is the union's, with faces only where inside meets outside.
    #[test]
    fn box_union_is_one_closed_solid() {
        let boxes = [
            (Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 0.1, 1.0)),
            (Vec3::new(0.3, 0.1, 0.2), Vec3::new(0.5, 1.0, 0.4)),
            (Vec3::new(0.4, 0.5, 0.3), Vec3::new(1.7, 0.7, 0.9)),
        ];
        let m = shapes::box_union(&boxes);
        let s = Scene::from_mesh("union", m).unwrap();
        assert_eq!(s.boundary_edges, 0);
        assert_eq!(s.mesh.components().len(), 1);
        let volume: f32 = (0..s.mesh.triangle_count())
            .map(|t| {
                let [a, b, c] = s.mesh.triangle(t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        // 0.2 + 0.036 + 0.156, less the 0.1 × 0.2 × 0.1 where the last two overlap.
        assert!((volume - (0.2 + 0.036 + 0.156 - 0.002)).abs() < 1e-5, "volume {volume}");
        // No face inside the union: none lies on the plane y = 0.1 within the pillar's foot.
        for t in 0..s.mesh.triangle_count() {
            let c = s.mesh.triangle(t).iter().sum::<Vec3>() / 3.0;
            assert!(!((c.y - 0.1).abs() < 1e-6 && (0.3..0.5).contains(&c.x) && (0.2..0.4).contains(&c.z)), "an inner face at {c}");
        }
    }

    #[test]
    fn box_keeps_flat_faces() {
        let m = shapes::cuboid(Vec3::ZERO, Vec3::ONE);
        assert_eq!(m.positions.len(), 24, "each corner splits into three flat-shaded vertices");
        for n in &m.normals {
            assert!((n.abs().max_element() - 1.0).abs() < 1e-6, "tilted normal {n}");
        }
    }

    #[test]
    fn sphere_normals_are_radial() {
        let m = shapes::uv_sphere(Vec3::ONE, 2.0, 32, 16);
        for (p, n) in m.positions.iter().zip(&m.normals) {
            assert!(((*p - Vec3::ONE).normalize()).dot(*n) > 0.99);
        }
    }
}
