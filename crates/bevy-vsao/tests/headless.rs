//! The plugin in a Bevy app without a window, on whatever adapter there is (lavapipe in CI): the
//! AO Bevy's PBR reads against vsao's own render of the same view, the lit frames with and
//! without it, Bevy's SSAO kept from running, and a moving mesh's contact shadow.

#[path = "../examples/headless/app.rs"]
#[allow(dead_code)]
mod app;

use std::sync::{Arc, Mutex};

use app::Ao;
use bevy::pbr::{ScreenSpaceAmbientOcclusionResources, SsaoBindGroups};
use bevy::prelude::*;
use bevy::render::renderer::ViewQuery;
use bevy::render::sync_world::RenderEntity;
use bevy::render::RenderApp;
use bevy_vsao::Vsao;

/// One Bevy app at a time: each makes a device on the one adapter, and the tests' images are
/// small but the adapter (lavapipe) has two cores.
static ONE_APP: Mutex<()> = Mutex::new(());

fn one_app() -> std::sync::MutexGuard<'static, ()> {
    ONE_APP.lock().unwrap_or_else(|e| e.into_inner())
}

const W: u32 = 192;
const H: u32 = 144;

/// vsao's own render of the built-in default scene at `view`, as `vsao render` does it.
fn vsao_render(view: &app::View, settings: &vsao::Settings) -> vsao::image_io::AoImage {
    let scene = vsao::Scene::load("default").unwrap();
    let framed = scene.framed(false, view.width as f32 / view.height as f32);
    let v = |p: Vec3| vsao::glam::Vec3::from_array(p.to_array());
    let mut camera =
        vsao::Camera { eye: v(view.eye), target: v(view.target), up: v(view.up), fov_y_deg: view.fov_y_deg, near: 0.1, far: 10.0 };
    camera.fit_near_far(&framed.scene.mesh.bounds());
    let ctx = vsao::GpuContext::new_headless().unwrap();
    let geometry = vsao::SceneGeometry::upload(&ctx, &framed.scene.mesh).unwrap();
    let mut renderer = vsao::Renderer::new(ctx).unwrap();
    let view = vsao::View::new(camera, view.width, view.height);
    renderer.render(&vsao::FrameInput::new(&geometry, &view, settings, vsao::Method::Vsao)).unwrap();
    renderer.last_frame().read_ao().unwrap()
}

