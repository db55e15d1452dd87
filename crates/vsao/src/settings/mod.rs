//! User settings: one struct with `Default` and named presets ([`Settings`]), the enums its
//! fields take and the method (`choices`), and the table that describes every setting once for
//! the front ends and the checks (`table`).

mod choices;
mod table;

pub use choices::{DepthRange, Estimator, Method, Preset, Traversal, Voxelizer};
pub use table::{setting, Applies, Kind, Range, Setting, Unit, Value, SETTINGS};

use crate::error::{Error, Param, Result};
pub use crate::screen_space::{GtaoConstants, VbaoConstants};

/// Smallest and largest accepted bin counts. 1024 bins is 8 slabs of 128, the most a grid is
/// split into (one storage buffer per slab; see `voxelize`).
pub const MIN_BINS: u32 = 32;
pub const MAX_BINS: u32 = 1024;
/// Most directions a pixel and most multiresolution levels, and the coarse result's default
/// weight in the upsampling, which the shaders share (`shader/shared.rs`).
pub use crate::shader::{DEFAULT_COARSE_BLEND, MAX_LEVELS, MAX_SAMPLES};
pub const MAX_STEPS: u32 = 32;
/// Widest guard band: half the image on each side (4× the pixels).
pub const MAX_GUARD_BAND: f32 = 0.5;
/// The guard band's rule ([`auto_guard_band`]) takes multiples of this step, so that a small
/// change of radius or camera keeps the targets' size, and stays within these bounds.
pub const AUTO_GUARD_BAND_STEP: f32 = 0.05;
pub const AUTO_GUARD_BAND_MIN: f32 = 0.1;
pub const AUTO_GUARD_BAND_MAX: f32 = 0.35;
/// Most denoise passes: each is a 3 × 3 edge-aware filter, so 4 reach 4 pixels out.
pub const MAX_DENOISE: u32 = 4;
/// Frames a pixel's sample pattern walks through before it repeats ([`crate::FrameInput::with_frame_index`]).
pub use crate::shader::FRAME_CYCLE;
/// Longest history: [`FRAME_CYCLE`], beyond which a longer average gains nothing; a still
/// camera's history averages this many frames.
pub const MAX_HISTORY: u32 = FRAME_CYCLE;

/// Most frames of a sequence the front ends render in one call (`vsao render --temporal N`,
/// Python's `temporal=N`).
pub const MAX_SEQUENCE_FRAMES: u32 = 4096;
/// Directions a pixel of the default preset ([`Settings::high`]): a still image's, which a
/// frame that starts a history also takes (`temporal`).
pub const STILL_SAMPLES: u32 = 12;
/// The temporal preset's directions a frame, denoise passes and history ([`Settings::temporal`]).
pub const TEMPORAL_SAMPLES: u32 = 4;
pub const TEMPORAL_DENOISE: u32 = 2;
pub const TEMPORAL_HISTORY: u32 = 8;
/// The top-up's directions in every preset but the paper's ([`Settings::top_up`]): they take
/// effect only with a history.
pub const DEFAULT_TOP_UP: u32 = 64;
/// Most directions of the top-up ([`Settings::top_up`]): one invocation traces them all.
pub const MAX_TOP_UP: u32 = crate::occlusion::MAX_PART_DIRECTIONS;

