// Shared by every vsao shader (prepended to each pass's source): the per-frame constants, the
// camera projection, the depth-bin math and the voxel layout. One copy; no pass re-derives them.

// `struct Frame`, the per-frame constants, is declared with the shared constants, from
// `FrameUniforms` (shader/shared.rs, which documents its fields), as are the other structs the
// host writes into uniforms: `Level`, `PyramidLevel`, `LayerExtent`, `WorldBuild`
// (shader/shared.rs, shared_structs), and `VisibilityStorage`, the AO passes' output.

// The frames a history texel (its two words, pack_history) averages: the top 8 bits of its
// second word, in thirds of a frame. Read by the temporal stage and the denoiser after it.
fn history_frames(w: vec2u) -> f32 {
    return f32(w.y >> 24u) / 3.0;
}

// A history texel (temporal.wgsl), two words: the AO as 16-bit unorm and the view depth over
// the camera's far distance as a half float; the normal's 24-bit code and the frames averaged,
// in thirds of a frame, above it (8 bits, up to MAX_HISTORY_FRAMES). Written by the temporal
// stage and the top-up (occlusion.wgsl); unpacked as (AO, frames, view depth, normal code) by the
// stage's unpack_history. `far` is the camera's far distance in the texel's frame.
fn pack_history(ao: f32, frames: f32, depth: f32, code: u32, far: f32) -> vec2u {
    let depth_bits = pack2x16float(vec2f(depth / far, 0.0)) & 0xffffu;
    let ao_bits = u32(round(clamp(ao, 0.0, 1.0) * 65535.0));
    return vec2u(ao_bits | (depth_bits << 16u), code | (u32(round(min(frames, MAX_HISTORY_FRAMES) * 3.0)) << 24u));
}

// The normal's octahedral code, 12 bits a coordinate.
fn encode_normal(n: vec3f) -> u32 {
    var o = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    if n.z < 0.0 {
        o = (1.0 - abs(o.yx)) * select(vec2f(-1.0), vec2f(1.0), o >= vec2f(0.0));
    }
    let q = vec2u(round(clamp(o * 0.5 + 0.5, vec2f(0.0), vec2f(1.0)) * 4095.0));
    return (q.x << 12u) | q.y;
}

// Whether pixel `px`'s AO is computed (see Frame.active_min).
fn is_active(frame: Frame, px: vec2u) -> bool {
    return all(px >= frame.active_min) && all(px < frame.active_max);
}

// Whether texel `t` of multiresolution level `l` is computed: its footprint of 2^l pixels a side,
// widened by two texels, meets the active pixels. Two texels: upsampling a texel reads its
// parent's neighbours, one parent texel (two of this level's) away, so those are computed too.
fn is_active_texel(frame: Frame, t: vec2u, l: u32) -> bool {
    let s = i32(1u << l);
    let lo = vec2i(t) * s - 2 * s;
    let hi = (vec2i(t) + 1) * s + 2 * s;
    return all(hi > vec2i(frame.active_min)) && all(lo < vec2i(frame.active_max));
}

// Depths are snapped to 1/DEPTH_SUBSTEPS (shared with the host) of a bin before binning, as rasterizers snap vertices to
// sub-pixel steps: geometry exactly on a bin centre then bins the same way whatever the last bit
// of its interpolated depth, so the GPU grid matches its CPU model bit for bit.

fn bin_size(frame: Frame) -> f32 {
    return (frame.bin_far - frame.bin_near) / f32(frame.bins);
}

// The first bin whose centre lies at or behind `depth_vs`, in [0, bins]. A surface at this depth
// flips the parity of this bin and every bin behind it (Eisemann & Décoret 2008). A bin is thus
// occupied exactly when its centre, on the pixel-centre ray, is inside a closed surface.
fn first_bin_behind(frame: Frame, depth_vs: f32) -> u32 {
    let t = (depth_vs - frame.bin_near) / bin_size(frame) - 0.5;
    let snapped = round(clamp(t, -1.0, f32(frame.bins)) * DEPTH_SUBSTEPS) / DEPTH_SUBSTEPS;
    return u32(max(ceil(snapped), 0.0));
}

// The bin holding view depth `depth_vs`, or -1 outside [bin_near, bin_far).
fn bin_of_depth(frame: Frame, depth_vs: f32) -> i32 {
    let t = (depth_vs - frame.bin_near) / bin_size(frame);
    if t < 0.0 || t >= f32(frame.bins) {
        return -1;
    }
    return i32(t);
}

