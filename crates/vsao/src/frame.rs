//! The per-frame GPU constants, built from the view and the settings by one pure function.

pub use crate::bounds::BinRange;
use crate::camera::View;
use crate::pyramid::PyramidLayout;
use crate::settings::{Settings, Traversal};
/// The frame's constants, which the shaders declare as `struct Frame` ([`crate::shader`]).
pub use crate::shader::FrameUniforms;
use crate::shader::VBAO_DEFAULT_THICKNESS;
use crate::voxelize::VoxelLayout;

/// Pixels around the requested image whose AO is still computed: the denoiser's passes each read
/// one pixel further out ([`crate::settings::MAX_DENOISE`] at most), and two more for safety.
pub const ACTIVE_MARGIN: u32 = crate::settings::MAX_DENOISE + 2;

/// Frames a pixel's sample pattern walks through before it repeats.
pub use crate::shader::FRAME_CYCLE;

/// The index along the R2 sequence ([`crate::shader::SEED_STRIDE`] points apart) of the sample
/// pattern of frame `frame_index` at `seed`: each frame moves every pixel's pattern one stride on,
/// as XeGTAO's temporal noise does, so that successive frames' directions differ and together
/// cover the hemisphere more evenly than any one frame; frame 0 is the still image's pattern. The
/// pattern cycles every [`FRAME_CYCLE`] frames; frame f at seed s is frame 0 at seed s + f.
pub fn pattern_seed(seed: u32, frame_index: u32) -> u32 {
    seed.wrapping_add(frame_index % FRAME_CYCLE)
}

/// Turns a view, a bin range, the settings, the grid's layout and the frame's index in the
/// caller's sequence (its sample pattern, [`pattern_seed`]) into the shaders' constants. The
/// pyramid's levels lie from word `pyramid_base` of the buffer that holds them on.
pub fn frame_uniforms(
    view: &View,
    range: BinRange,
    settings: &Settings,
    layout: &VoxelLayout,
    pyramid: &PyramidLayout,
    pyramid_base: u32,
    frame_index: u32,
) -> FrameUniforms {
    let mut pyramid_offsets = [[0; 4]; 2];
    for (l, &offset) in pyramid.offsets.iter().enumerate() {
        pyramid_offsets[l / 4][l % 4] = pyramid_base + offset;
    }
    FrameUniforms {
        view_from_world: view.view_from_world.to_cols_array_2d(),
        clip_from_view: view.clip_from_view.to_cols_array_2d(),
        size_px: [view.width, view.height],
        tan_half_fov: view.tan_half_fov().to_array(),
        bin_near: range.near,
        bin_far: range.far,
        bins: settings.bins,
        words_per_slab: layout.words_per_slab,
        radius: settings.radius,
        samples: settings.samples,
        steps: settings.steps,
        seed: pattern_seed(settings.seed, frame_index),
        // Never thinner than one point step, which could otherwise step over it.
        shell_min: match settings.traversal {
            Traversal::Exact => 0.0,
            Traversal::Steps => settings.radius / settings.steps as f32,
        },
        shell_override: settings.thickness.unwrap_or(0.0),
        // The second layer starts where the first layer's extrusion ends (docs/baselines.md).
        second_layer_gap: settings.thickness.unwrap_or(VBAO_DEFAULT_THICKNESS * settings.radius),
        pyramid_levels: pyramid.levels(),
        pyramid_offsets,
        active_min: [0, 0],
        active_max: [view.width, view.height],
        grid_from_view: glam::Mat4::IDENTITY.to_cols_array_2d(),
        world_dims: [0; 4],
        world_blocks: [0; 4],
        world_regions: [0; 4],
    }
}

impl FrameUniforms {
    /// Continues the traversal in the world grid of `layout` ([`crate::world_grid`]).
    pub fn with_world_grid(mut self, layout: &crate::world_grid::WorldGridLayout, view: &View) -> FrameUniforms {
        let grid_from_view = layout.grid_from_world() * view.view_from_world.inverse();
        self.grid_from_view = grid_from_view.to_cols_array_2d();
        self.world_dims = [layout.dims[0], layout.dims[1], layout.dims[2], 1];
        let b = layout.block_dims();
        self.world_blocks = [b[0], b[1], b[2], layout.words() as u32];
        let r = layout.region_dims();
        self.world_regions = [r[0], r[1], r[2], layout.region_offset() as u32];
        self
    }

    /// Computes AO only in the `width` × `height` image at (`x`, `y`) of the frame and
    /// [`ACTIVE_MARGIN`] pixels around it.
    pub fn with_active_image(mut self, x: u32, y: u32, width: u32, height: u32) -> FrameUniforms {
        self.active_min = [x.saturating_sub(ACTIVE_MARGIN), y.saturating_sub(ACTIVE_MARGIN)];
        self.active_max = [(x + width + ACTIVE_MARGIN).min(self.size_px[0]), (y + height + ACTIVE_MARGIN).min(self.size_px[1])];
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use glam::Vec3;

    #[test]
    fn uniforms_carry_the_view_and_layout() {
        let cam = Camera { eye: Vec3::Z * 5.0, target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 60.0, near: 1.0, far: 9.0 };
        let view = View::new(cam, 200, 100);
        let s = Settings { bins: 384, ..Settings::paper() };
        let u = frame_uniforms(
            &view,
            BinRange { near: 2.0, far: 8.0 },
            &s,
            &VoxelLayout::new(200, 100, 384),
            &PyramidLayout::new(200, 100, 384),
            1000,
            FRAME_CYCLE + 3,
        );
        assert_eq!(u.seed, s.seed + 3, "frame 3 of the cycle moves the pattern three seeds on");
        assert_eq!((u.active_min, u.active_max), ([0, 0], [200, 100]), "every pixel, without a guard band");
        let a = u.with_active_image(20, 10, 160, 80);
        assert_eq!((a.active_min, a.active_max), ([20 - ACTIVE_MARGIN, 10 - ACTIVE_MARGIN], [180 + ACTIVE_MARGIN, 90 + ACTIVE_MARGIN]));
        let edge = u.with_active_image(2, 0, 198, 100);
        assert_eq!((edge.active_min, edge.active_max), ([0, 0], [200, 100]), "clamped to the frame");
        assert_eq!(u.pyramid_levels, 5);
        assert_eq!(u.pyramid_offsets[0][0], 1000, "level 1 starts at the pyramid's base");
        assert_eq!(
            u.pyramid_offsets[0][1],
            1000 + 100 * 52 * 12,
            "level 2 follows level 1's 100 × 50 columns (in 4 × 4 tiles) of 12 words"
        );
        assert_eq!(u.size_px, [200, 100]);
        assert_eq!(u.words_per_slab, 12, "a grid under 128 MiB is one buffer");
        assert!((u.tan_half_fov[1] - 30f32.to_radians().tan()).abs() < 1e-6);
        assert!((u.tan_half_fov[0] - 2.0 * u.tan_half_fov[1]).abs() < 1e-6);
    }
}
