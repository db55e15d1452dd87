//! Artefacts the mean error hides, each measured where it shows against the reference: thin gaps
//! between fins, staircases along depth and convex edges, dark runs along creases.

mod common;

use glam::Vec3;
use vsao::image_io::AoImage;
use vsao::reference::RayScene;
use vsao::scene::builtin;
use vsao::{Method, Scene, Settings, View};

/// A pixel's surface point in world space and its view depth; `None` on background.
type Surface = Option<(Vec3, f32)>;

/// The scene's vsao image at the defaults but for `radius`, its reference at `spp`, and the world
/// position and view depth of each covered pixel (from the reference's depth, the same rays).
fn render_pair(scene: &Scene, size: u32, radius: f32, spp: u32) -> (AoImage, AoImage, Vec<Surface>, View) {
    let mut r = common::renderer();
    let view = View::new(scene.camera.unwrap(), size, size);
    let s = Settings { radius, ..Settings::default() };
    let ao = common::render_ao(&mut r, &scene.mesh, &view, &s, Method::Vsao);
    let reference = RayScene::new(&scene.mesh).unwrap().render(&view, spp, radius, 1, &|_| {}).unwrap();
    let world_from_view = view.view_from_world.inverse();
    let world = (0..size * size)
        .map(|i| {
            let (x, y) = (i % size, i / size);
            let d = reference.depth.value[i as usize];
            reference.depth.covered[i as usize].then(|| (world_from_view.transform_point3(view.position_vs(x, y, d)), d))
        })
        .collect();
    (ao, reference.ao, world, view)
}

fn diagonal(scene: &Scene) -> f32 {
    scene.mesh.bounds().extent().length()
}

/// The fins' faces (the points above the block's top, y = 0.5: fin tops and the fronts seen
/// through the gaps, from several pixels wide down to under one) are neither darker nor lighter
/// than the reference on average, within 0.01, at 8% and 25% of the diagonal.
#[test]
fn thin_gaps_between_fins_match_the_reference() {
    let scene = builtin("fins").unwrap();
    for frac in [0.08, 0.25] {
        let radius = frac * diagonal(&scene);
        let (ao, reference, world, _) = render_pair(&scene, 256, radius, 256);
        let fins: Vec<usize> =
            (0..world.len()).filter(|&i| ao.covered[i] && reference.covered[i] && world[i].is_some_and(|(p, _)| p.y > 0.501)).collect();
        assert!(fins.len() > 2000, "the fins are in view: {} pixels", fins.len());
        let bias = fins.iter().map(|&i| ao.value[i] - reference.value[i]).sum::<f32>() / fins.len() as f32;
        let mae = fins.iter().map(|&i| (ao.value[i] - reference.value[i]).abs()).sum::<f32>() / fins.len() as f32;
        eprintln!("fins at {frac} of the diagonal: {} pixels, bias {bias:+.4}, mae {mae:.4}", fins.len());
        assert!(bias.abs() <= 0.01, "the fins are off the reference by {bias:+.4} on average at radius {radius}");
    }
}

/// The width of one pixel in world units at view depth `depth`.
fn pixel_footprint(view: &View, depth: f32) -> f32 {
    2.0 * depth * view.tan_half_fov().y / view.height as f32
}

/// No staircases at depth and convex edges: on the overlap scene's box tops, the error against
/// the reference within two pixels of a top edge is at most twice the error in the faces'
/// interior (six pixels or more from any edge), at 8% and 25% of the diagonal. The coarse levels'
/// texels, 8 pixels wide, must not show through as steps along the edges.
#[test]
fn box_edges_have_no_staircases() {
    let scene = builtin("overlap").unwrap();
    // The tops whose edges are all convex (the tall box's) or, for the low box, the two edges
    // away from the tall one: (height, x range, z range, which edges count).
    let tall = (1.4f32, (-1.2f32, 0.4f32), (-1.0f32, 0.6f32));
    let low = (0.8f32, (-0.3f32, 1.3f32), (-0.3f32, 1.3f32));
    let size = 192;
    for frac in [0.08, 0.25] {
        let radius = frac * diagonal(&scene);
        let (ao, reference, world, view) = render_pair(&scene, size, radius, 1024);
        let (mut band, mut interior) = (Vec::new(), Vec::new());
        for (i, p) in world.iter().enumerate() {
            let Some((p, depth)) = *p else { continue };
            if !ao.covered[i] {
                continue;
            }
            let px = pixel_footprint(&view, depth);
            let edge_distance = if (p.y - tall.0).abs() < 1e-3 {
                [p.x - tall.1 .0, tall.1 .1 - p.x, p.z - tall.2 .0, tall.2 .1 - p.z].into_iter().fold(f32::MAX, f32::min)
            } else if (p.y - low.0).abs() < 1e-3 && (p.x > tall.1 .1 + 0.3 || p.z > tall.2 .1 + 0.3) {
                // The low box's right (x = 1.3) and front (z = 1.3) edges, away from the tall box.
                (low.1 .1 - p.x).min(low.2 .1 - p.z)
            } else {
                continue;
            };
            let e = (ao.value[i] - reference.value[i]).abs();
            if edge_distance < 2.0 * px {
                band.push(e);
            } else if edge_distance > 6.0 * px {
                interior.push(e);
            }
        }
        assert!(band.len() > 150 && interior.len() > 500, "edges and faces in view: {} and {} pixels", band.len(), interior.len());
        let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
        let (b, f) = (mean(&band), mean(&interior));
        eprintln!(
            "overlap at {frac} of the diagonal: edge band {} pixels, error {b:.4}; interior {} pixels, error {f:.4}",
            band.len(),
            interior.len()
        );
        assert!(b <= 2.0 * f, "the box tops' edges are off the reference by {b:.4}, over twice the faces' {f:.4}");
    }
}

