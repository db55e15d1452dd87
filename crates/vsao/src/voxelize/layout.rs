//! Where each bit of the voxel grid lies: the slabs ([`VoxelLayout`]), the tiled, word-major
//! order within a slab ([`tiled_index`]), the bin a depth falls in ([`first_bin_behind`]) and the
//! shape the passes that bind the grid are built for ([`GridShape`]).

#[cfg(any(test, feature = "testing"))]
use crate::bounds::BinRange;
/// The tiles' side and the depth snapping, which the shaders share ([`crate::shader`]).
pub use crate::shader::TILE;

/// The most slabs a shader binds (1024 bins).
pub const MAX_SLABS: u32 = 8;
/// The largest grid kept in one buffer: WebGPU's default `max_storage_buffer_binding_size`. In
/// one buffer every read and write addresses one binding, with no per-word choice of slab that
/// could differ between neighbouring pixels at different depths.
pub const SINGLE_BINDING_BYTES: u64 = 128 << 20;

/// How the bits of a grid are spread over the slabs and tiles (see [`crate::voxelize`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VoxelLayout {
    pub width: u32,
    pub height: u32,
    pub bins: u32,
    pub words: u32,
    pub slabs: u32,
    pub words_per_slab: u32,
}

/// Index of word `w` of column `(x, y)` in a tiled, word-major grid of `size` columns: the CPU
/// twin of `tiled_index` in common.wgsl (see [`crate::voxelize`]).
pub fn tiled_index(size: (u32, u32), x: u32, y: u32, w: u32) -> usize {
    let tiles = (size.0.div_ceil(TILE), size.1.div_ceil(TILE));
    let tile = (y / TILE) * tiles.0 + x / TILE;
    ((w as usize * tiles.0 as usize * tiles.1 as usize + tile as usize) * (TILE * TILE) as usize) + ((y % TILE) * TILE + x % TILE) as usize
}

/// Words of one word-plane of a tiled grid of `size` columns (its size padded to whole tiles).
pub fn tiled_plane_words(size: (u32, u32)) -> u64 {
    size.0.div_ceil(TILE) as u64 * size.1.div_ceil(TILE) as u64 * (TILE * TILE) as u64
}

impl VoxelLayout {
    /// The layout of a grid: one buffer up to [`SINGLE_BINDING_BYTES`], else the fewest slabs of
    /// at most that size.
    #[cfg(any(test, feature = "testing"))]
    pub fn new(width: u32, height: u32, bins: u32) -> VoxelLayout {
        VoxelLayout::with_single_binding(width, height, bins, SINGLE_BINDING_BYTES, MAX_SLABS)
    }
    /// As [`VoxelLayout::new`], with slabs of at most `single_binding_bytes`: the fewest slabs
    /// (up to `max_slabs`, at most [`MAX_SLABS`]) that fit, else as many as there may be (the size
    /// check then refuses).
    pub fn with_single_binding(width: u32, height: u32, bins: u32, single_binding_bytes: u64, max_slabs: u32) -> VoxelLayout {
        let words = (bins / 32).max(1);
        let plane_bytes = tiled_plane_words((width, height)) * 4;
        let max_slabs = max_slabs.clamp(1, MAX_SLABS).min(words);
        let slabs = (1..=max_slabs).find(|&s| words.div_ceil(s) as u64 * plane_bytes <= single_binding_bytes).unwrap_or(max_slabs);
        VoxelLayout { width, height, bins, words: bins / 32, slabs, words_per_slab: words.div_ceil(slabs) }
    }
    /// Columns of the grid.
    pub fn pixels(&self) -> u64 {
        self.width as u64 * self.height as u64
    }
    /// Bytes of one slab buffer.
    pub fn slab_bytes(&self) -> u64 {
        tiled_plane_words((self.width, self.height)) * self.words_per_slab as u64 * 4
    }
    /// Bytes of the whole grid on the GPU.
    pub fn total_bytes(&self) -> u64 {
        self.slab_bytes() * self.slabs as u64
    }
    /// The slab and index within it of word `w` of pixel `(x, y)`.
    pub fn index(&self, x: u32, y: u32, w: u32) -> (usize, usize) {
        ((w / self.words_per_slab) as usize, tiled_index((self.width, self.height), x, y, w % self.words_per_slab))
    }
}

