//! The G-buffer pass against the CPU projection of known points.

mod common;

use glam::Vec3;
use vsao::scene::shapes;
use vsao::settings::DepthRange;
use vsao::{Method, SceneGeometry, Settings};

/// A unit sphere seen from z = 4: every covered pixel's depth must be the CPU ray–sphere hit
/// through that pixel's centre, and its normal the sphere's radial direction in view space.
#[test]
fn gbuffer_matches_cpu_ray_sphere_intersection() {
    let mut r = common::renderer();
    let mesh = shapes::uv_sphere(Vec3::ZERO, 1.0, 256, 128);
    let geometry = SceneGeometry::upload(r.context(), &mesh).unwrap();
    let cam = common::camera(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 40.0, 1.0, 10.0);
    let view = common::view(cam, 64, 48);
    let settings = Settings { bins: 128, depth_range: DepthRange::Camera, ..Settings::paper() };
    r.render(&vsao::FrameInput::new(&geometry, &view, &settings, Method::VsaoFull)).unwrap();
    let depth = r.last_frame().read_depth().unwrap();
    let normals = r.last_frame().read_normals().unwrap();
    let (mut checked, mut max_err) = (0, 0.0f32);
    for y in 0..48 {
        for x in 0..64 {
            // Camera at the origin of view space; the sphere's centre is at view z = −4.
            let dir = view.position_vs(x, y, 1.0);
            let centre = Vec3::new(0.0, 0.0, -4.0);
            let (a, b, c) = (dir.length_squared(), -2.0 * dir.dot(centre), centre.length_squared() - 1.0);
            let disc = b * b - 4.0 * a * c;
            let i = (y * 64 + x) as usize;
            if disc < 0.05 {
                // Miss, or too close to the silhouette for a tessellated sphere to agree.
                if disc < -0.05 {
                    assert!(!depth.covered[i], "pixel {x},{y} should be background");
                }
                continue;
            }
            let t = (-b - disc.sqrt()) / (2.0 * a);
            assert!(depth.covered[i], "pixel {x},{y} should be covered");
            // Tessellation with 256 segments keeps the surface within ~1e-4 of the sphere.
            let err = (depth.value[i] - t).abs();
            max_err = max_err.max(err);
            assert!(err < 2e-3, "depth at {x},{y}: gpu {} cpu {t}", depth.value[i]);
            let n_expected = (dir * t - centre).normalize();
            assert!(normals[i].dot(n_expected) > 0.999, "normal at {x},{y}: {:?} vs {n_expected}", normals[i]);
            checked += 1;
        }
    }
    assert!(checked > 300, "only {checked} pixels checked");
    eprintln!("checked {checked} pixels, max depth error {max_err}");
}

/// A point drawn at a known world position lands in the pixel the CPU projection names, with
/// row 0 at the top and +x to the right.
#[test]
fn image_orientation_follows_the_conventions() {
    let mut r = common::renderer();
    // A small box up and to the right of the view centre.
    let mesh = shapes::cuboid(Vec3::new(0.9, 0.5, -0.1), Vec3::new(1.1, 0.7, 0.1));
    let geometry = SceneGeometry::upload(r.context(), &mesh).unwrap();
    let cam = common::camera(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 50.0, 1.0, 10.0);
    let view = common::view(cam, 80, 60);
    let settings = Settings { bins: 128, ..Settings::paper() };
    r.render(&vsao::FrameInput::new(&geometry, &view, &settings, Method::VsaoFull)).unwrap();
    let depth = r.last_frame().read_depth().unwrap();
    let (px, _) = view.project_vs(view.view_from_world.transform_point3(Vec3::new(1.0, 0.6, 0.1)));
    assert!(px.x > 40.0 && px.y < 30.0, "upper right: {px}");
    assert!(depth.is_covered(px.x as u32, px.y as u32));
    assert!(!depth.is_covered(80 - 1 - px.x as u32, px.y as u32), "mirrored in x would be wrong");
    assert!(!depth.is_covered(px.x as u32, 60 - 1 - px.y as u32), "mirrored in y would be wrong");
}