/// Everything that shapes a VSAO image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Depth bins per pixel: a multiple of 32 in [32, 1024]. The paper uses 128 to 512.
    pub bins: u32,
    pub depth_range: DepthRange,
    pub voxelizer: Voxelizer,
    /// Cosine-weighted hemisphere directions per pixel, [1, 1024]. The paper uses 36.
    pub samples: u32,
    /// How a direction is tested: the exact traversal or the paper's point stepping.
    pub traversal: Traversal,
    /// Steps along each direction with [`Traversal::Steps`], at radii R·s/steps for
    /// s = 1..steps, [1, 32]. The paper uses 2. The exact traversal does not step.
    pub steps: u32,
    /// World-space AO radius: occluders farther than this do not count. > 0, in scene units.
    pub radius: f32,
    pub estimator: Estimator,
    /// Seed of the per-pixel sample rotation; a fixed seed gives the same image.
    pub seed: u32,
    /// Multiresolution levels (method `vsao`), [1, 8]: level l is 1/2^l of the image a side;
    /// 1 computes every pixel, as `vsao-full` does.
    pub levels: u32,
    /// Concave curvature, times the radius (unitless, [0, 1]), above which a texel is refined
    /// (§7.2). Lower refines more.
    pub curvature_threshold: f32,
    /// Relative depth jump between neighbouring pixels, [0, 1], above which a texel is refined.
    pub depth_threshold: f32,
    /// Multiresolution that keeps to surfaces (method `vsao`): a pixel whose neighbour's normal
    /// turns by more than about 26° (a convex edge as well as a concave one) counts as a depth
    /// discontinuity, and the upsampling weighs each coarse texel by whether it lies on the fine
    /// texel's surface (bilateral), so that coarse texels do not show as steps along edges. The
    /// paper (`false`) refines at concave curvature and depth jumps only and upsamples bilinearly.
    /// Measured in docs/multires.md ("Keeping to surfaces").
    pub surface_aware: bool,
    /// Passes of the edge-aware spatial denoiser over the AO, [0, 4]; 0 turns it off.
    pub denoise: u32,
    /// Frames of history a moving camera's AO keeps, [0, 64] (`temporal`): each frame's AO is
    /// blended into the last frames', reprojected into this view, where they saw the same
    /// surface; a still camera's history averages up to [`MAX_HISTORY`] frames. 0: every frame
    /// is computed from nothing, as a still image is. Frames of a sequence should carry their
    /// index ([`crate::FrameInput::with_frame_index`]), so that each samples other directions.
    pub history: u32,
    /// Directions traced again, [0, 128], at a pixel whose reprojected history lost frames: a
    /// moved pixel holding less than [`Settings::history`] (a disocclusion, or bilinear taps off
    /// its surface at a thin part's edge), a still one less than a still image
    /// ([`STILL_SAMPLES`]); twice as many (at most 128) where it held less than a still image.
    /// They are averaged into the history by their count. A frame traces at most
    /// [`crate::tools::TOP_UP_DIRECTIONS_PER_PIXEL`] a pixel of the view in all: a longer list
    /// shares that out, in whole frames of [`Settings::samples`]. Only with a history, and for
    /// the voxel methods; 0: none.
    pub top_up: u32,
    /// Guard band: the G-buffer and the voxelization cover a frustum wider than the image by this
    /// fraction of its width and height on each side, [0, 0.5], so that geometry just off screen
    /// still occludes; the image keeps its size. Directions that leave even the wider frustum
    /// count as open. Costs (1 + 2·band)² the pixels in the G-buffer, the voxelization and the
    /// pyramid. `None` takes no band for a frame that continues in the world grid (vsao with
    /// [`Settings::world_grid`] and the exact traversal), which answers for what lies off screen;
    /// otherwise (the screen-space baselines too) the rule of
    /// [`auto_guard_band`]: the band that holds the radius's reach from the nearest geometry,
    /// between 10% and 35%, narrowed where the device cannot hold the widened frame.
    pub guard_band: Option<f32>,
    /// Depth, in scene units along the view axis, of the solid shell voxelized behind every
    /// surface of a sheet, an open mesh that bounds no volume (see `voxelize`); `None`
    /// takes the default rule: 2 bins, one point step, or the surface's depth change to the next
    /// pixel, whichever is most. Closed and nearly closed meshes are voxelized solid.
    pub thickness: Option<f32>,
    /// Continue each direction that leaves the screen's voxels before the radius (sideways out of
    /// the guard-banded frustum, past the far bin, or in front of the near bin) in a world-space
    /// occupancy grid of the whole scene (`world_grid`), so that occluders out of view
    /// occlude. Only with [`Traversal::Exact`]. The paper (`false`) counts such directions open.
    pub world_grid: bool,
    /// The near field: each direction of the exact traversal is first tested against the
    /// G-buffer's depths over the first two pixels its path on screen enters, so that a surface standing
    /// above the shaded triangle by less than the grid's margin (a step, a strap on a strap, a rim)
    /// occludes, where the voxels cannot tell it from the surface's own solid (docs/estimator.md,
    /// "The near field"). Only with [`Traversal::Exact`]. The paper (`false`) has none.
    pub near_field: bool,
    /// The world grid's voxel edge, scene units; `None` takes the rule of
    /// `world_grid::WorldGridLayout::for_scene` (R/256 to R/128, within 32 MiB).
    pub world_voxel: Option<f32>,
    /// Weight of the coarse result blended into the marked texels of the finer level, [0, 1]
    /// (method `vsao`, §7.2; see [`DEFAULT_COARSE_BLEND`]).
    pub coarse_blend: f32,
    /// Method `gtao`'s constants: XeGTAO's defaults unless set.
    pub gtao: GtaoConstants,
    /// Methods `vbao` and `vbao-2layer`'s sample counts.
    pub vbao: VbaoConstants,
}

impl Default for Settings {
    /// The best configuration measured: [`Settings::high`] (docs/estimator.md, docs/results.md).
    fn default() -> Self {
        Settings::high()
    }
}