/// The first bin whose centre is at or behind `depth_vs`, in `[0, bins]`; the CPU twin of
/// `first_bin_behind` in common.wgsl.
#[cfg(any(test, feature = "testing"))]
pub fn first_bin_behind(range: BinRange, bins: u32, depth_vs: f32) -> u32 {
    let bin_size = (range.far - range.near) / bins as f32;
    let t = (depth_vs - range.near) / bin_size - 0.5;
    let snapped = (t.clamp(-1.0, bins as f32) * crate::shader::DEPTH_SUBSTEPS).round() / crate::shader::DEPTH_SUBSTEPS;
    snapped.ceil().max(0.0) as u32
}

/// What the passes that bind the grid are built for: its slab count, and whether the column
/// pyramid lies in the grid's own buffer, after the grid (one binding for both, so that a
/// traversal reads every level of the pyramid, the grid included, through one binding: on lavapipe
/// a read that may go to either of two bindings costs both).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridShape {
    pub slabs: u32,
    pub pyramid_in_grid: bool,
}

impl GridShape {
    /// `slabs` slabs, with the pyramid in its own buffer.
    pub fn slabs(slabs: u32) -> GridShape {
        GridShape { slabs, pyramid_in_grid: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_is_one_buffer_when_it_fits_else_128_bin_slabs() {
        let l = VoxelLayout::new(10, 10, 512);
        assert_eq!((l.words, l.slabs, l.words_per_slab), (16, 1, 16));
        // Nothing fits in 0 bytes: as many slabs as there can be.
        let split = |bins| VoxelLayout::with_single_binding(10, 10, bins, 0, MAX_SLABS);
        assert_eq!([512, 160, 32].map(|b| (split(b).words, split(b).slabs, split(b).words_per_slab)), [(16, 8, 2), (5, 5, 1), (1, 1, 1)]);
        // The fewest slabs that fit: 3072² at 512 bins (36 MiB a word) in 6 slabs of 3 words.
        let wide = VoxelLayout::new(3072, 3072, 512);
        assert_eq!((wide.slabs, wide.words_per_slab), (6, 3));
        // 1024² at 1024 bins is exactly 128 MiB: one buffer; 4K is split, 16 bytes a pixel a slab.
        assert_eq!(VoxelLayout::new(1024, 1024, 1024).slabs, 1);
        let uhd = VoxelLayout::new(3840, 2160, 1024);
        assert_eq!((uhd.slabs, uhd.slab_bytes()), (8, 3840 * 2160 * 16));
    }

    #[test]
    fn tiled_index_is_a_bijection_onto_the_padded_planes() {
        let (w, h, words) = (10u32, 7u32, 3u32);
        let mut seen = vec![false; (tiled_plane_words((w, h)) * words as u64) as usize];
        for y in 0..h {
            for x in 0..w {
                for k in 0..words {
                    let i = tiled_index((w, h), x, y, k);
                    assert!(!seen[i], "{x},{y},{k} collides");
                    seen[i] = true;
                }
            }
        }
        // A 4 × 4 tile of one word is 16 consecutive words: one 64-byte line.
        let tile: Vec<usize> = (0..16).map(|i| tiled_index((w, h), 4 + i % 4, i / 4, 1)).collect();
        assert_eq!(tile.iter().max().unwrap() - tile.iter().min().unwrap(), 15);
    }

    #[test]
    fn first_bin_rule_at_centres_and_edges() {
        let r = BinRange { near: 1.0, far: 129.0 };
        // Bin k spans [1 + k, 2 + k), centre 1.5 + k.
        assert_eq!(first_bin_behind(r, 128, 5.5), 4, "exactly on bin 4's centre flips bin 4");
        assert_eq!(first_bin_behind(r, 128, 5.5 + 1e-4), 4, "within 1/512 bin of the centre is snapped onto it");
        assert_eq!(first_bin_behind(r, 128, 5.5 + 0.01), 5);
        assert_eq!(first_bin_behind(r, 128, 5.0), 4, "on the edge between bins 3 and 4");
        assert_eq!(first_bin_behind(r, 128, 0.2), 0, "in front of near flips everything");
        assert_eq!(first_bin_behind(r, 128, 500.0), 128, "behind far flips nothing");
    }
}