/// The reference sees the G-buffer's surfaces: where a box crosses the near plane, both show what
/// lies behind the clipped part (the box's far faces), and nothing beyond the far plane.
#[test]
fn reference_primary_hits_are_the_gbuffers_between_near_and_far() {
    let mut r = common::renderer();
    // A box whose front face (z = 4) lies 0.3 from the eye, inside the near plane (0.5): both must
    // show its back face (z = 3.2, 1.1 away) through the clipped front; a floor reaches past the
    // far plane (12).
    let mut mesh = shapes::cuboid(Vec3::new(-0.3, -0.2, 3.2), Vec3::new(0.3, 0.2, 4.0));
    mesh.append(&shapes::cuboid(Vec3::new(-8.0, -1.2, -30.0), Vec3::new(8.0, -1.0, 6.0)));
    let geometry = SceneGeometry::upload(r.context(), &mesh).unwrap();
    let cam = common::camera(Vec3::new(0.0, 0.0, 4.3), Vec3::new(0.0, -0.3, -1.0), 70.0, 0.5, 12.0);
    let view = common::view(cam, 64, 64);
    let settings = Settings { bins: 128, guard_band: Some(0.0), ..Settings::default() };
    r.render(&vsao::FrameInput::new(&geometry, &view, &settings, Method::VsaoFull)).unwrap();
    let depth = r.last_frame().read_depth().unwrap();
    let reference = vsao::reference::RayScene::new(&mesh).unwrap().render(&view, 1, 0.1, 0, &|_| {}).unwrap().depth;
    let (mut agree, mut behind_near, mut disagree) = (0, 0, 0);
    for i in 0..64 * 64 {
        match (depth.covered[i], reference.covered[i]) {
            (true, true) => {
                let (a, b) = (depth.value[i], reference.value[i]);
                if (a - b).abs() <= 1e-3 * a.max(1.0) {
                    agree += 1;
                    behind_near += usize::from(a > 0.5 && a < 1.5);
                } else {
                    disagree += 1;
                }
            }
            (false, false) => agree += 1,
            _ => disagree += 1,
        }
    }
    eprintln!("{agree} pixels agree ({behind_near} on the clipped box), {disagree} differ");
    assert!(behind_near > 200, "the box must cover much of the view: {behind_near}");
    // Silhouette pixels may differ (tessellation and coverage): under 3%.
    assert!(disagree * 33 < 64 * 64, "{disagree} pixels differ between the G-buffer and the reference");
}

/// A coarse smooth sphere seen from above at a grazing angle: its side is decided by each
/// triangle, not by the interpolated normal, which at the silhouette can face away from the
/// camera though its triangle does not. Every covered pixel's normal lies within the tessellation's
/// angle of the true radial normal at its surface point (a normal turned inside out would be
/// opposite it).
#[test]
fn silhouette_normals_face_as_their_triangles() {
    let mut r = common::renderer();
    // 16 × 8 facets: 22.5° between neighbouring vertex normals.
    let mesh = shapes::uv_sphere(Vec3::ZERO, 1.0, 16, 8);
    let geometry = SceneGeometry::upload(r.context(), &mesh).unwrap();
    let cam = common::camera(Vec3::new(0.6, 3.6, 1.5), Vec3::ZERO, 40.0, 1.0, 10.0);
    let view = common::view(cam, 96, 96);
    let settings = Settings { bins: 128, guard_band: Some(0.0), ..Settings::default() };
    r.tools().voxelize(&geometry, &view, &settings).unwrap();
    let last = r.last_frame();
    let (depth, normals) = (last.read_depth().unwrap(), last.read_normals().unwrap());
    let centre = view.view_from_world.transform_point3(Vec3::ZERO);
    let (mut checked, mut worst_cos) = (0, 1.0f32);
    for y in 0..96 {
        for x in 0..96 {
            let i = (y * 96 + x) as usize;
            if !depth.covered[i] {
                continue;
            }
            let p = view.position_vs(x, y, depth.value[i]);
            let radial = (p - centre).normalize();
            worst_cos = worst_cos.min(normals[i].normalize().dot(radial));
            checked += 1;
        }
    }
    assert!(checked > 2000, "only {checked} pixels");
    // Within the 22.5° between vertex normals, and more for the facets' flatness: cos 30°.
    assert!(worst_cos > 30f32.to_radians().cos(), "a normal {:.1}° off the radial one", worst_cos.acos().to_degrees());
}

