//! Built-in procedural scenes. Every solid is closed and no two solids touch or overlap, because
//! parity voxelization cancels where closed solids share space (inside both = even = empty).

use std::f32::consts::TAU;

use glam::{Mat4, Vec3};

use super::{Mesh, Scene, DEFAULT_CREASE_ANGLE_DEG};
use crate::camera::Camera;

/// Names accepted by [`builtin`].
pub const BUILTIN_SCENES: &[&str] = &["default", "sphere", "box", "torus", "wall", "plane"];

/// Gap left between solids that would otherwise touch, in world units (scenes are a few units big).
const GAP: f32 = 0.01;

/// The built-in scene `name`, or `None` if there is no such scene.
///
/// - `default`: a floor with a back and a side wall, a sphere and a torus resting on the floor, a
///   crate in the crevice by the back wall and a pillar standing in front of the far wall — contact
///   occlusion, a corner, and the depth edge where screen-space AO draws halos;
/// - `sphere`, `box`, `torus`: one solid each, for tests;
/// - `wall`: a floor slab and a tall wall, the closed-form test case;
/// - `plane`: a floor slab alone.
pub fn builtin(name: &str) -> Option<Scene> {
    let (mesh, camera) = match name {
        "default" => default_scene(),
        "sphere" => (shapes::uv_sphere(Vec3::ZERO, 1.0, 48, 24), None),
        "box" => (shapes::cuboid(Vec3::splat(-1.0), Vec3::splat(1.0)), None),
        "torus" => (shapes::torus(Vec3::ZERO, 1.0, 0.35, 64, 24), None),
        "wall" => wall_scene(),
        "plane" => (shapes::cuboid(Vec3::new(-4.0, -0.2, -4.0), Vec3::new(4.0, 0.0, 4.0)), None),
        _ => return None,
    };
    let mut scene = Scene::from_mesh(name, mesh).expect("built-in scenes are valid");
    scene.camera = camera;
    Some(scene)
}

fn default_scene() -> (Mesh, Option<Camera>) {
    let mut m = Mesh::default();
    // Floor slab, its top at y = 0.
    m.append(&shapes::cuboid(Vec3::new(-5.0, -0.3, -4.0), Vec3::new(5.0, 0.0, 4.0)));
    // Back wall and left wall, each standing a gap above the floor and apart from each other.
    m.append(&shapes::cuboid(Vec3::new(-5.0, GAP, -4.0), Vec3::new(5.0, 3.5, -3.6)));
    m.append(&shapes::cuboid(Vec3::new(-5.0, GAP, -3.6 + GAP), Vec3::new(-4.6, 3.5, 4.0)));
    // A sphere resting on the floor: contact occlusion under it.
    m.append(&shapes::uv_sphere(Vec3::new(-2.2, 0.9 + GAP, 0.6), 0.9, 64, 32));
    // A crate close to the back wall: the crevice between them.
    m.append(&shapes::cuboid(Vec3::new(1.0, GAP, -3.6 + 0.25), Vec3::new(2.4, 1.4, -3.6 + 1.65)));
    // A torus lying on the floor: occlusion inside its hole.
    m.append(&shapes::torus(Vec3::new(1.9, 0.3 + GAP, 1.2), 0.8, 0.3, 64, 24));
    // A tall pillar well in front of the back wall: a depth discontinuity against a far surface.
    m.append(&shapes::cuboid(Vec3::new(-0.6, GAP, 0.2), Vec3::new(0.0, 2.6, 0.8)));
    let camera =
        Camera { eye: Vec3::new(0.8, 2.6, 8.0), target: Vec3::new(-0.2, 0.9, -0.5), up: Vec3::Y, fov_y_deg: 50.0, near: 0.5, far: 30.0 };
    (m, Some(camera))
}

/// A floor and a tall, long wall standing on it, for the half-space closed form: seen from above
/// so the floor at distance d from the wall is visible for a range of d.
fn wall_scene() -> (Mesh, Option<Camera>) {
    let mut m = shapes::cuboid(Vec3::new(-6.0, -0.5, -3.0), Vec3::new(6.0, 0.0, 6.0));
    m.append(&shapes::cuboid(Vec3::new(-6.0, GAP, -3.0), Vec3::new(6.0, 8.0, -2.0)));
    let camera =
        Camera { eye: Vec3::new(0.0, 9.0, 4.0), target: Vec3::new(0.0, 0.0, 0.0), up: Vec3::Y, fov_y_deg: 40.0, near: 1.0, far: 20.0 };
    (m, Some(camera))
}

/// Closed procedural solids with outward normals.
pub mod shapes {
    use super::*;

    /// An axis-aligned box from `min` to `max`, with flat faces.
    pub fn cuboid(min: Vec3, max: Vec3) -> Mesh {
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
        // Counter-clockwise seen from outside.
        let quads = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 4, 7, 3], [1, 2, 6, 5], [0, 1, 5, 4], [3, 7, 6, 2]];
        let mut indices = Vec::with_capacity(36);
        for q in quads {
            indices.extend_from_slice(&[q[0], q[1], q[2], q[0], q[2], q[3]]);
        }
        with_normals(p.to_vec(), indices)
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
        for name in BUILTIN_SCENES {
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
