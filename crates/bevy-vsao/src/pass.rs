//! The render world's side: vsao's renderer on Bevy's device, the geometry's upload, and the
//! `Core3d` system that records vsao's frame into Bevy's encoder and stores its AO in the
//! texture Bevy's PBR reads.

use std::collections::{HashMap, HashSet};

use bevy_asset::AssetId;
use bevy_core_pipeline::prepass::ViewPrepassTextures;
use bevy_ecs::prelude::*;
use bevy_mesh::Mesh;
use bevy_pbr::{ScreenSpaceAmbientOcclusionResources, SsaoBindGroups};
use bevy_render::{
    camera::ExtractedCamera,
    render_asset::RenderAssets,
    renderer::{RenderAdapterInfo, RenderContext, RenderDevice, RenderQueue, ViewQuery},
    texture::GpuImage,
};

use crate::geometry::{Geometry, Instance, MeshData, UploadedMesh};
use crate::ExtractedVsao;

/// vsao's state in the render world.
#[derive(Resource, Default)]
pub(crate) struct VsaoState {
    renderer: Option<vsao::Renderer>,
    pub geometry: Geometry,
    /// Mesh assets read this frame, to upload.
    pub pending: Vec<(AssetId<Mesh>, MeshData)>,
    /// Mesh assets vsao cannot draw (said once each).
    pub skipped: HashSet<AssetId<Mesh>>,
    /// This frame's visible mesh entities.
    pub instances: Vec<Instance>,
    views: HashMap<Entity, ViewState>,
    /// The AO's store pass, for each format it stores into.
    store: HashMap<wgpu::TextureFormat, StorePass>,
    /// The last error said, so that a failing frame is reported once, not every frame.
    last_error: Option<String>,
}

/// The compute pass that stores the AO into a texture of one format.
struct StorePass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

/// One camera's vsao targets and history, and the view of its last frame.
#[derive(Default)]
struct ViewState {
    targets: vsao::ViewTargets,
    previous: Option<vsao::View>,
}

impl VsaoState {
    fn report(&mut self, what: &str, e: impl std::fmt::Display) {
        let line = format!("bevy_vsao: {what}: {e}");
        if self.last_error.as_deref() != Some(line.as_str()) {
            bevy_log::error!("{line}");
            self.last_error = Some(line);
        }
    }
}

/// Makes vsao's renderer on Bevy's device on the first frame, drops the targets and history of
/// the views that take no vsao this frame (a camera gone, made inactive, or without `Vsao`: one
/// that comes back starts a new history), uploads the meshes read this frame and brings the
/// geometry up to this frame's instances.
pub(crate) fn prepare(
    mut state: ResMut<VsaoState>,
    views: Query<Entity, With<ExtractedVsao>>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    adapter: Res<RenderAdapterInfo>,
) {
    let state = &mut *state;
    state.views.retain(|entity, _| views.contains(*entity));
    if state.renderer.is_none() {
        let ctx = vsao::GpuContext::from_device(device.wgpu_device().clone(), (**queue).clone(), (**adapter).clone());
        match vsao::Renderer::new(ctx) {
            Ok(r) => state.renderer = Some(r),
            Err(e) => return state.report("vsao cannot run on this device", e),
        }
    }
    for (id, data) in state.pending.drain(..) {
        state.geometry.meshes.insert(id, UploadedMesh::new(device.wgpu_device(), &data));
    }
    let ctx = state.renderer.as_ref().expect("made above").context().clone();
    let instances = std::mem::take(&mut state.instances);
    if let Err(e) = state.geometry.update(&ctx, instances) {
        state.report("the scene's geometry", e);
    }
}

/// Keeps Bevy's own SSAO passes from running on the views vsao renders: its `ssao` system needs
/// the view's `SsaoBindGroups`, made in `PrepareBindGroups`. Where vsao cannot run on the device,
/// Bevy's SSAO runs instead.
pub(crate) fn skip_bevy_ssao(
    mut commands: Commands,
    state: Res<VsaoState>,
    views: Query<Entity, (With<ExtractedVsao>, With<SsaoBindGroups>)>,
) {
    if state.renderer.is_none() {
        return;
    }
    for entity in &views {
        commands.entity(entity).remove::<SsaoBindGroups>();
    }
}

