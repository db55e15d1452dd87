//! Work counters: what a frame's occlusion pass and voxelization did, counted on the GPU, so that
//! its cost can be stated in work that is the same on every adapter rather than in one adapter's
//! milliseconds (docs/performance.md, "Work counters").
//!
//! Off by default: the occlusion pipelines are specialised on the pipeline constant `COUNTERS`,
//! so a frame without counters runs none of their code ([`crate::render::Tools::set_counters`]). With
//! them, each AO sample point (a pixel for `vsao-full`, a computed texel's representative pixel
//! for `vsao`) adds, with atomics, to the totals below and to a histogram of the voxel words it
//! read. Counted for the exact traversal; the paper's point stepping is not counted. The
//! voxelization's fragments and atomics are counted by a pass of its own that draws the same
//! triangles again with the same raster state into fragment entries that only count: the
//! voxelization's own pipelines are left as they are. Its resolve passes count their words in
//! pipelines specialised on `COUNTERS` too, and the column pyramid's words are counted from its
//! word masks after the frame.

/// The counters buffer's layout, which the shaders that count write by (`shader`): the
/// slots of the totals, then the histogram's buckets.
pub use crate::shader::{
    COUNTER_BUCKETS, COUNTER_BUCKET_WORDS, COUNTER_CUT_SHORT, COUNTER_DIRECTIONS, COUNTER_HANDED_OFF, COUNTER_NEAR_FIELD_BLOCKED,
    COUNTER_NEAR_FIELD_TEXELS, COUNTER_POINTS, COUNTER_RESOLVE_READ, COUNTER_RESOLVE_WRITTEN, COUNTER_SCREEN_CELLS, COUNTER_SCREEN_WORDS,
    COUNTER_TOTALS, COUNTER_WORLD_VOXELS, COUNTER_WORLD_WORDS, VOXEL_ATOMICS, VOXEL_FRAGMENTS,
};

/// Words of the counters buffer.
pub const COUNTER_WORDS: u32 = COUNTER_TOTALS + COUNTER_BUCKETS;

/// One frame's occlusion counters.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OcclusionCounters {
    /// AO sample points: pixels (`vsao-full`) or computed texels (`vsao`).
    pub points: u64,
    /// Directions traversed (points × samples).
    pub directions: u64,
    /// Words of the screen's voxel grid and column pyramid read.
    pub screen_words: u64,
    /// Cells the screen traversal visited, every level of the pyramid counted.
    pub screen_cells: u64,
    /// World-grid voxels and blocks the DDA visited, and the world grid's words it read.
    pub world_voxels: u64,
    pub world_words: u64,
    /// Directions that stopped at a traversal's step limit before their end.
    pub cut_short: u64,
    /// Directions that continued in the world grid.
    pub handed_off: u64,
    /// The near field's G-buffer texels read (a depth, and a normal where the depth stands above
    /// the shaded plane, for each of up to two pixels a direction), and the directions it blocked
    /// ([`crate::settings::Settings::near_field`]).
    pub near_field_texels: u64,
    pub near_field_blocked: u64,
    /// The voxelization's fragments and the atomic operations they issue on the grid (counted
    /// by drawing the same triangles with the same raster state into entries that only count).
    pub voxel_fragments: u64,
    pub voxel_atomics: u64,
    /// The voxelization's resolve passes (parity and union): words of the grid, the union scratch
    /// and the word masks read and written.
    pub resolve_words_read: u64,
    pub resolve_words_written: u64,
    /// Histogram of voxel words (screen and world) read per AO sample point.
    pub histogram: Vec<u64>,
    /// The column pyramid's last build (`pyramid`), counted from its occupied-word
    /// masks: words read (each column's four children's masks, and the four children's word for
    /// each word the column's mask names) and written (the column's mask and those words), and
    /// the words cleared before it (all of them, by a buffer clear).
    pub pyramid_words_read: u64,
    pub pyramid_words_written: u64,
    pub pyramid_words_cleared: u64,
    /// The denoiser's tiles (`denoise::TILE`² pixels) and those it filtered, from the
    /// frame's tile flags ([`OcclusionCounters::add_denoise_tiles`]); a method that filters every
    /// pixel filters every tile.
    pub denoise_tiles: u64,
    pub denoise_tiles_filtered: u64,
}

