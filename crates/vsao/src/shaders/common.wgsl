// Shared by every vsao shader (prepended to each pass's source): the per-frame constants, the
// camera projection, the depth-bin math and the voxel layout. One copy; no pass re-derives them.

// Mirrors `FrameUniforms` in frame.rs field for field.
struct Frame {
    view_from_world: mat4x4f,
    clip_from_view: mat4x4f,
    size_px: vec2u,
    // (tan(fov_x/2), tan(fov_y/2)): the image plane's half-extent at view depth 1.
    tan_half_fov: vec2f,
    // Depth bins: uniform in view depth over [bin_near, bin_far] (§3).
    bin_near: f32,
    bin_far: f32,
    bins: u32,
    words_per_slab: u32,
    // Occlusion settings (§6).
    radius: f32,
    samples: u32,
    steps: u32,
    seed: u32,
    estimator: u32,
    slabs: u32,
    _pad0: u32,
    _pad1: u32,
}

// Depths are snapped to 1/DEPTH_SUBSTEPS of a bin before binning, as rasterizers snap vertices to
// sub-pixel steps: geometry exactly on a bin centre then bins the same way whatever the last bit
// of its interpolated depth, so the GPU grid matches its CPU model bit for bit.
const DEPTH_SUBSTEPS: f32 = 256.0;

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

// Voxel layout (documented in voxelize.rs): word `w` of pixel `px` lives in slab
// w / words_per_slab at index (y·W + x)·words_per_slab + w % words_per_slab.
fn voxel_slab(frame: Frame, word: u32) -> u32 {
    return word / frame.words_per_slab;
}
fn voxel_index(frame: Frame, px: vec2u, word: u32) -> u32 {
    return (px.y * frame.size_px.x + px.x) * frame.words_per_slab + word % frame.words_per_slab;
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
// The golden ratio's fractional part: the second coordinate of the Fibonacci lattice.
const GOLDEN: f32 = 0.61803398874989;

// PCG hash (Jarzynski & Olano 2020, "Hash Functions for GPU Rendering").
fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Two uniform numbers in [0, 1) for a pixel: its rotation and shift of the sample set.
fn pixel_jitter(px: vec2u, seed: u32) -> vec2f {
    let h0 = pcg_hash(px.x ^ pcg_hash(px.y ^ pcg_hash(seed)));
    let h1 = pcg_hash(h0);
    return vec2f(f32(h0 >> 8u), f32(h1 >> 8u)) / 16777216.0;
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

// Mirrors `LevelUniforms` in multires.rs.
struct Level {
    level: u32,
    levels: u32,
    size: vec2u,
    offset: u32,
    parent_offset: u32,
    parent_size: vec2u,
    child_size: vec2u,
    child_offset: u32,
    curvature_threshold: f32,
    depth_threshold: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// Most levels, and the workgroup size of passes over a level's list of marked texels.
const MAX_LEVELS: u32 = 8u;
const LIST_WORKGROUP: u32 = 64u;

// Flags, stored as small exact integers in w.
const COVERED: u32 = 1u;   // some pixel of the texel has geometry
const VALID: u32 = 2u;     // the texel is smooth enough at this level: its AO is defined here
const MARKED: u32 = 4u;    // AO is computed at this level (valid here, not valid one level up)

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