/// A floor whose vertex normals swing across its triangles, a third of them below its surface,
/// seen from above and from below its winding: every covered pixel's G-buffer normal is the
/// reference's at the hit through its centre (`vsao::reference::facing_normals`: turned over
/// with the triangle seen from behind, bent above the surface, the viewer's mirror clearing it).
#[test]
fn swinging_normals_follow_the_references_rule_from_either_side() {
    let mut r = common::renderer();
    let n = 10u32;
    let mut mesh = vsao::Mesh::default();
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (-1.0 + 2.0 * i as f32 / n as f32, -1.0 + 2.0 * j as f32 / n as f32);
            mesh.positions.push(Vec3::new(x, 0.0, z));
            let a = (j * (n + 1) + i) as f32 * 2.39996;
            let up = [0.9, 0.35, -0.3][((i + 2 * j) % 3) as usize];
            mesh.normals.push(Vec3::new(a.cos(), up, a.sin()).normalize());
        }
    }
    let w = n + 1;
    for j in 0..n {
        for i in 0..n {
            let k = j * w + i;
            // Wound so that (b − a) × (c − a) is +y.
            mesh.indices.extend([k, k + w, k + 1, k + 1, k + w, k + w + 1]);
        }
    }
    let geometry = SceneGeometry::upload(r.context(), &mesh).unwrap();
    let rays = vsao::reference::RayScene::new(&mesh).unwrap();
    let settings = Settings { bins: 128, guard_band: Some(0.0), ..Settings::default() };
    let (mut bent, mut worst) = (0, 1.0f32);
    for eye in [Vec3::new(0.5, 2.2, 2.4), Vec3::new(-0.4, -2.0, 2.6)] {
        let view = common::view(common::camera(eye, Vec3::ZERO, 50.0, 0.5, 10.0), 64, 64);
        r.tools().voxelize(&geometry, &view, &settings).unwrap();
        let last = r.last_frame();
        let (depth, normals) = (last.read_depth().unwrap(), last.read_normals().unwrap());
        let world_from_view = view.view_from_world.inverse();
        let mut covered = 0;
        for y in 0..64 {
            for x in 0..64 {
                let i = (y * 64 + x) as usize;
                let dir = world_from_view.transform_vector3(view.ray_vs(glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5))).normalize();
                let Some((t, tri)) = rays.closest_hit(eye, dir, 20.0) else {
                    continue;
                };
                if !depth.covered[i] {
                    continue;
                }
                covered += 1;
                let p = eye + dir * t;
                let [a, b, c] = mesh.triangle(tri);
                let face = (b - a).cross(c - a);
                let wa = (c - b).cross(p - b).dot(face) / face.length_squared();
                let wb = (a - c).cross(p - c).dot(face) / face.length_squared();
                let idx = &mesh.indices[3 * tri..3 * tri + 3];
                let [na, nb, nc] = [0, 1, 2].map(|k| mesh.normals[idx[k] as usize]);
                let shading = (wa * na + wb * nb + (1.0 - wa - wb) * nc).normalize();
                let (geo, want) = vsao::reference::facing_normals(face.normalize(), shading, dir);
                bent += usize::from(shading.dot(geo) < 0.0);
                let want = view.view_from_world.transform_vector3(want);
                let cos = normals[i].normalize().dot(want);
                worst = worst.min(cos);
                assert!(cos > 0.995, "eye {eye}, pixel {x},{y}: {:?} where the reference has {want}", normals[i]);
            }
        }
        assert!(covered > 1000, "only {covered} pixels from {eye}");
    }
    assert!(bent > 300, "only {bent} pixels' normals pointed below the surface");
    eprintln!("worst agreement cos {worst}, {bent} pixels bent up");
}