/// Linear luminance of an sRGB8 pixel.
fn luminance(rgba: &[u8], width: u32, (x, y): (u32, u32)) -> f64 {
    let i = 4 * (y * width + x) as usize;
    let lin = |c: u8| {
        let c = c as f64 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * lin(rgba[i]) + 0.7152 * lin(rgba[i + 1]) + 0.0722 * lin(rgba[i + 2])
}

/// The mean of `f` over the 5 × 5 pixels around `p`.
fn around(p: (u32, u32), f: impl Fn((u32, u32)) -> f64) -> f64 {
    let mut sum = 0.0;
    for dy in -2i32..=2 {
        for dx in -2i32..=2 {
            sum += f(((p.0 as i32 + dx) as u32, (p.1 as i32 + dy) as u32));
        }
    }
    sum / 25.0
}

/// Which views had Bevy's SSAO bind groups (without which its `ssao` system does not run) when
/// `Core3d` ran between the prepass and the main pass, by render entity.
#[derive(Resource, Clone, Default)]
struct SsaoSeen(Arc<Mutex<Vec<(Entity, bool)>>>);

fn record_ssao(view: ViewQuery<(Entity, Has<SsaoBindGroups>, Has<ScreenSpaceAmbientOcclusionResources>)>, seen: Res<SsaoSeen>) {
    let (entity, bind_groups, resources) = view.into_inner();
    if resources {
        seen.0.lock().unwrap().push((entity, bind_groups));
    }
}

#[test]
fn the_default_scene_in_bevy() {
    let _one = one_app();
    let mut app = app::app(false);
    let seen = SsaoSeen::default();
    app.sub_app_mut(RenderApp).insert_resource(seen.clone()).add_systems(
        bevy::core_pipeline::schedule::Core3d,
        record_ssao
            .after(bevy::core_pipeline::schedule::Core3dSystems::Prepass)
            .before(bevy::core_pipeline::schedule::Core3dSystems::MainPass),
    );
    app::lights(&mut app);
    let (view, radius) = app::default_scene(&mut app, W, H);
    let settings = vsao::Settings { radius, ..vsao::Settings::high() };
    let vsao = Vsao { settings, method: vsao::Method::Vsao };
    let cameras: Vec<_> = Ao::ALL.iter().enumerate().map(|(i, &ao)| app::camera(&mut app, &view, ao, &vsao, i as isize)).collect();
    app::run(&mut app, 3);
    let lit: Vec<Vec<u8>> = cameras.iter().map(|c| app::read_image(&mut app, &c.lit).2).collect();
    let [with_vsao, _, without] = [&lit[0], &lit[1], &lit[2]];

    // The AO the PBR read is vsao's render of the same view.
    let mut ao = app::read_ao(&mut app, cameras[0].ao_image.as_ref().unwrap());
    ao.covered = with_vsao.chunks_exact(4).map(|p| p[3] > 0).collect();
    let expected = vsao_render(&view, &settings);
    let m = vsao::compare::compare(&ao, &expected, None).unwrap();
    let covered_both = ao.covered.iter().zip(&expected.covered).filter(|(a, b)| **a && **b).count();
    assert!(covered_both as f64 > 0.9 * expected.covered.iter().filter(|&&c| c).count() as f64, "the two cover the same pixels");
    assert!(m.mae <= 0.01, "MAE {:.4} between the AO Bevy lit with and `vsao render` (bias {:+.4})", m.mae, m.bias);

    // Darker with vsao than without where the geometry meets (the floor at the back wall, beside
    // the sphere's foot), and the same on open floor.
    let ao_at = |p: (u32, u32)| expected.value[(p.1 * W + p.0) as usize] as f64;
    let ratio = |p: (u32, u32)| around(p, |q| luminance(with_vsao, W, q)) / around(p, |q| luminance(without, W, q));
    for (name, world) in [("the floor–wall crease", Vec3::new(3.5, 0.02, -3.55)), ("the sphere's foot", Vec3::new(-2.2, 0.0, 1.3))] {
        let p = app::pixel(&view, world).unwrap();
        assert!(around(p, ao_at) < 0.85, "{name} is occluded in vsao's render ({:.3})", around(p, ao_at));
        assert!(ratio(p) < 0.93, "{name}: lit with vsao {:.3} of the frame without AO", ratio(p));
    }
    let open = app::pixel(&view, Vec3::new(0.8, 0.0, 3.2)).unwrap();
    assert!(around(open, ao_at) > 0.97, "the open floor is not occluded ({:.3})", around(open, ao_at));
    assert!((ratio(open) - 1.0).abs() < 0.02, "open floor: lit with vsao {:.3} of the frame without AO", ratio(open));

    // Bevy's SSAO ran for its own camera and not for vsao's.
    let entity = |c: &app::CameraImages| app.world().get::<RenderEntity>(c.camera).unwrap().id();
    let seen = seen.0.lock().unwrap();
    let had = |e: Entity| seen.iter().filter(|(v, _)| *v == e).map(|(_, b)| *b).collect::<Vec<_>>();
    assert_eq!(had(entity(&cameras[0])), vec![false; 3], "vsao's view: no SSAO bind groups in any of its 3 frames");
    assert_eq!(had(entity(&cameras[1])), vec![true; 3], "Bevy's SSAO camera kept its own");
}

#[test]
fn a_moved_mesh_moves_its_contact_shadow() {
    let _one = one_app();
    // The temporal preset, whose history must not keep the shadow where the cube was; first
    // without the top-up, so that both places' AO is the multiresolution's.
    let without = Vsao { settings: vsao::Settings { top_up: 0, ..Vsao::with_radius(1.0).settings }, ..Vsao::with_radius(1.0) };
    let [at_a_before, at_b_before, at_a_after, at_b_after] = moved_cube(&without);
    assert!(at_a_before < 0.9 && at_b_before > 0.97, "before: {at_a_before:.3} beside the cube, {at_b_before:.3} where it goes");
    // The scene and the view are mirror images about x = 0: on the frame after the move, each
    // place has the AO the other had, up to the frames' sample noise (their means over these 75
    // pixels differ by 0.003 from frame to frame), not a blend with the history of what stood there.
    assert!(
        (at_b_after - at_a_before).abs() < 0.01,
        "after: {at_b_after:.3} beside the cube where it went; {at_a_before:.3} where it stood"
    );
    assert!((at_a_after - at_b_before).abs() < 0.01, "after: {at_a_after:.3} where the cube was; {at_b_before:.3} before it came");

    // With the top-up the place the cube went to starts again from 64 more directions at the
    // full resolution, whose AO beside a face is vsao-full's, darker than the multiresolution's
    // blend of coarse texels: not the mirror of the other place's, but no lighter than it, as
    // the open floor's history there would make it. Where it was, the floor is open again.
    let [at_a_before, at_b_before, at_a_after, at_b_after] = moved_cube(&Vsao::with_radius(1.0));
    assert!(at_a_before < 0.9 && at_b_before > 0.97, "before: {at_a_before:.3} beside the cube, {at_b_before:.3} where it goes");
    assert!(
        at_b_after < at_a_before + 0.01,
        "after, with the top-up: {at_b_after:.3} where the cube went, {at_a_before:.3} where it stood"
    );
    assert!((at_a_after - at_b_before).abs() < 0.01, "after, with the top-up: {at_a_after:.3} where the cube was; {at_b_before:.3} before");
}

/// A cube over a floor, seen from above by a camera with `vsao`, moved from x = −1.5 to 1.5 after
/// six frames: the mean AO of the floor 0.15 beside its faces at each place (on the side away
/// from the other place, in front and behind), before the move and on the frame after it:
/// [at a, at b] before, then after.
fn moved_cube(vsao: &Vsao) -> [f64; 4] {
    let mut app = app::app(false);
    app::lights(&mut app);
    let material = app::grey(&mut app);
    let mut meshes = app.world_mut().resource_mut::<Assets<Mesh>>();
    let floor = meshes.add(Cuboid::new(8.0, 0.2, 8.0));
    let cube = meshes.add(Cuboid::new(0.8, 0.8, 0.8));
    app.world_mut().spawn((Mesh3d(floor), MeshMaterial3d(material.clone()), Transform::from_xyz(0.0, -0.1, 0.0)));
    let (a, b) = (Vec3::new(-1.5, 0.4, 0.0), Vec3::new(1.5, 0.4, 0.0));
    let moving = app.world_mut().spawn((Mesh3d(cube), MeshMaterial3d(material), Transform::from_translation(a))).id();
    // From above, so that the floor around the cube is in view on every side.
    let view = app::View { eye: Vec3::new(0.0, 7.0, 0.5), target: Vec3::ZERO, up: Vec3::NEG_Z, fov_y_deg: 50.0, width: W, height: H };
    let c = app::camera(&mut app, &view, Ao::Vsao, vsao, 0);
    let mean_ao = |ao: &vsao::image_io::AoImage, centre: Vec3, away: f32| {
        let points = [Vec3::new(0.55 * away, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.55), Vec3::new(0.0, 0.0, -0.55)];
        let mean = |d: Vec3| {
            let p = app::pixel(&view, centre.with_y(0.0) + d).unwrap();
            around(p, |(x, y)| ao.value[(y * W + x) as usize] as f64)
        };
        points.map(mean).iter().sum::<f64>() / 3.0
    };
    app::run(&mut app, 6);
    let before = app::read_ao(&mut app, c.ao_image.as_ref().unwrap());
    app.world_mut().get_mut::<Transform>(moving).unwrap().translation = b;
    app::run(&mut app, 1);
    let after = app::read_ao(&mut app, c.ao_image.as_ref().unwrap());
    [mean_ao(&before, a, -1.0), mean_ao(&before, b, 1.0), mean_ao(&after, a, -1.0), mean_ao(&after, b, 1.0)]
}
