//! Voxel-Space Ambient Occlusion (Penmatsa & Wyman 2012) for Bevy: a drop-in for Bevy's
//! screen-space AO, lit by Bevy's PBR.
//!
//! ```no_run
//! # use bevy_ecs::prelude::*;
//! # fn setup(mut commands: Commands) {
//! // With `VsaoPlugin` added to the app, a 3d camera takes vsao's AO in place of Bevy's SSAO:
//! commands.spawn((bevy_camera::Camera3d::default(), bevy_vsao::Vsao::with_radius(1.0)));
//! # }
//! ```
//!
//! # What it does each frame
//! - **Geometry** ([`geometry`]): every `Mesh3d` entity that is visible in the hierarchy (in view
//!   or not: what is out of view still occludes through vsao's world grid) is one instance of a
//!   draw of its mesh asset, whose positions, normals and indices are copied into buffers of
//!   vsao's own once (again when the asset changes). A mesh that moved moves its occlusion on the
//!   same frame: its instance moves in place (`SceneGeometry::set_instances`), and the world grid,
//!   which holds the occluders out of view, is built again once nothing moved for a frame; a mesh
//!   that comes or goes makes the geometry anew. Skinned meshes are left out: their copy would
//!   occlude in the rest pose.
//! - **The G-buffer**: vsao's own, drawn from those buffers with the camera's view, because it
//!   gives the occlusion the triangles' own normals beside the shading normals and a guard band
//!   around the view, which Bevy's prepass does not (docs/bevy.md).
//! - **The temporal path**: each frame carries Bevy's [`FrameCount`] as its index, the view's
//!   last frame as the previous view, Bevy's motion vectors, and the world boxes of the meshes
//!   that moved, came or went since the last frame (`FrameInput::with_changed_regions`), so that
//!   the history near them is dropped and a contact shadow follows its mesh. A mesh asset that
//!   changed is a camera cut.
//! - **Into the lighting**: the camera keeps Bevy's [`ScreenSpaceAmbientOcclusion`] component,
//!   so that Bevy makes its AO texture and binds it for the PBR (binding 17 of the mesh view
//!   group: multibounce, specular occlusion, the deferred path); vsao's AO is written into that
//!   texture after the prepass, and Bevy's own SSAO passes are kept from running (see below).
//! - **Errors** are logged once each and nothing panics: where vsao cannot run on the device,
//!   Bevy's own SSAO runs in its place; a frame vsao refuses (a bad setting, a scene too large
//!   for the device) leaves the AO texture as it was.
//!
//! # What this leans on of Bevy's internals (hence the exact `=0.20.1` pin)
//! - `ScreenSpaceAmbientOcclusionResources::screen_space_ambient_occlusion_texture`, a public
//!   field: the texture the PBR reads, made by Bevy's SSAO plugin in `PrepareResources` with
//!   `STORAGE_BINDING` usage, `R16Float` (or `R32Float` where the adapter cannot store `R16Float`).
//! - `SsaoBindGroups`, public: its absence is what keeps Bevy's `ssao` system (private, in
//!   `Core3d` between the prepass and the main pass) from running for the view. It is removed
//!   after `PrepareBindGroups` each frame.
//! - The `Core3d` schedule's sets: the AO is recorded after `Core3dSystems::Prepass` and before
//!   `Core3dSystems::MainPass`.

pub mod geometry;
mod pass;

use bevy_app::{App, Plugin};
use bevy_asset::{AssetEvent, AssetId, Assets, Handle};
use bevy_camera::{visibility::InheritedVisibility, Camera, Camera3d, Projection};
use bevy_core_pipeline::prepass::MotionVectorPrepass;
use bevy_diagnostic::FrameCount;
use bevy_ecs::prelude::*;
use bevy_image::Image;
use bevy_mesh::{skinning::SkinnedMesh, Mesh, Mesh3d};
use bevy_pbr::{ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionQualityLevel};
use bevy_render::{
    camera::TemporalJitter, sync_world::RenderEntity, view::Msaa, Extract, ExtractSchedule, Render, RenderApp, RenderSystems,
};
use bevy_transform::components::GlobalTransform;

pub use vsao::{Method, Preset, Settings};

