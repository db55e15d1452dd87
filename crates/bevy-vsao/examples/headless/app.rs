//! A Bevy app without a window that renders into images, driven frame by frame, and reads its
//! images back: the headless example's, shared with the crate's tests.

use bevy::camera::RenderTarget;
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::pbr::{ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionQualityLevel};
use bevy::prelude::*;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat, TextureUsages};
use bevy::render::renderer::{RenderDevice, RenderQueue};
use bevy::render::texture::GpuImage;
use bevy::render::RenderApp;
use bevy_vsao::{Vsao, VsaoAoImage, VsaoPlugin};

/// How a camera takes its AO.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ao {
    Vsao,
    /// Bevy's own SSAO at `High`.
    BevySsao,
    None,
}

impl Ao {
    pub const ALL: [Ao; 3] = [Ao::Vsao, Ao::BevySsao, Ao::None];

    pub fn name(self) -> &'static str {
        match self {
            Ao::Vsao => "vsao",
            Ao::BevySsao => "bevy-ssao",
            Ao::None => "no-ao",
        }
    }
}

/// Where the camera looks from, as vsao's CLI takes it.
#[derive(Clone, Copy, Debug)]
pub struct View {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    pub fov_y_deg: f32,
    pub width: u32,
    pub height: u32,
}

/// One camera's images: the lit frame and, for vsao's, the AO the PBR read.
pub struct CameraImages {
    pub ao: Ao,
    pub camera: Entity,
    pub lit: Handle<Image>,
    pub ao_image: Option<Handle<Image>>,
}

/// A headless app with vsao's plugin: Bevy's default plugins without a window or its event loop,
/// and without the log plugin where `log` is false (a test process makes several apps, and the
/// global logger can be set once).
pub fn app(log: bool) -> App {
    let mut app = App::new();
    let window = WindowPlugin {
        primary_window: None,
        exit_condition: bevy::window::ExitCondition::DontExit,
        close_when_requested: false,
        ..default()
    };
    // Vulkan, Metal or DX12 (as vsao's own CLI), not a GL adapter where both are installed; the
    // pipelines compiled before the frame that needs them, so that frame 0 is drawn in full.
    let render =
        bevy::render::RenderPlugin { render_creation: primary_backends().into(), synchronous_pipeline_compilation: true, ..default() };
    let mut plugins = DefaultPlugins.set(window).set(render).disable::<bevy::winit::WinitPlugin>();
    if !log {
        plugins = plugins.disable::<bevy::log::LogPlugin>();
    }
    app.add_plugins(plugins).add_plugins(VsaoPlugin);
    // The renderer is made asynchronously: wait for it, then finish the plugins as `App::run` does.
    while app.plugins_state() == bevy::app::PluginsState::Adding {
        bevy::tasks::tick_global_task_pools_on_main_thread();
    }
    app.finish();
    app.cleanup();
    app
}

/// The renderer's settings: `WGPU_BACKEND` where it is set, else Vulkan, Metal or DX12.
pub fn primary_backends() -> bevy::render::settings::WgpuSettings {
    use bevy::render::settings::{Backends, WgpuSettings};
    WgpuSettings { backends: Some(Backends::from_env().unwrap_or(Backends::PRIMARY)), ..default() }
}

/// A grey, rough material, so that the AO is seen on the ambient light alone.
pub fn grey(app: &mut App) -> Handle<StandardMaterial> {
    app.world_mut().resource_mut::<Assets<StandardMaterial>>().add(StandardMaterial {
        base_color: Color::srgb(0.8, 0.8, 0.8),
        perceptual_roughness: 1.0,
        reflectance: 0.1,
        ..default()
    })
}

/// A vsao mesh (world space) as a Bevy mesh asset.
pub fn bevy_mesh(app: &mut App, mesh: &vsao::Mesh) -> Handle<Mesh> {
    let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.to_array()).collect();
    let normals: Vec<[f32; 3]> = mesh.normals.iter().map(|n| n.to_array()).collect();
    let m = Mesh::new(bevy::mesh::PrimitiveTopology::TriangleList, bevy::asset::RenderAssetUsages::default())
        .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
        .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, normals)
        .with_inserted_indices(bevy::mesh::Indices::U32(mesh.indices.clone()));
    app.world_mut().resource_mut::<Assets<Mesh>>().add(m)
}

