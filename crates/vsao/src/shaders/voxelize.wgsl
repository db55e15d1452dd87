// Screen-space solid voxelization (§3, after Eisemann & Décoret 2008), made robust to open and
// overlapping meshes (voxelize.rs documents the layers and shells).
// Reads: scene positions (vertex buffer). Writes: the voxel slabs,
// by atomic XOR (parity) and OR (unions, shells); the union scratch grid.
//
// Every triangle is rasterized, front and back, with no depth test. A fragment at view depth d
// flips the parity of the bins behind d; after all fragments a bin is 1 exactly where its centre
// is inside a closed surface. WebGPU has no framebuffer logic ops, so the XOR is an atomicXor
// on a storage buffer.

@group(0) @binding(0) var<uniform> frame: Frame;
// The voxel slabs and voxel_xor, voxel_or, voxel_load, voxel_store (word `word` of pixel `px`)
// are appended for the grid's slab count (voxelize.rs, slab_wgsl): one binding and no choice of
// slab when the grid fits one buffer.

struct VertexOut {
    @builtin(position) clip: vec4f,
    @location(0) depth_vs: f32,
}

@vertex
fn vs_main(@location(0) pos_ws: vec3f) -> VertexOut {
    let pos_vs = frame.view_from_world * vec4f(pos_ws, 1.0);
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
}

// One flip at the fragment's first bin; `resolve_parity` spreads it to the far plane.
@fragment
fn fs_parity(in: VertexOut) {
    let px = vec2u(in.clip.xy);
    let first = first_bin_behind(frame, in.depth_vs);
    if first < frame.bins {
        voxel_xor(px, first / 32u, 1u << (first % 32u));
    }
}

// A sheet (an open surface that bounds no volume), seen from the camera, gets a thin solid shell
// behind it: the bins whose centres lie in [d, d + T) along the view axis are set, whatever was
// there (an OR: shells and solids unite, and nothing inverts). T is at least 2 bins, one point
// step (shell_min) and the surface's depth change to the next pixel, or `shell_override`.
@fragment
fn fs_shell(in: VertexOut) {
    let px = vec2u(in.clip.xy);
    var t = max(2.0 * bin_size(frame), frame.shell_min);
    if frame.shell_override > 0.0 {
        t = frame.shell_override;
    }
    // Seen at a grazing angle, a shell thinner than the depth change between pixels would not
    // touch from column to column, and a traversal could pass between its voxels.
    t = max(t, fwidth(in.depth_vs));
    let first = first_bin_behind(frame, in.depth_vs);
    // At least the fragment's own bin, so that no surface is lost between bin centres.
    let end = min(max(first_bin_behind(frame, in.depth_vs + t), first + 1u), frame.bins);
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
}

const WORKGROUP: u32 = 8u;

// Turns parity flips into occupancy: bin k = XOR of the flips at bins 0..=k, a running XOR
// along depth. Within a word the prefix XOR takes five shift-XORs; the carry into the next word
// is the parity of everything before it.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn resolve_parity(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= frame.size_px) {
        return;
    }
    var carry = 0u;
    for (var w = 0u; w < frame.bins / 32u; w++) {
        var x = voxel_load(id.xy, w);
        x ^= x << 1u;
        x ^= x << 2u;
        x ^= x << 4u;
        x ^= x << 8u;
        x ^= x << 16u;
        x ^= carry;
        voxel_store(id.xy, w, x);
        carry = select(0u, 0xffffffffu, (x >> 31u) != 0u);
    }
}

// The union scratch grid: one parity layer's flips, laid out as a one-buffer grid.
@group(2) @binding(0) var<storage, read_write> scratch: array<u32>;

// Where the layer being resolved can have fragments (voxelize.rs, LayerExtent).
struct LayerExtent {
    origin: vec2u,
    size: vec2u,
    depth_lo: f32,
    depth_hi: f32,
    _pad: vec2u,
}
@group(3) @binding(0) var<uniform> layer: LayerExtent;

// Whether resolve_union clears the tail of an odd column (a layer of nearly closed meshes).
override CLIP_TAIL: bool = false;

// Resolves the layer in `scratch` (a running XOR along depth, as resolve_parity) and ORs it into
// the grid: closed solids of different layers unite instead of cancelling. With CLIP_TAIL, a
// column whose flips are odd in number (a view ray that came in through a hole) is cleared from
// its last flip on: without it the inversion would run to the far plane.
//
// Only the layer's pixels and the words of its depths are visited: no flip lies outside them,
// and past the last word the parity holds. Each scratch word read is zeroed for the next layer.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn resolve_union(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= layer.size) {
        return;
    }
    let px = layer.origin + id.xy;
    if any(px >= frame.size_px) {
        return;
    }
    let words = frame.bins / 32u;
    let w_lo = first_bin_behind(frame, layer.depth_lo) / 32u;
    let w_hi = min(first_bin_behind(frame, layer.depth_hi) / 32u, words - 1u);
    if w_lo > w_hi {
        return;
    }
    // The tail: bins from `tail` on are cleared (bins when nothing is clipped).
    var tail = frame.bins;
    if CLIP_TAIL {
        var odd = 0u;
        var last = 0u;
        for (var w = w_lo; w <= w_hi; w++) {
            let f = scratch[voxel_index(frame, px, w)];
            odd ^= countOneBits(f) & 1u;
            if f != 0u {
                last = w * 32u + 31u - countLeadingZeros(f);
            }
        }
        if odd != 0u {
            tail = last;
        }
    }
    var carry = 0u;
    for (var w = w_lo; w <= w_hi; w++) {
        let i = voxel_index(frame, px, w);
        var x = scratch[i];
        scratch[i] = 0u;
        x ^= x << 1u;
        x ^= x << 2u;
        x ^= x << 4u;
        x ^= x << 8u;
        x ^= x << 16u;
        x ^= carry;
        carry = select(0u, 0xffffffffu, (x >> 31u) != 0u);
        // Keep the bins below the tail.
        if tail <= w * 32u {
            x = 0u;
        } else if tail < w * 32u + 32u {
            x &= (1u << (tail - w * 32u)) - 1u;
        }
        if x != 0u {
            voxel_store(px, w, voxel_load(px, w) | x);
        }
    }
    // A solid that reaches past the bins' far end (its back face is not in the grid) fills the
    // rest of the column; a clipped tail has already ended.
    if carry != 0u && tail == frame.bins {
        for (var w = w_hi + 1u; w < words; w++) {
            voxel_store(px, w, 0xffffffffu);
        }
    }
}