/// Adds vsao's AO to every 3d camera with a [`Vsao`] component.
pub struct VsaoPlugin;

/// vsao's AO on a 3d camera, in place of Bevy's SSAO: its settings, with the radius in world
/// units, and the method.
///
/// It brings Bevy's [`ScreenSpaceAmbientOcclusion`] (for the texture and binding the PBR reads;
/// its own passes do not run while this is on) and with it the depth and normal prepasses; the
/// motion vector prepass, so that the history of what moves is found where it moved and is
/// clamped to the frame's neighbourhood where it changed (a mesh moving over a still floor leaves
/// no ghost of its contact shadow); and `Msaa::Off`, which Bevy's AO binding requires.
///
/// The frame's sample directions follow Bevy's [`FrameCount`] where the settings keep a history
/// or the camera has `TemporalJitter` (TAA), which then average them; otherwise every frame takes
/// frame 0's, a still image that does not flicker.
#[derive(Component, Clone, Debug)]
#[require(ScreenSpaceAmbientOcclusion, MotionVectorPrepass, Msaa = Msaa::Off)]
pub struct Vsao {
    pub settings: Settings,
    pub method: Method,
}

/// Bevy's default SSAO radius (0.5 × 1.457), so that swapping the component keeps the look's scale.
pub const DEFAULT_RADIUS: f32 = 0.7285;

impl Default for Vsao {
    /// The temporal preset ([`Settings::temporal`]): 4 directions a frame, blended into a
    /// history, at Bevy's default radius.
    fn default() -> Self {
        Vsao::with_radius(DEFAULT_RADIUS)
    }
}

impl Vsao {
    /// The temporal preset at `radius` world units.
    pub fn with_radius(radius: f32) -> Vsao {
        Vsao { settings: Settings { radius, ..Settings::temporal() }, method: Method::Vsao }
    }

    /// The preset of Bevy's quality level: `Low`, `Medium`, `High` and `Ultra` are vsao's presets
    /// of those names, each a still image a frame (no history); `Custom` takes its slice count for
    /// the directions a frame and the temporal preset's history.
    pub fn from_quality(level: ScreenSpaceAmbientOcclusionQualityLevel, radius: f32) -> Vsao {
        use ScreenSpaceAmbientOcclusionQualityLevel as Q;
        let settings = match level {
            Q::Low => Preset::Low.settings(),
            Q::Medium => Preset::Medium.settings(),
            Q::High => Preset::High.settings(),
            Q::Ultra => Preset::Ultra.settings(),
            Q::Custom { slice_count, .. } => Settings { samples: slice_count.max(1), ..Settings::temporal() },
        };
        Vsao { settings: Settings { radius, ..settings }, method: Method::Vsao }
    }
}

/// Copies, each frame, the AO texture Bevy's PBR read into this image (made by the caller:
/// `R32Float`, the view's size, with `STORAGE_BINDING` and `COPY_SRC` usage), to show it or read
/// it back with Bevy's `Readback`.
#[derive(Component, Clone, Debug)]
pub struct VsaoAoImage(pub Handle<Image>);

/// The render world's copy of a camera's [`Vsao`] this frame.
#[derive(Component, Clone)]
pub(crate) struct ExtractedVsao {
    pub settings: Settings,
    pub method: Method,
    /// The camera's pose and vertical field of view; near and far are fitted to the scene.
    pub camera: vsao::Camera,
    pub frame: u32,
    pub ao_image: Option<AssetId<Image>>,
}

impl Plugin for VsaoPlugin {
    fn build(&self, _app: &mut App) {}

    fn finish(&self, app: &mut App) {
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_resource::<pass::VsaoState>()
            .add_systems(ExtractSchedule, (extract_cameras, extract_meshes))
            .add_systems(
                Render,
                (
                    pass::prepare.in_set(RenderSystems::PrepareResources),
                    pass::skip_bevy_ssao.in_set(RenderSystems::Render).before(bevy_render::renderer::render_system),
                ),
            )
            .add_systems(
                bevy_core_pipeline::schedule::Core3d,
                pass::vsao
                    .after(bevy_core_pipeline::schedule::Core3dSystems::Prepass)
                    .before(bevy_core_pipeline::schedule::Core3dSystems::MainPass),
            );
    }
}