/// Records vsao's frame into Bevy's encoder, then stores the AO into the view's SSAO texture (and
/// into the caller's [`crate::VsaoAoImage`], where the camera has one).
pub(crate) fn vsao(
    view: ViewQuery<(&ExtractedCamera, &ExtractedVsao, &ScreenSpaceAmbientOcclusionResources, Option<&ViewPrepassTextures>)>,
    mut state: ResMut<VsaoState>,
    images: Res<RenderAssets<GpuImage>>,
    mut ctx: RenderContext,
) {
    let entity = view.entity();
    let (camera, extracted, ssao, prepass) = view.into_inner();
    let state = &mut *state;
    let (Some(size), Some(renderer), Some(geometry)) =
        (camera.physical_viewport_size, state.renderer.as_mut(), state.geometry.scene.as_ref())
    else {
        return;
    };
    // Meshes that moved in place left the world grid behind; once they are at rest (nothing moved
    // this frame), it is built again for where they are.
    if state.geometry.grid_stale && state.geometry.changed.is_empty() && extracted.settings.world_grid {
        if let Err(e) = renderer.update_world_grid(geometry, &extracted.settings) {
            return state.report("the world grid", e);
        }
        state.geometry.grid_stale = false;
    }
    let mut cam = extracted.camera;
    cam.fit_near_far(&geometry.bounds);
    let view = vsao::View::new(cam, size.x, size.y);
    let vs = state.views.entry(entity).or_default();
    let motion = prepass.and_then(|p| p.motion_vectors.as_ref()).map(|m| &*m.texture.texture);
    let mut input = vsao::FrameInput::new(geometry, &view, &extracted.settings, extracted.method).with_frame_index(extracted.frame);
    input = match &vs.previous {
        Some(previous) if !state.geometry.cut => input.with_previous_view(previous).with_changed_regions(&state.geometry.changed),
        _ => input.with_camera_cut(),
    };
    if let Some(motion) = motion {
        input = input.with_motion_vectors(motion);
    }
    let encoder = ctx.command_encoder();
    if let Err(e) = renderer.encode_view(&mut vs.targets, encoder, &input) {
        vs.previous = None;
        return state.report("a frame", e);
    }
    vs.previous = Some(view);
    let device = renderer.context().device.clone();
    let ao = vs.targets.ao_output().expect("a frame was recorded");
    let ao_view = ao.texture_view.clone();
    let target = &ssao.screen_space_ambient_occlusion_texture;
    let mut result = store(&mut state.store, &device, encoder, &ao_view, &target.texture, &target.default_view);
    if let Some(image) = extracted.ao_image.and_then(|id| images.get(id)) {
        let usage = wgpu::TextureUsages::STORAGE_BINDING;
        result = result.and_then(|()| {
            if !image.texture.usage().contains(usage) || (image.texture.width(), image.texture.height()) != (size.x, size.y) {
                return Err(format!("the VsaoAoImage needs STORAGE_BINDING usage and the view's size {}x{}", size.x, size.y));
            }
            store(&mut state.store, &device, encoder, &target.default_view, &image.texture, &image.texture_view)
        });
    }
    if let Err(e) = result {
        state.report("storing the AO", e);
    }
}

/// Copies the red channel of `source` into the storage texture `target` with a compute pass (the
/// formats differ: vsao's AO is `R32Float`, Bevy's `R16Float`).
fn store(
    passes: &mut HashMap<wgpu::TextureFormat, StorePass>,
    device: &wgpu::Device,
    encoder: &mut wgpu::CommandEncoder,
    source: &wgpu::TextureView,
    target: &wgpu::Texture,
    target_view: &wgpu::TextureView,
) -> Result<(), String> {
    let format = target.format();
    let name = storage_format_name(format).ok_or_else(|| {
        format!("{format:?} is not a float format the AO can be stored in (R16Float, R32Float, Rgba16Float, Rgba32Float)")
    })?;
    let pass = passes.entry(format).or_insert_with(|| {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bevy_vsao_store"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
            ],
        });
        let wgsl = STORE_WGSL.replace("FORMAT", name);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("bevy_vsao_store"),
            source: wgpu::ShaderSource::Wgsl(wgsl.into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("bevy_vsao_store"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("bevy_vsao_store"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("store"),
            compilation_options: Default::default(),
            cache: None,
        });
        StorePass { layout, pipeline }
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("bevy_vsao_store"),
        layout: &pass.layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(source) },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(target_view) },
        ],
    });
    let mut compute = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("bevy_vsao_store"), timestamp_writes: None });
    compute.set_pipeline(&pass.pipeline);
    compute.set_bind_group(0, &group, &[]);
    compute.dispatch_workgroups(target.width().div_ceil(8), target.height().div_ceil(8), 1);
    Ok(())
}

/// WGSL's name of a storage format the AO is stored in.
fn storage_format_name(format: wgpu::TextureFormat) -> Option<&'static str> {
    Some(match format {
        wgpu::TextureFormat::R16Float => "r16float",
        wgpu::TextureFormat::R32Float => "r32float",
        wgpu::TextureFormat::Rgba16Float => "rgba16float",
        wgpu::TextureFormat::Rgba32Float => "rgba32float",
        _ => return None,
    })
}

const STORE_WGSL: &str = "
@group(0) @binding(0) var ao_in: texture_2d<f32>;
@group(0) @binding(1) var ao_out: texture_storage_2d<FORMAT, write>;

@compute @workgroup_size(8, 8)
fn store(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= textureDimensions(ao_out)) {
        return;
    }
    textureStore(ao_out, id.xy, vec4f(textureLoad(ao_in, id.xy, 0).r, 0.0, 0.0, 1.0));
}
";