// Voxel layout (documented in voxelize/mod.rs): word-major in tiles of TILE × TILE pixels, so that
// one 64-byte line holds one word of a 4 × 4 block of neighbouring pixels, which a traversal
// crossing them reads in turn. Word `w` of pixel `px` lives in slab w / words_per_slab at
// tiled_index(size, px, w % words_per_slab).

// Index of word `w` of column `c` in a tiled, word-major grid of `size` columns:
// ((w·T + tile)·TILE² + (c.y % TILE)·TILE + c.x % TILE), with T = ⌈W/TILE⌉·⌈H/TILE⌉ tiles and
// tile = (c.y / TILE)·⌈W/TILE⌉ + c.x / TILE.
fn tiled_index(size: vec2u, c: vec2u, w: u32) -> u32 {
    let tiles = (size + vec2u(TILE - 1u)) / TILE;
    let tile = (c.y / TILE) * tiles.x + c.x / TILE;
    return (w * tiles.x * tiles.y + tile) * (TILE * TILE) + (c.y % TILE) * TILE + c.x % TILE;
}

// The word masks (voxelize/mod.rs, "Word masks"), one word a column, bit w for the column's word
// w: first the grid's flip masks (the words that hold a parity layer's flips, not yet resolved),
// then its occupied-word masks (words that may be nonzero; every other word is zero), then those
// of each pyramid level.
fn flip_mask_index(frame: Frame, px: vec2u) -> u32 {
    return px.y * frame.size_px.x + px.x;
}

fn occupied_mask_index(frame: Frame, px: vec2u) -> u32 {
    return frame.size_px.x * frame.size_px.y + flip_mask_index(frame, px);
}

// Bits lo..=hi of a word mask (hi < 32); none when lo > hi (WGSL takes shifts modulo 32, so
// that lo = 32 must not reach the shift).
fn word_bits(lo: u32, hi: u32) -> u32 {
    if lo > hi {
        return 0u;
    }
    return (0xffffffffu >> (31u - hi)) & (0xffffffffu << lo);
}

// The modules that bind the grid also get, for its slab count, SLABS, voxel_slab(frame, word)
// and voxel_index(frame, px, word): the slab of word `word` and its index there
// (voxelize/wgsl.rs, slab_wgsl).

// Columns of pyramid level l: level l covers 2^l × 2^l pixels a column.
fn pyramid_size(frame: Frame, l: u32) -> vec2u {
    return (frame.size_px + vec2u((1u << l) - 1u)) >> vec2u(l);
}

// Index of word `w` of column `c` of pyramid level l ≥ 1, each level laid out as the grid is.
fn pyramid_index(frame: Frame, l: u32, c: vec2u, w: u32) -> u32 {
    return frame.pyramid_offsets[(l - 1u) / 4u][(l - 1u) % 4u] + tiled_index(pyramid_size(frame, l), c, w);
}

// View-space position on the ray through a pixel-space point at view depth `depth_vs`.
fn position_vs_from_px(frame: Frame, px: vec2f, depth_vs: f32) -> vec3f {
    let ndc = vec2f(2.0 * px.x / f32(frame.size_px.x) - 1.0, 1.0 - 2.0 * px.y / f32(frame.size_px.y));
    return vec3f(ndc * frame.tan_half_fov, -1.0) * depth_vs;
}

// Pixel-space point and view depth of a view-space position (the inverse of the above).
fn px_from_position_vs(frame: Frame, pos_vs: vec3f) -> vec3f {
    let depth = -pos_vs.z;
    let ndc = pos_vs.xy / (depth * frame.tan_half_fov);
    let px = vec2f((ndc.x + 1.0) * 0.5 * f32(frame.size_px.x), (1.0 - ndc.y) * 0.5 * f32(frame.size_px.y));
    return vec3f(px, depth);
}

// ---- Sampling (shared by every AO method, so they differ only in how they test occlusion) ----

const PI: f32 = 3.14159265358979;
// GOLDEN (the Fibonacci lattice's second coordinate), HILBERT_WIDTH (the side of the tile over
// which the per-pixel pattern repeats), R2 (the R2 sequence's increments) and SEED_STRIDE (the
// sequence's stride between seeds) are shared with the host, which documents them
// (shader/shared.rs).