impl OcclusionCounters {
    /// From the counters buffer's words.
    pub fn from_words(words: &[u32]) -> OcclusionCounters {
        let t = |slot: u32| words[slot as usize] as u64;
        OcclusionCounters {
            points: t(COUNTER_POINTS),
            directions: t(COUNTER_DIRECTIONS),
            screen_words: t(COUNTER_SCREEN_WORDS),
            screen_cells: t(COUNTER_SCREEN_CELLS),
            world_voxels: t(COUNTER_WORLD_VOXELS),
            world_words: t(COUNTER_WORLD_WORDS),
            cut_short: t(COUNTER_CUT_SHORT),
            handed_off: t(COUNTER_HANDED_OFF),
            near_field_texels: t(COUNTER_NEAR_FIELD_TEXELS),
            near_field_blocked: t(COUNTER_NEAR_FIELD_BLOCKED),
            voxel_fragments: t(VOXEL_FRAGMENTS),
            voxel_atomics: t(VOXEL_ATOMICS),
            resolve_words_read: t(COUNTER_RESOLVE_READ),
            resolve_words_written: t(COUNTER_RESOLVE_WRITTEN),
            histogram: words[COUNTER_TOTALS as usize..COUNTER_WORDS as usize].iter().map(|&w| w as u64).collect(),
            ..Default::default()
        }
    }

    /// Adds the pyramid's counts from its layout and the word masks of its last build.
    pub fn add_pyramid(&mut self, layout: &crate::pyramid::PyramidLayout, masks: &[u32]) {
        for (l, &(w, h)) in layout.sizes.iter().enumerate() {
            let at = layout.mask_offsets[l + 1] as usize;
            let words: u64 = masks[at..at + (w * h) as usize].iter().map(|m| m.count_ones() as u64).sum();
            let columns = w as u64 * h as u64;
            self.pyramid_words_read += 4 * (columns + words);
            self.pyramid_words_written += columns + words;
        }
        self.pyramid_words_cleared = layout.total_words;
    }

    /// Adds the denoiser's tiles from a frame's flags (`Frame::read_denoise_tiles`).
    pub fn add_denoise_tiles(&mut self, flags: &[u32]) {
        self.denoise_tiles = flags.len() as u64;
        self.denoise_tiles_filtered = flags.iter().filter(|&&f| f != 0).count() as u64;
    }

    /// Voxel words read (screen and world) per AO sample point: the mean.
    pub fn words_per_point(&self) -> f64 {
        (self.screen_words + self.world_words) as f64 / self.points.max(1) as f64
    }

    /// The words per point that `fraction` of the points read at most, to the histogram's
    /// [`COUNTER_BUCKET_WORDS`]-word resolution (the bucket's upper edge).
    pub fn words_per_point_quantile(&self, fraction: f64) -> u64 {
        let total: u64 = self.histogram.iter().sum();
        let want = (fraction * total as f64).ceil() as u64;
        let mut seen = 0;
        for (b, &n) in self.histogram.iter().enumerate() {
            seen += n;
            if seen >= want.max(1) {
                return (b as u64 + 1) * COUNTER_BUCKET_WORDS as u64;
            }
        }
        self.histogram.len() as u64 * COUNTER_BUCKET_WORDS as u64
    }

    /// Bytes of voxel words the pass read.
    pub fn bytes_read(&self) -> u64 {
        4 * (self.screen_words + self.world_words)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_come_from_the_histogram() {
        let mut words = vec![0u32; COUNTER_WORDS as usize];
        words[COUNTER_POINTS as usize] = 100;
        words[COUNTER_SCREEN_WORDS as usize] = 1000;
        // 90 points read 0–3 words, 9 read 8–11, 1 read 40–43.
        let histogram = COUNTER_TOTALS as usize;
        words[histogram] = 90;
        words[histogram + 2] = 9;
        words[histogram + 10] = 1;
        let c = OcclusionCounters::from_words(&words);
        assert_eq!(c.words_per_point(), 10.0);
        assert_eq!(c.words_per_point_quantile(0.5), 4);
        assert_eq!(c.words_per_point_quantile(0.99), 12);
        assert_eq!(c.words_per_point_quantile(1.0), 44);
        assert_eq!(c.bytes_read(), 4000);
    }
}
