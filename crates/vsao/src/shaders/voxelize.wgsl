// Screen-space solid voxelization (§3, after Eisemann & Décoret 2008), made robust to open and
// overlapping meshes (voxelize/mod.rs documents the layers and shells).
// Reads: scene positions (vertex buffer). Writes: the voxel slabs,
// by atomic XOR (parity) and OR (unions, shells); the union scratch grid; the word masks, by
// atomic OR (flips for parity, occupied words for the mask and shells).
//
// Every triangle is rasterized, front and back, with no depth test. A fragment at view depth d
// flips the parity of the bins behind d; after all fragments a bin is 1 exactly where its centre
// is inside a closed surface. WebGPU has no framebuffer logic ops, so the XOR is an atomicXor
// on a storage buffer.

@group(0) @binding(0) var<uniform> frame: Frame;
// The voxel slabs and voxel_xor, voxel_or (word `word` of pixel `px`)
// are appended for the grid's slab count (voxelize/wgsl.rs, slab_wgsl): one binding and no choice of
// slab when the grid fits one buffer.

struct VertexOut {
    @builtin(position) clip: vec4f,
    @location(0) depth_vs: f32,
}

@vertex
fn vs_main(@location(0) pos_os: vec3f, instance: Instance) -> VertexOut {
    let pos_vs = frame.view_from_world * world_position(instance, pos_os);
    var out: VertexOut;
    out.clip = frame.clip_from_view * pos_vs;
    out.depth_vs = -pos_vs.z;
    return out;
}

// Eisemann & Décoret's mask: ones from the fragment's first bin to the far plane.
@fragment
fn fs_mask(in: VertexOut) {
    let px = vec2u(in.clip.xy);
    let first = first_bin_behind(frame, in.depth_vs);
    let words = frame.bins / 32u;
    for (var w = first / 32u; w < words; w++) {
        var mask = 0xffffffffu;
        if w == first / 32u {
            mask = mask << (first % 32u);
        }
        voxel_xor(px, w, mask);
    }
    if first / 32u < words {
        atomicOr(&word_masks[occupied_mask_index(frame, px)], word_bits(first / 32u, words - 1u));
    }
}

// One flip at the fragment's first bin, and its word in the pixel's flip mask; `resolve_parity`
// spreads it to the far plane.
@fragment
fn fs_parity(in: VertexOut) {
    let px = vec2u(in.clip.xy);
    let first = first_bin_behind(frame, in.depth_vs);
    if first < frame.bins {
        voxel_xor(px, first / 32u, 1u << (first % 32u));
        atomicOr(&word_masks[flip_mask_index(frame, px)], 1u << (first / 32u));
    }
}

// A sheet (an open surface that bounds no volume), seen from the camera, gets a thin solid shell
// behind it: the bins whose centres lie in [d, d + T) along the view axis are set, whatever was
// there (an OR: shells and solids unite, and nothing inverts). T is at least 2 bins, one point
// step (shell_min) and the surface's depth change to the next pixel, or `shell_override`.
// The shell's bins for a fragment at view depth `depth_vs`: [first, end).
fn shell_bins(depth_vs: f32) -> vec2u {
    var t = max(2.0 * bin_size(frame), frame.shell_min);
    if frame.shell_override > 0.0 {
        t = frame.shell_override;
    }
    // Seen at a grazing angle, a shell thinner than the depth change between pixels would not
    // touch from column to column, and a traversal could pass between its voxels.
    t = max(t, fwidth(depth_vs));
    let first = first_bin_behind(frame, depth_vs);
    // At least the fragment's own bin, so that no surface is lost between bin centres.
    return vec2u(first, min(max(first_bin_behind(frame, depth_vs + t), first + 1u), frame.bins));
}

@fragment
fn fs_shell(in: VertexOut) {
    let px = vec2u(in.clip.xy);
    let bins = shell_bins(in.depth_vs);
    let first = bins.x;
    let end = bins.y;
    if first >= end {
        return;
    }
    for (var w = first / 32u; w <= (end - 1u) / 32u; w++) {
        let lo = max(first, w * 32u) - w * 32u;
        let hi = min(end, w * 32u + 32u) - w * 32u;
        var mask = 0xffffffffu << lo;
        if hi < 32u {
            mask &= (1u << hi) - 1u;
        }
        voxel_or(px, w, mask);
    }
    atomicOr(&word_masks[occupied_mask_index(frame, px)], word_bits(first / 32u, (end - 1u) / 32u));
}

// ---- Work counters (counters.rs): the fragments the passes above rasterize and the atomics they
// issue, counted by drawing the same triangles again with the same raster state into these
// entries, which only count, when the counters are on (VoxelizePass::record_counts). ----

@group(2) @binding(0) var<storage, read_write> work: array<atomic<u32>>;

fn count_fragment(atomics: u32) {
    atomicAdd(&work[VOXEL_FRAGMENTS], 1u);
    atomicAdd(&work[VOXEL_ATOMICS], atomics);
}

// Each entry's atomics: one a grid word it writes, and one on the word masks when it writes any.
@fragment
fn fs_count_mask(in: VertexOut) {
    let first = first_bin_behind(frame, in.depth_vs);
    let words = frame.bins / 32u - min(first / 32u, frame.bins / 32u);
    count_fragment(words + u32(words > 0u));
}

@fragment
fn fs_count_parity(in: VertexOut) {
    count_fragment(2u * u32(first_bin_behind(frame, in.depth_vs) < frame.bins));
}

// fs_shell's range of bins, one atomic a word it spans.
@fragment
fn fs_count_shell(in: VertexOut) {
    let bins = shell_bins(in.depth_vs);
    var words = 0u;
    if bins.x < bins.y {
        words = (bins.y - 1u) / 32u - bins.x / 32u + 1u;
    }
    count_fragment(words + u32(words > 0u));
}