impl Settings {
    /// The paper's configuration, §8: 512 bins, 36 samples × 2 point steps, the area estimator
    /// (eq. 8), no denoiser.
    pub fn paper() -> Settings {
        Settings {
            bins: 512,
            depth_range: DepthRange::FitScene,
            // Both give the same grid bit for bit; parity is the faster: the mask's up to
            // bins/32 atomics per fragment cost more than parity's two and its resolve pass over
            // the words that hold flips (docs/performance.md, "What was removed").
            voxelizer: Voxelizer::Parity,
            samples: 36,
            traversal: Traversal::Steps,
            steps: 2,
            radius: 1.0,
            estimator: Estimator::Area,
            seed: 0,
            levels: 4,
            curvature_threshold: 0.05,
            depth_threshold: 0.02,
            surface_aware: false,
            denoise: 0,
            history: 0,
            top_up: 0,
            guard_band: Some(0.0),
            thickness: None,
            world_grid: false,
            near_field: false,
            world_voxel: None,
            coarse_blend: DEFAULT_COARSE_BLEND,
            gtao: GtaoConstants::default(),
            vbao: VbaoConstants::default(),
        }
    }
    /// Fast: 128 bins, 6 directions, exact traversal, two denoise passes, the guard band's rule.
    pub fn low() -> Settings {
        Settings { bins: 128, samples: 6, ..Settings::high() }
    }
    /// Balanced: 256 bins, 8 directions, exact traversal, two denoise passes, the guard band's rule.
    pub fn medium() -> Settings {
        Settings { bins: 256, samples: 8, ..Settings::high() }
    }
    /// The default: the paper's 512 bins, 12 directions each traversed exactly (after the near
    /// field), binary visibility, two denoise passes, the world grid, and the guard band of
    /// [`auto_guard_band`]: the best configuration measured (docs/estimator.md, docs/results.md).
    pub fn high() -> Settings {
        Settings {
            depth_range: DepthRange::FitView,
            samples: STILL_SAMPLES,
            traversal: Traversal::Exact,
            estimator: Estimator::Visibility,
            denoise: 2,
            guard_band: None,
            surface_aware: true,
            world_grid: true,
            near_field: true,
            top_up: DEFAULT_TOP_UP,
            ..Settings::paper()
        }
    }
    /// Quality: 1024 bins, 36 directions, exact traversal, two denoise passes, the guard band's rule.
    pub fn ultra() -> Settings {
        Settings { bins: 1024, samples: 36, ..Settings::high() }
    }
    /// For frames of a sequence, an engine's: [`Settings::high`] with fewer directions a frame and
    /// a history of [`Settings::history`] frames that brings each frame's directions together
    /// (`temporal`; the choice is measured in docs/temporal.md). A still image should not take
    /// it: its first frame has no history.
    pub fn temporal() -> Settings {
        Settings { samples: TEMPORAL_SAMPLES, denoise: TEMPORAL_DENOISE, history: TEMPORAL_HISTORY, ..Settings::high() }
    }

    /// The preset called `name` (`low`, `medium`, `high`, `ultra`, `paper`, `temporal`).
    ///
    /// ```
    /// let low = vsao::Settings::preset("low").unwrap();
    /// assert_eq!((low.bins, low.samples, low.traversal), (128, 6, vsao::settings::Traversal::Exact));
    /// assert!(vsao::Settings::preset("max").is_err());
    /// ```
    pub fn preset(name: &str) -> Result<Settings> {
        Ok(Preset::parse(name)?.settings())
    }

    /// How directions are tested, for reports: "exact traversal" or "N point steps".
    pub fn traversal_label(&self) -> String {
        match self.traversal {
            Traversal::Exact => "exact traversal".into(),
            Traversal::Steps => format!("{} point steps", self.steps),
        }
    }

    /// Checks every setting against its entry in [`SETTINGS`] (the first out of range is named),
    /// then what only the whole can tell.
    pub fn validate(&self) -> Result<()> {
        for entry in SETTINGS {
            entry.check(self)?;
        }
        if let Some(v) = self.world_voxel {
            if v > self.radius {
                return Err(Error::invalid(
                    Param::WorldVoxel,
                    format!("{v} is larger than the radius {}: a direction would cross less than one voxel", self.radius),
                ));
            }
        }
        self.gtao.validate()?;
        self.vbao.validate()?;
        Ok(())
    }
}

