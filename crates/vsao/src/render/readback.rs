//! Reading a frame back: the images and buffers of a view's last frame, copied to the CPU and
//! waited for. For tools, tests and debug views; an engine's frame needs none of it.

use glam::Vec3;

use super::{Renderer, Targets, ViewTargets};
use crate::error::{Error, Result};
use crate::frame::BinRange;
use crate::image_io::AoImage;
use crate::voxelize::GridShape;

/// A view's last frame, borrowed from its renderer, to read back. Every read fails with
/// [`Error::NoFrame`] before the view's first frame.
pub struct LastFrame<'a> {
    renderer: &'a Renderer,
    view: &'a ViewTargets,
}

impl<'a> LastFrame<'a> {
    /// The last frame of `view`, a view of `renderer`'s ([`Renderer::encode_view`]); a
    /// renderer's own view's is [`Renderer::last_frame`].
    pub fn of_view(renderer: &'a Renderer, view: &'a ViewTargets) -> LastFrame<'a> {
        LastFrame { renderer, view }
    }

    fn ctx(&self) -> &'a crate::GpuContext {
        &self.renderer.shared.ctx
    }

    fn targets(&self) -> Result<&'a Targets> {
        self.view.sized.as_ref().ok_or(Error::NoFrame)
    }

    /// How the frame's voxel grid and column pyramid were laid out in buffers.
    pub fn grid_shape(&self) -> Result<GridShape> {
        Ok(self.targets()?.shape)
    }

    /// The depths the frame's bins span (after the view's fit, once a frame has been waited
    /// for; [`Renderer::encode`]'s frames keep the range set on the CPU).
    pub fn bin_range(&self) -> Result<BinRange> {
        Ok(self.targets()?.grid.range)
    }

    /// Where the requested image starts in the frame's guard-banded targets (the G-buffer
    /// textures of [`LastFrame::gbuffer_textures`], the multiresolution buffer), in pixels; (0, 0)
    /// without a guard band.
    pub fn output_origin(&self) -> (u32, u32) {
        (self.view.crop.x, self.view.crop.y)
    }

    /// vsao's own G-buffer textures (view depth, view-space normals) of the frame, over the
    /// guard-banded frame.
    pub fn gbuffer_textures(&self) -> Result<(&'a wgpu::Texture, &'a wgpu::Texture)> {
        let t = self.targets()?;
        Ok((&t.gbuffer.depth_vs, &t.gbuffer.normal_vs))
    }

    /// vsao's own G-buffer's geometric (triangle) normals of the frame, over the guard-banded
    /// frame, in the format of [`LastFrame::gbuffer_textures`]' normals.
    pub fn geometric_normal_texture(&self) -> Result<&'a wgpu::Texture> {
        Ok(&self.targets()?.gbuffer.geometric_normal_vs)
    }

    /// The frame's column pyramid, in `pyramid`'s layout.
    pub fn read_pyramid(&self) -> Result<Vec<u32>> {
        let t = self.targets()?;
        let bytes = self.ctx().read_buffer(t.pyramid.buffer.as_ref().unwrap_or(&t.grid.slabs[0]))?;
        let base = t.pyramid.base as usize;
        Ok(bytemuck::cast_slice::<u8, u32>(&bytes)[base..base + t.pyramid.layout.total_words as usize].to_vec())
    }

    /// The frame's multiresolution buffer (method `vsao`): its layout and every texel as
    /// `[concave curvature, depth discontinuity, AO, flags]`, over the guard-banded frame.
    pub fn read_multires(&self) -> Result<(crate::multires::MultiresLayout, Vec<[f32; 4]>)> {
        let t = self.targets()?;
        Ok((t.multires.layout.clone(), t.multires.read(self.ctx())?))
    }

    /// The denoiser's tiles of the frame (method `vsao`, `denoise`'s "Smooth tiles"):
    /// their flags, row-major, ⌈W/TILE⌉ a row over the guard-banded frame, nonzero where it
    /// filters; and the list of the flagged tiles' indices, in the order they were listed.
    pub fn read_denoise_tiles(&self) -> Result<(Vec<u32>, Vec<u32>)> {
        let t = self.targets()?;
        let bytes = self.ctx().read_buffer(&t.denoise_tiles.tiles)?;
        let words = bytemuck::cast_slice::<u8, u32>(&bytes);
        let n = crate::denoise::tile_count(t.width, t.height) as usize;
        let count = (words[0] as usize).min(n);
        Ok((words[1..1 + n].to_vec(), words[1 + n..1 + n + count].to_vec()))
    }

    /// The frame's view depth (0 on background): vsao's G-buffer, or the caller's; cropped to
    /// the requested image when a guard band widened the frame.
    pub fn read_depth(&self) -> Result<AoImage> {
        let t = self.targets()?;
        let bytes = self.ctx().read_texture(self.view.caller_depth.as_ref().unwrap_or(&t.gbuffer.depth_vs))?;
        let crop = self.view.crop;
        let value = crop.apply(bytemuck::cast_slice::<u8, f32>(&bytes), t.width, 1);
        let covered = value.iter().map(|&d| d > 0.0).collect();
        Ok(AoImage { width: crop.width, height: crop.height, value, covered })
    }

    /// The frame's AO: visibility in [0, 1], covered where the G-buffer has geometry.
    pub fn read_ao(&self) -> Result<AoImage> {
        let t = self.targets()?;
        let bytes = self.ctx().read_texture(&t.visibility)?;
        let crop = self.view.crop;
        let value = crop.apply(bytemuck::cast_slice::<u8, f32>(&bytes), t.width, 1);
        let covered = self.read_depth()?.covered;
        Ok(AoImage { width: crop.width, height: crop.height, value, covered })
    }

    /// The frames a pixel whose history the frame rejected holds after it: the frame's one and
    /// the top-up's, as many as the frame's list shared its budget out (docs/temporal.md, "The
    /// top-up"); `None` without a history.
    pub fn restarted_frames(&self) -> Result<Option<f32>> {
        let t = self.targets()?;
        let Some((h, s)) = t.history.as_ref().and_then(|h| h.seen.as_ref().map(|s| (h, s))) else { return Ok(None) };
        Ok(Some(crate::temporal::restarted_frames(&s.settings, s.method, &s.view, h.listed(self.ctx())?)))
    }

    /// The frames the AO of each pixel of the frame averages, from its history (`temporal`):
    /// [`LastFrame::restarted_frames`] where the frame took no history (a disocclusion), the
    /// still image's weight after a cut and on the first frame, 0 on background; cropped as
    /// [`LastFrame::read_ao`]. `None` for a frame without a history.
    pub fn read_history_frames(&self) -> Result<Option<Vec<f32>>> {
        let t = self.targets()?;
        let Some(history) = &t.history else { return Ok(None) };
        let bytes = self.ctx().read_texture(&history.textures[history.last])?;
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
        let texels = self.view.crop.apply(&words, t.width, 2);
        // The frames need no depth scale.
        Ok(Some(texels.chunks_exact(2).map(|w| crate::temporal::unpack([w[0], w[1]], 1.0)[1]).collect()))
    }

    /// The frame's view-space shading normals (zero on background).
    pub fn read_normals(&self) -> Result<Vec<Vec3>> {
        let t = self.targets()?;
        self.read_normal_texture(&t.gbuffer.normal_vs)
    }

    /// The frame's view-space geometric normals, each triangle's plane turned towards the camera
    /// (zero on background): vsao's G-buffer's.
    pub fn read_geometric_normals(&self) -> Result<Vec<Vec3>> {
        let t = self.targets()?;
        self.read_normal_texture(&t.gbuffer.geometric_normal_vs)
    }

    fn read_normal_texture(&self, texture: &wgpu::Texture) -> Result<Vec<Vec3>> {
        let t = self.targets()?;
        let bytes = self.ctx().read_texture(texture)?;
        let halves = self.view.crop.apply(bytemuck::cast_slice::<u8, u16>(&bytes), t.width, 4);
        let f16 = |bits: u16| half::f16::from_bits(bits).to_f32();
        Ok(halves.chunks_exact(4).map(|h| Vec3::new(f16(h[0]), f16(h[1]), f16(h[2]))).collect())
    }

    /// Whether the frame continued its traversal in a world grid.
    pub fn has_world_grid(&self) -> bool {
        self.targets().is_ok_and(|t| t.world_layout.is_some())
    }

    /// The world grid the frame continued its traversal in (`None` where it had none): its layout,
    /// grid coordinates from view space, and its words (the voxels', then the blocks', then the regions').
    pub fn read_world_grid(&self) -> Result<Option<(crate::world_grid::WorldGridLayout, glam::Mat4, Vec<u32>)>> {
        let t = self.targets()?;
        let Some(layout) = t.world_layout else { return Ok(None) };
        let bytes = self.ctx().read_buffer(&t.world_grid)?;
        let words: &[u32] = bytemuck::cast_slice(&bytes);
        let n = layout.all_words() as usize;
        Ok(Some((layout, glam::Mat4::from_cols_array_2d(&t.uniforms.grid_from_view), words[..n].to_vec())))
    }

    /// View-space position of pixel (x, y) of the requested image at view depth `depth`, through
    /// the frame's (guard-banded) projection.
    pub fn position_vs(&self, x: u32, y: u32, depth: f32) -> Result<Vec3> {
        let u = &self.targets()?.uniforms;
        let (ox, oy) = self.output_origin();
        let px = glam::Vec2::new((x + ox) as f32 + 0.5, (y + oy) as f32 + 0.5);
        let ndc = glam::Vec2::new(2.0 * px.x / u.size_px[0] as f32 - 1.0, 1.0 - 2.0 * px.y / u.size_px[1] as f32);
        Ok((ndc * glam::Vec2::from(u.tan_half_fov)).extend(-1.0) * depth)
    }

    /// The frame's voxel grid in the raw-dump layout, cropped to the requested image, with its
    /// bin range.
    pub fn read_voxels(&self) -> Result<(Vec<u32>, BinRange)> {
        let t = self.targets()?;
        let raw = t.grid.read_raw(self.ctx())?;
        Ok((self.view.crop.apply(&raw, t.width, t.grid.layout.words as usize), t.grid.range))
    }
}
