// The column pyramid: OR-reduced voxel columns, for the exact traversal of the occlusion pass.
// Reads: the voxel slabs (level 1) or the pyramid's level below. Writes: one pyramid level.
//
// Column c of level l holds, in each of its bins, the OR over the 2^l × 2^l pixels it covers of
// the grid's bins under it: each level also halves the depth resolution, until one word is left. A segment whose depth range in a level-l cell meets no set bit of the cell's column
// meets no occupied voxel in any pixel of the cell: the traversal skips the cell whole, as a
// Hi-Z trace skips empty depth tiles (Uludag 2014, "Hi-Z Screen-Space Cone-Traced Reflections").

@group(0) @binding(0) var<uniform> frame: Frame;
// The voxelization's own bind group (read-write slabs): reading the grid through it keeps the
// pass free of a second, read-only binding of the same buffers.
@group(1) @binding(0) var<storage, read_write> slab0: array<u32>;
@group(1) @binding(1) var<storage, read_write> slab1: array<u32>;
@group(1) @binding(2) var<storage, read_write> slab2: array<u32>;
@group(1) @binding(3) var<storage, read_write> slab3: array<u32>;
@group(1) @binding(4) var<storage, read_write> slab4: array<u32>;
@group(1) @binding(5) var<storage, read_write> slab5: array<u32>;
@group(1) @binding(6) var<storage, read_write> slab6: array<u32>;
@group(1) @binding(7) var<storage, read_write> slab7: array<u32>;
@group(2) @binding(0) var<uniform> target_level: vec4u;
@group(2) @binding(1) var<storage, read_write> pyramid: array<u32>;

const WORKGROUP: u32 = 8u;

// The same read as occlusion.wgsl's: a WGSL function reads only the bindings its own module
// declares, and this module declares the slabs read-write.
fn voxel_word(px: vec2u, word: u32) -> u32 {
    let i = voxel_index(frame, px, word);
    switch voxel_slab(frame, word) {
        case 0u: { return slab0[i]; }
        case 1u: { return slab1[i]; }
        case 2u: { return slab2[i]; }
        case 3u: { return slab3[i]; }
        case 4u: { return slab4[i]; }
        case 5u: { return slab5[i]; }
        case 6u: { return slab6[i]; }
        case 7u: { return slab7[i]; }
        default: { return 0u; }
    }
}

// Two neighbouring bins ORed into one: the 32 bins of `x` become 16 in the low half, bin k being
// bins 2k and 2k + 1 of x.
fn or_pairs(x: u32) -> u32 {
    var v = (x | (x >> 1u)) & 0x55555555u;
    v = (v | (v >> 1u)) & 0x33333333u;
    v = (v | (v >> 2u)) & 0x0f0f0f0fu;
    v = (v | (v >> 4u)) & 0x00ff00ffu;
    v = (v | (v >> 8u)) & 0x0000ffffu;
    return v;
}

// One thread per column of the target level: the OR of its 2 × 2 child columns, with pairs of
// bins ORed into one while the depth resolution halves (pyramid.rs). In the tiled layout word w
// of a column lies w planes after its word 0, so the children's word-0 indices and the plane
// sizes are found once and the loop over words only strides. (One thread per word, with the
// word in the dispatch's z, was measured slower on lavapipe: 430 against 190 ms at 1024² and 512
// bins.)
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn reduce(@builtin(global_invocation_id) id: vec3u) {
    let l = target_level.x;
    let size = pyramid_size(frame, l);
    let c = id.xy;
    if any(c >= size) {
        return;
    }
    let child_size = pyramid_size(frame, l - 1u);
    let child_plane = tiled_index(child_size, vec2u(0u), 1u);
    let plane = tiled_index(size, vec2u(0u), 1u);
    let out0 = pyramid_index(frame, l, c, 0u);
    let grid_words = frame.bins / 32u;
    let child_shift = select(pyramid_shift(frame, l - 1u), 0u, l == 1u);
    let child_words = (grid_words + (1u << child_shift) - 1u) >> child_shift;
    let halving = pyramid_shift(frame, l) > child_shift;
    let words = select(child_words, (child_words + 1u) / 2u, halving);
    var child0 = array<u32, 4>(0u, 0u, 0u, 0u);
    var children = 0u;
    for (var k = 0u; k < 4u; k++) {
        let child = c * 2u + vec2u(k & 1u, k >> 1u);
        if all(child < child_size) {
            if l == 1u {
                child0[children] = voxel_index(frame, child, 0u);
            } else {
                child0[children] = pyramid_index(frame, l - 1u, child, 0u);
            }
            children++;
        }
    }
    for (var w = 0u; w < words; w++) {
        // The child words this word gathers: w alone, or 2w and 2w + 1 when the depth halves.
        var bits = 0u;
        for (var half = 0u; half < select(1u, 2u, halving); half++) {
            let cw = select(w, 2u * w + half, halving);
            if cw >= child_words {
                continue;
            }
            var child_bits = 0u;
            if l > 1u {
                for (var k = 0u; k < children; k++) {
                    child_bits |= pyramid[child0[k] + cw * child_plane];
                }
            } else if frame.slabs == 1u {
                for (var k = 0u; k < children; k++) {
                    child_bits |= slab0[child0[k] + cw * child_plane];
                }
            } else {
                // A grid split into slabs: each word picks its slab.
                for (var k = 0u; k < 4u; k++) {
                    let child = c * 2u + vec2u(k & 1u, k >> 1u);
                    if all(child < child_size) {
                        child_bits |= voxel_word(child, cw);
                    }
                }
            }
            if halving {
                bits |= or_pairs(child_bits) << (16u * half);
            } else {
                bits |= child_bits;
            }
        }
        pyramid[out0 + w * plane] = bits;
    }
}
