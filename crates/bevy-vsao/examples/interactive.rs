//! vsao's built-in `default` scene in a window: drag with the left mouse button to orbit, scroll
//! to come closer, and press Space to cycle the AO between vsao, Bevy's SSAO (High) and none.
//! The window's title says which is on.
//!
//!     cargo run --manifest-path crates/bevy-vsao/Cargo.toml --release --ignore-rust-version --example interactive

use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::pbr::{ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionQualityLevel};
use bevy::prelude::*;
use bevy_vsao::{Vsao, VsaoPlugin};

/// The camera's orbit about the scene's centre of interest.
#[derive(Component)]
struct Orbit {
    target: Vec3,
    distance: f32,
    yaw: f32,
    pitch: f32,
}

/// Which AO is on, and the scene's AO radius.
#[derive(Resource)]
struct AoMode {
    index: usize,
    radius: f32,
}

const MODES: [&str; 3] = ["vsao", "Bevy SSAO (High)", "no AO"];

fn main() {
    App::new()
        .add_plugins(
            DefaultPlugins
                .set(WindowPlugin {
                    primary_window: Some(Window { title: title(0), resolution: (1024, 768).into(), ..default() }),
                    ..default()
                })
                // Vulkan, Metal or DX12, not a GL adapter where both are installed.
                .set(bevy::render::RenderPlugin { render_creation: backends().into(), ..default() }),
        )
        .add_plugins(VsaoPlugin)
        .insert_resource(GlobalAmbientLight { color: Color::WHITE, brightness: 900.0, ..default() })
        .add_systems(Startup, setup)
        .add_systems(Update, (orbit, cycle))
        .run();
}

fn backends() -> bevy::render::settings::WgpuSettings {
    use bevy::render::settings::{Backends, WgpuSettings};
    WgpuSettings { backends: Some(Backends::from_env().unwrap_or(Backends::PRIMARY)), ..default() }
}

fn title(mode: usize) -> String {
    format!("bevy_vsao: {} — Space cycles vsao, Bevy SSAO, none", MODES[mode])
}

fn setup(mut commands: Commands, mut meshes: ResMut<Assets<Mesh>>, mut materials: ResMut<Assets<StandardMaterial>>) {
    let scene = vsao::Scene::load("default").expect("a built-in scene");
    let framed = scene.framed(false, 4.0 / 3.0);
    let m = &framed.scene.mesh;
    let mesh = Mesh::new(bevy::mesh::PrimitiveTopology::TriangleList, bevy::asset::RenderAssetUsages::default())
        .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, m.positions.iter().map(|p| p.to_array()).collect::<Vec<_>>())
        .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, m.normals.iter().map(|n| n.to_array()).collect::<Vec<_>>())
        .with_inserted_indices(bevy::mesh::Indices::U32(m.indices.clone()));
    let material = materials.add(StandardMaterial {
        base_color: Color::srgb(0.8, 0.8, 0.8),
        perceptual_roughness: 1.0,
        reflectance: 0.1,
        ..default()
    });
    commands.spawn((Mesh3d(meshes.add(mesh)), MeshMaterial3d(material)));
    commands.spawn((
        DirectionalLight { illuminance: 500.0, shadow_maps_enabled: true, ..default() },
        Transform::from_xyz(3.0, 8.0, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    let c = framed.camera;
    let (eye, target) = (Vec3::from_array(c.eye.to_array()), Vec3::from_array(c.target.to_array()));
    let offset = eye - target;
    let orbit = Orbit { target, distance: offset.length(), yaw: offset.x.atan2(offset.z), pitch: (offset.y / offset.length()).asin() };
    commands.spawn((
        Camera3d::default(),
        Projection::Perspective(PerspectiveProjection { fov: c.fov_y_deg.to_radians(), near: 0.05, ..default() }),
        Transform::from_translation(eye).looking_at(target, Vec3::Y),
        Tonemapping::None,
        bevy::core_pipeline::tonemapping::DebandDither::Disabled,
        Msaa::Off,
        Vsao::with_radius(framed.default_radius),
        orbit,
    ));
    commands.insert_resource(AoMode { index: 0, radius: framed.default_radius });
}

fn orbit(
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    mut cameras: Query<(&mut Orbit, &mut Transform)>,
) {
    for (mut o, mut t) in &mut cameras {
        if buttons.pressed(MouseButton::Left) {
            o.yaw -= motion.delta.x * 0.005;
            o.pitch = (o.pitch + motion.delta.y * 0.005).clamp(-1.4, 1.4);
        }
        o.distance = (o.distance * (1.0 - 0.1 * scroll.delta.y)).clamp(0.5, 50.0);
        let dir = Vec3::new(o.yaw.sin() * o.pitch.cos(), o.pitch.sin(), o.yaw.cos() * o.pitch.cos());
        *t = Transform::from_translation(o.target + o.distance * dir).looking_at(o.target, Vec3::Y);
    }
}

fn cycle(
    keys: Res<ButtonInput<KeyCode>>,
    mut mode: ResMut<AoMode>,
    mut commands: Commands,
    cameras: Query<Entity, With<Orbit>>,
    mut windows: Query<&mut Window>,
) {
    if !keys.just_pressed(KeyCode::Space) {
        return;
    }
    mode.index = (mode.index + 1) % MODES.len();
    for camera in &cameras {
        let mut e = commands.entity(camera);
        match mode.index {
            0 => {
                e.insert(Vsao::with_radius(mode.radius));
            }
            1 => {
                e.remove::<Vsao>().insert(ScreenSpaceAmbientOcclusion {
                    quality_level: ScreenSpaceAmbientOcclusionQualityLevel::High,
                    radius: mode.radius,
                    ..default()
                });
            }
            _ => {
                e.remove::<(Vsao, ScreenSpaceAmbientOcclusion)>();
            }
        }
    }
    for mut w in &mut windows {
        w.title = title(mode.index);
    }
}