/// Puts each active 3d camera's [`Vsao`] on its render entity, and takes it off the others.
#[allow(clippy::type_complexity)] // Bevy's queries name their components in their types.
fn extract_cameras(
    mut commands: Commands,
    cameras: Extract<
        Query<(RenderEntity, &Camera, &Vsao, &GlobalTransform, &Projection, Option<&VsaoAoImage>, Has<TemporalJitter>), With<Camera3d>>,
    >,
    frame: Extract<Option<Res<FrameCount>>>,
    extracted: Query<Entity, With<ExtractedVsao>>,
) {
    // Bevy counts a frame once its main schedules have run, before it is extracted: the first
    // frame rendered sees 1. Its index is that less one, so that it is vsao's frame 0.
    let frame = frame.as_ref().map_or(0, |f| f.0.wrapping_sub(1));
    let mut seen = Vec::new();
    for (entity, camera, vsao, transform, projection, ao_image, jittered) in &cameras {
        let Projection::Perspective(p) = projection else {
            bevy_log::warn_once!("bevy_vsao: a camera without a perspective projection takes no AO");
            continue;
        };
        if !camera.is_active {
            continue;
        }
        let m = transform.to_matrix();
        let eye = vsao::glam::Vec3::from_array(m.w_axis.truncate().to_array());
        let forward = -vsao::glam::Vec3::from_array(m.z_axis.truncate().to_array()).normalize();
        let up = vsao::glam::Vec3::from_array(m.y_axis.truncate().to_array()).normalize();
        let camera = vsao::Camera { eye, target: eye + forward, up, fov_y_deg: p.fov.to_degrees(), near: p.near, far: p.near * 1e4 };
        commands.entity(entity).insert(ExtractedVsao {
            settings: vsao.settings,
            method: vsao.method,
            camera,
            frame: if vsao.settings.history > 0 || jittered { frame } else { 0 },
            ao_image: ao_image.map(|i| i.0.id()),
        });
        seen.push(entity);
    }
    for entity in &extracted {
        if !seen.contains(&entity) {
            commands.entity(entity).remove::<ExtractedVsao>();
        }
    }
}

/// Reads the mesh assets the render world has no copy of yet, and every visible mesh entity's
/// asset and transform, into [`pass::VsaoState`].
#[allow(clippy::type_complexity)] // Bevy's queries name their components in their types.
fn extract_meshes(
    mut state: ResMut<pass::VsaoState>,
    meshes: Extract<Query<(Entity, &Mesh3d, &GlobalTransform, &InheritedVisibility, Has<SkinnedMesh>)>>,
    assets: Extract<Res<Assets<Mesh>>>,
    mut events: Extract<bevy_ecs::message::MessageReader<AssetEvent<Mesh>>>,
) {
    for event in events.read() {
        if let AssetEvent::Modified { id } | AssetEvent::Removed { id } = event {
            // Read again when next seen: it may now be drawable, or differ.
            state.geometry.forget(*id);
            state.skipped.remove(id);
        }
    }
    state.instances.clear();
    for (entity, mesh, transform, visibility, skinned) in &meshes {
        if !visibility.get() {
            continue;
        }
        if skinned {
            // Its copy would occlude in the rest pose, not where the skeleton puts it.
            bevy_log::warn_once!("bevy_vsao: skinned meshes cast no AO (vsao draws meshes rigidly, by their transform)");
            continue;
        }
        let id = mesh.0.id();
        if state.skipped.contains(&id) {
            continue;
        }
        if !state.geometry.meshes.contains_key(&id) && !state.pending.iter().any(|(p, _)| *p == id) {
            let Some(asset) = assets.get(id) else { continue };
            match geometry::mesh_data(asset) {
                Ok(data) => state.pending.push((id, data)),
                Err(why) => {
                    if state.skipped.insert(id) {
                        bevy_log::warn!("bevy_vsao: mesh {id:?} casts no AO: {why}");
                    }
                    continue;
                }
            }
        }
        let m = vsao::glam::Mat4::from_cols_array(&transform.to_matrix().to_cols_array());
        state.instances.push((entity, id, m));
    }
}