// Index of pixel (x, y) of a HILBERT_WIDTH² tile along the Hilbert curve (XeGTAO's HilbertIndex).
fn hilbert_index(px: vec2u) -> u32 {
    var x = px.x % HILBERT_WIDTH;
    var y = px.y % HILBERT_WIDTH;
    var index = 0u;
    for (var level = HILBERT_WIDTH / 2u; level > 0u; level /= 2u) {
        let rx = u32((x & level) > 0u);
        let ry = u32((y & level) > 0u);
        index += level * level * ((3u * rx) ^ ry);
        if ry == 0u {
            if rx == 1u {
                x = HILBERT_WIDTH - 1u - x;
                y = HILBERT_WIDTH - 1u - y;
            }
            let t = x;
            x = y;
            y = t;
        }
    }
    return index;
}

// Two numbers in [0, 1) for a pixel: its rotation and shift of the sample set. Pixels near each
// other on the Hilbert curve are near each other in the image and take successive points of the
// R2 sequence, so any small neighbourhood holds well-spread rotations and a small filter
// (denoise.wgsl) averages their errors away instead of keeping white noise (XeGTAO's
// SpatioTemporalNoise).
fn pixel_jitter(px: vec2u, seed: u32) -> vec2f {
    let index = hilbert_index(px) + SEED_STRIDE * seed;
    return fract(0.5 + f32(index) * R2);
}

// Sample i of n cosine-weighted directions in the local frame (z = normal): a Fibonacci
// lattice, shifted per pixel in its first coordinate and rotated per pixel about the normal, so
// that few samples give noise rather than banding. Malley's method: a uniform disc point lifted
// to the hemisphere has density cos θ / π.
fn cosine_direction(i: u32, n: u32, jitter: vec2f) -> vec3f {
    let u = fract((f32(i) + 0.5) / f32(n) + jitter.x);
    let phi = 2.0 * PI * fract(f32(i) * GOLDEN + jitter.y);
    let r = sqrt(u);
    return vec3f(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u)));
}

// An orthonormal basis around unit n (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
fn tangent_frame(n: vec3f) -> mat3x3f {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    let t = vec3f(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    let bt = vec3f(b, s + n.y * n.y * a, -n.y);
    return mat3x3f(t, bt, n);
}

// ---- Multiresolution buffer (§7, Fig. 4): every level's texels in one buffer ----
//
// Texel t of level l covers pixels [t·2^l, (t+1)·2^l). Each texel is a vec4f: x = concave
// curvature, y = depth discontinuity (both max-pooled over the texel), z = AO, w = flags.

// A level's constants are `struct Level`, declared from `LevelUniforms` (shader/shared.rs).

// MAX_LEVELS (most levels), LIST_WORKGROUP (the workgroup size of passes over a level's list of
// marked texels) and the flags below are shared with the host (shader/shared.rs).

// Flags, stored as small exact integers in w: COVERED (some pixel of the texel has geometry),
// VALID (the texel is smooth enough at this level: its AO is defined here), MARKED (AO is computed
// at this level: valid here, not valid one level up).

// Index in the multiresolution buffer of texel `t` of the level at `offset` with `size` texels.
fn texel_index(offset: u32, size: vec2u, t: vec2u) -> u32 {
    return offset + t.y * size.x + t.x;
}

fn texel_flags(t: vec4f) -> u32 {
    return u32(t.w);
}

// The pixel whose G-buffer sample stands for texel `t` of level `l`: the one at the texel's
// centre, clamped to the image.
fn representative_px(t: vec2u, l: u32, size_px: vec2u) -> vec2u {
    let half = (1u << l) >> 1u;
    return min(t * (1u << l) + vec2u(half), size_px - vec2u(1u));
}

// A drawn instance, the vertex stage's per-instance input (geometry.rs, INSTANCE_LAYOUT): world
// from object by columns, and the normals' matrix (its inverse transpose) by columns.
struct Instance {
    @location(2) world_0: vec4f,
    @location(3) world_1: vec4f,
    @location(4) world_2: vec4f,
    @location(5) world_3: vec4f,
    @location(6) normal_0: vec4f,
    @location(7) normal_1: vec4f,
    @location(8) normal_2: vec4f,
}

fn world_position(instance: Instance, pos_os: vec3f) -> vec4f {
    return mat4x4f(instance.world_0, instance.world_1, instance.world_2, instance.world_3) * vec4f(pos_os, 1.0);
}