/// One directional light (with shadows) and an ambient light, the light AO darkens.
pub fn lights(app: &mut App) {
    app.insert_resource(GlobalAmbientLight { color: Color::WHITE, brightness: 900.0, ..default() });
    app.world_mut().spawn((
        DirectionalLight { illuminance: 500.0, shadow_maps_enabled: true, ..default() },
        Transform::from_xyz(3.0, 8.0, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

/// An image a camera renders into, that can be read back.
fn target_image(app: &mut App, view: &View) -> Handle<Image> {
    let mut image = Image::new_target_texture(view.width, view.height, TextureFormat::Rgba8UnormSrgb, None);
    image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    app.world_mut().resource_mut::<Assets<Image>>().add(image)
}

/// The image vsao's camera copies the AO its PBR read into (see [`VsaoAoImage`]).
fn ao_image(app: &mut App, view: &View) -> Handle<Image> {
    let size = Extent3d { width: view.width, height: view.height, depth_or_array_layers: 1 };
    let mut image = Image::new_uninit(size, TextureDimension::D2, TextureFormat::R32Float, bevy::asset::RenderAssetUsages::RENDER_WORLD);
    image.texture_descriptor.usage = TextureUsages::STORAGE_BINDING | TextureUsages::COPY_SRC | TextureUsages::TEXTURE_BINDING;
    app.world_mut().resource_mut::<Assets<Image>>().add(image)
}

/// A camera at `view` taking its AO by `ao`, rendering into an image of its own; `vsao` is the
/// component vsao's camera gets, `radius` Bevy's SSAO's.
pub fn camera(app: &mut App, view: &View, ao: Ao, vsao: &Vsao, order: isize) -> CameraImages {
    let lit = target_image(app, view);
    let transform = Transform::from_translation(view.eye).looking_at(view.target, view.up);
    let projection = Projection::Perspective(PerspectiveProjection { fov: view.fov_y_deg.to_radians(), near: 0.05, ..default() });
    let base = (
        Camera3d::default(),
        Camera { order, clear_color: ClearColorConfig::Custom(Color::NONE), ..default() },
        RenderTarget::Image(lit.clone().into()),
        transform,
        projection,
        Tonemapping::None,
        bevy::core_pipeline::tonemapping::DebandDither::Disabled,
        Msaa::Off,
    );
    let mut e = app.world_mut().spawn(base);
    let mut ao_handle = None;
    match ao {
        Ao::Vsao => {
            e.insert(vsao.clone());
        }
        Ao::BevySsao => {
            e.insert(ScreenSpaceAmbientOcclusion {
                quality_level: ScreenSpaceAmbientOcclusionQualityLevel::High,
                radius: vsao.settings.radius,
                ..default()
            });
        }
        Ao::None => {}
    }
    let camera = e.id();
    if ao == Ao::Vsao {
        let h = ao_image(app, view);
        app.world_mut().entity_mut(camera).insert(VsaoAoImage(h.clone()));
        ao_handle = Some(h);
    }
    CameraImages { ao, camera, lit, ao_image: ao_handle }
}

/// Runs `frames` frames, each rendered and waited for.
pub fn run(app: &mut App, frames: u32) {
    for _ in 0..frames {
        app.update();
        wait(app);
    }
}

/// Waits until the GPU has done what was submitted.
pub fn wait(app: &mut App) {
    let device = app.sub_app(RenderApp).world().resource::<RenderDevice>().wgpu_device().clone();
    device.poll(wgpu::PollType::wait_indefinitely()).expect("the device is lost");
}

/// The bytes of `image` as rendered last, row after row without padding.
pub fn read_image(app: &mut App, image: &Handle<Image>) -> (u32, u32, Vec<u8>) {
    let world = app.sub_app(RenderApp).world();
    let device = world.resource::<RenderDevice>().wgpu_device().clone();
    let queue: wgpu::Queue = (**world.resource::<RenderQueue>()).clone();
    let adapter = (**world.resource::<bevy::render::renderer::RenderAdapterInfo>()).clone();
    let gpu = world.resource::<RenderAssets<GpuImage>>().get(image.id()).expect("the image is on the GPU after a frame");
    // vsao's readback, on Bevy's device.
    let bytes = vsao::GpuContext::from_device(device, queue, adapter).read_texture(&gpu.texture).expect("the image reads back");
    (gpu.texture.width(), gpu.texture.height(), bytes)
}

/// An `R32Float` image read back as vsao's AO image: every pixel covered (the AO of background
/// pixels is 1, as vsao writes it).
pub fn read_ao(app: &mut App, image: &Handle<Image>) -> vsao::image_io::AoImage {
    let (width, height, bytes) = read_image(app, image);
    let value: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes);
    vsao::image_io::AoImage { width, height, covered: vec![true; value.len()], value }
}

/// vsao's built-in default scene as one Bevy mesh, and the camera vsao frames it with at the
/// view's size, and its default radius.
pub fn default_scene(app: &mut App, width: u32, height: u32) -> (View, f32) {
    let scene = vsao::Scene::load("default").expect("a built-in scene");
    let framed = scene.framed(false, width as f32 / height as f32);
    let mesh = bevy_mesh(app, &framed.scene.mesh);
    let material = grey(app);
    app.world_mut().spawn((Mesh3d(mesh), MeshMaterial3d(material), Transform::IDENTITY));
    let c = framed.camera;
    let v = |p: vsao::glam::Vec3| Vec3::from_array(p.to_array());
    (View { eye: v(c.eye), target: v(c.target), up: v(c.up), fov_y_deg: c.fov_y_deg, width, height }, framed.default_radius)
}

/// The pixel `p` (world space) falls on in `view`, if it is in front of the camera (for the tests).
#[allow(dead_code)]
pub fn pixel(view: &View, p: Vec3) -> Option<(u32, u32)> {
    let v = |p: Vec3| vsao::glam::Vec3::from_array(p.to_array());
    let camera = vsao::Camera { eye: v(view.eye), target: v(view.target), up: v(view.up), fov_y_deg: view.fov_y_deg, near: 0.05, far: 1e3 };
    let clip = camera.clip_from_view(view.width as f32 / view.height as f32) * camera.view_from_world() * v(p).extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let (x, y) = ((clip.x / clip.w * 0.5 + 0.5) * view.width as f32, (0.5 - clip.y / clip.w * 0.5) * view.height as f32);
    ((0.0..view.width as f32).contains(&x) && (0.0..view.height as f32).contains(&y)).then_some((x as u32, y as u32))
}
