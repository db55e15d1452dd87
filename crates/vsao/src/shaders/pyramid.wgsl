// The column pyramid: OR-reduced voxel columns, for the exact traversal of the occlusion pass.
// Reads: the voxel slabs (level 1) or the pyramid's level below. Writes: one pyramid level.
//
// Column c of level l holds, in every bin, the OR of that bin over the 2^l × 2^l pixels it
// covers. A segment whose depth range in a level-l cell meets no set bit of the cell's column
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

// One thread per column of the target level: each word is the OR of that word of the 2 × 2
// child columns. In the tiled layout word w of a column lies w planes after its word 0, so the
// four children's word-0 indices and the plane sizes are found once and the loop over words only
// strides. (One thread per word, with the word in the dispatch's z, was measured slower on
// lavapipe: 430 against 190 ms at 1024² and 512 bins.)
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
    let words = frame.bins / 32u;
    for (var w = 0u; w < words; w++) {
        var bits = 0u;
        if l > 1u {
            for (var k = 0u; k < children; k++) {
                bits |= pyramid[child0[k] + w * child_plane];
            }
        } else if frame.slabs == 1u {
            for (var k = 0u; k < children; k++) {
                bits |= slab0[child0[k] + w * child_plane];
            }
        } else {
            // A grid split into slabs: each word picks its slab.
            for (var k = 0u; k < 4u; k++) {
                let child = c * 2u + vec2u(k & 1u, k >> 1u);
                if all(child < child_size) {
                    bits |= voxel_word(child, w);
                }
            }
        }
        pyramid[out0 + w * plane] = bits;
    }
}