/// The guard band a view needs at `radius`: the fraction of the image that a sample's reach covers
/// at the scene's depth, so that what lies within the radius of a surface at the image's edge is in
/// the widened frustum.
///
/// A sphere of radius R around a point at view depth z projects to R / (z·tan θ) of the image's
/// half-extent along an axis whose half-angle is θ, so R / (2·z·tan θ) of its full extent; the
/// band takes the wider axis (the smaller tan θ). z is the view depth of the centre of the scene's
/// bounds, not before the near plane: the typical depth of what the image's edges show for a
/// camera that frames the scene (nearer content there reaches further out than the band); for a
/// camera inside the scene (an interior) whose centre is near or behind it, the band takes its
/// widest. The result is rounded up to [`AUTO_GUARD_BAND_STEP`] and held within
/// [`AUTO_GUARD_BAND_MIN`], [`AUTO_GUARD_BAND_MAX`]. For a scene framed by [`crate::Camera::frame`]
/// (its bounding sphere fills the narrower field of view, 2·half-angle = 40°) the reach is cos 20°
/// = 0.94 of the radius as a fraction of the diagonal: 10% at 8% (the floor), 25% at 25%.
///
/// What the band gains and costs is measured in docs/performance.md.
pub fn auto_guard_band(view: &crate::camera::View, bounds: &crate::scene::Bounds, radius: f32) -> f32 {
    let depth = (-view.view_from_world.transform_point3(bounds.center()).z).max(view.camera.near);
    let tan = view.tan_half_fov();
    let reach = radius / (2.0 * depth * tan.x.min(tan.y));
    if !reach.is_finite() {
        return AUTO_GUARD_BAND_MAX;
    }
    // The small offset keeps a reach of exactly k steps at k, not k + 1, through rounding.
    let stepped = (reach / AUTO_GUARD_BAND_STEP - 1e-4).ceil() * AUTO_GUARD_BAND_STEP;
    stepped.clamp(AUTO_GUARD_BAND_MIN, AUTO_GUARD_BAND_MAX)
}

/// Bins must be a multiple of 32 (one 32-bit word per 32 bins) in [32, 1024].
pub fn validate_bins(bins: u32) -> Result<()> {
    setting("bins").expect("in the table").check(&Settings { bins, ..Settings::paper() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_paper_matches_section_8() {
        for name in ["low", "medium", "high", "ultra", "paper", "temporal"] {
            Settings::preset(name).unwrap().validate().unwrap();
        }
        let p = Settings::paper();
        assert_eq!((p.bins, p.samples, p.steps), (512, 36, 2));
        assert_eq!((p.traversal, p.estimator, p.denoise, p.guard_band), (Traversal::Steps, Estimator::Area, 0, Some(0.0)));
        assert_eq!(Settings::default(), Settings::high());
        assert_eq!(Settings::default().traversal, Traversal::Exact);
        assert!(Settings::preset("max").is_err());
    }

    #[test]
    fn bins_must_be_multiples_of_32_in_range() {
        for ok in [32, 128, 256, 384, 512, 1024, 96] {
            validate_bins(ok).unwrap();
        }
        for bad in [0, 16, 100, 1056, 2048] {
            assert!(validate_bins(bad).unwrap_err().to_string().contains("multiple of 32"), "{bad}");
        }
    }

    #[test]
    fn a_world_voxel_larger_than_the_radius_is_refused() {
        let s = Settings { radius: 0.5, world_voxel: Some(0.5), ..Settings::default() };
        s.validate().unwrap();
        let e = Settings { world_voxel: Some(0.6), ..s }.validate().unwrap_err().to_string();
        assert!(e.contains("`world_voxel` 0.6 is larger than the radius 0.5"), "{e}");
    }

    #[test]
    fn bad_settings_name_their_flag() {
        let cases = [
            (Settings { samples: 0, ..Settings::paper() }, "`samples`"),
            (Settings { steps: 99, ..Settings::paper() }, "`steps`"),
            (Settings { radius: -1.0, ..Settings::paper() }, "`radius`"),
            (Settings { radius: f32::NAN, ..Settings::paper() }, "`radius`"),
            (Settings { levels: 0, ..Settings::paper() }, "`levels`"),
            (Settings { levels: 9, ..Settings::paper() }, "`levels`"),
            (Settings { curvature_threshold: -0.1, ..Settings::paper() }, "`curvature_threshold`"),
            (Settings { depth_threshold: f32::NAN, ..Settings::paper() }, "`depth_threshold`"),
            (Settings { denoise: 5, ..Settings::paper() }, "`denoise`"),
            (Settings { guard_band: Some(0.6), ..Settings::paper() }, "`guard_band`"),
            (Settings { guard_band: Some(f32::NAN), ..Settings::paper() }, "`guard_band`"),
        ];
        for (s, flag) in cases {
            assert!(s.validate().unwrap_err().to_string().contains(flag), "{flag}");
        }
    }
}