/// No dark runs along creases: in the default scene, on the floor within three pixels of the
/// foot of the back wall, the side wall, the crate and the pillar, no vsao pixel is more than 0.15
/// darker than the reference (512 spp: its own noise is at most 0.022 a pixel, so 0.15 is over six
/// of its standard deviations), at 8% and 25% of the diagonal.
#[test]
fn creases_have_no_dark_runs() {
    let scene = builtin("default").unwrap();
    // The footprints of the boxes standing on the floor (y = 0), as (x range, z range).
    let feet =
        [((-5.0f32, 5.0f32), (-4.0f32, -3.6f32)), ((-5.0, -4.6), (-3.6, 4.0)), ((1.0, 2.4), (-3.35, -1.95)), ((-0.6, 0.0), (0.2, 0.8))];
    for frac in [0.08, 0.25] {
        let radius = frac * diagonal(&scene);
        let (ao, reference, world, view) = render_pair(&scene, 256, radius, 512);
        let (mut band, mut worst) = (0, 0.0f32);
        for (i, p) in world.iter().enumerate() {
            let Some((p, depth)) = *p else { continue };
            if !ao.covered[i] || p.y.abs() > 1e-3 {
                continue;
            }
            // Distance on the floor to the nearest foot (0 inside one: not floor, but hidden).
            let to_foot = feet
                .iter()
                .map(|&((x0, x1), (z0, z1))| Vec3::new((x0 - p.x).max(p.x - x1).max(0.0), 0.0, (z0 - p.z).max(p.z - z1).max(0.0)).length())
                .fold(f32::MAX, f32::min);
            if to_foot < 3.0 * pixel_footprint(&view, depth) {
                band += 1;
                worst = worst.max(reference.value[i] - ao.value[i]);
            }
        }
        eprintln!("default scene's creases at {frac} of the diagonal: {band} pixels, darkest against the reference by {worst:.3}");
        assert!(band > 150, "the creases are in view: {band} pixels");
        assert!(worst <= 0.15, "a crease pixel is {worst:.3} darker than the reference at radius {radius}");
    }
}

/// No dark pixels at the silhouettes of smooth convex shapes: a coarse sphere (16 × 8 facets)
/// and a 16-sided smooth cylinder on their own, seen head on and from above at a grazing angle;
/// where the triangle faces the camera but its interpolated normal leans away, vsao's G-buffer
/// keeps the triangle's side as the reference does. No vsao or vsao-full pixel is more than 0.1
/// darker than the reference, whose value there is about 1 (the closed form for a convex shape).
#[test]
fn silhouettes_of_smooth_convex_shapes_are_not_dark() {
    let mut r = common::renderer();
    let shapes = [
        ("sphere", vsao::scene::shapes::uv_sphere(Vec3::new(0.0, 0.5, 0.0), 0.5, 16, 8)),
        ("cylinder", common::smooth_cylinder(0.4, 1.0, 16)),
    ];
    for (name, mesh) in shapes {
        let rs = RayScene::new(&mesh).unwrap();
        for eye in [Vec3::new(0.0, 0.5, 3.0), Vec3::new(0.3, 2.8, 1.2)] {
            let view = View::new(common::camera(eye, Vec3::new(0.0, 0.5, 0.0), 40.0, 0.1, 10.0), 96, 96);
            let reference = rs.render(&view, 256, 0.5, 1, &|_| {}).unwrap().ao;
            for method in [Method::Vsao, Method::VsaoFull] {
                let s = Settings { radius: 0.5, ..Settings::default() };
                let ao = common::render_ao(&mut r, &mesh, &view, &s, method);
                let worst = (0..ao.value.len())
                    .filter(|&i| ao.covered[i] && reference.covered[i])
                    .map(|i| reference.value[i] - ao.value[i])
                    .fold(f32::MIN, f32::max);
                eprintln!("{name} from {eye}, {}: darkest against the reference by {worst:.3}", method.name());
                assert!(worst <= 0.1, "{name} from {eye}: a {} pixel {worst:.3} darker than the reference", method.name());
            }
        }
    }
}
