// The column pyramid: OR-reduced voxel columns, for the exact traversal of the occlusion pass.
// Reads: the voxel slabs (level 1) or the pyramid's level below. Writes: one pyramid level.
//
// Column c of level l holds, in every bin, the OR of that bin over the 2^l × 2^l pixels it
// covers. A segment whose depth range in a level-l cell meets no set bit of the cell's column
// meets no occupied voxel in any pixel of the cell: the traversal skips the cell whole, as a
// Hi-Z trace skips empty depth tiles (Uludag 2014, "Hi-Z Screen-Space Cone-Traced Reflections").

@group(0) @binding(0) var<uniform> frame: Frame;
// The voxelization's own bind group (read-write slabs), declared with voxel_word(px, word) for
// the grid's slab count (voxelize.rs, slab_wgsl): reading the grid through it keeps the pass free
// of a second, read-only binding of the same buffers.
@group(2) @binding(0) var<uniform> target_level: vec4u;
@group(2) @binding(1) var<storage, read_write> pyramid: array<u32>;

const WORKGROUP: u32 = 8u;

// One thread per column of the target level: each word is the OR of that word of the 2 × 2
// child columns. The children are clamped to the level below, so that at an odd edge a child
// repeats, which the OR ignores: no branch and no per-thread array, which lavapipe keeps in
// memory (measured with the slab bindings specialised: 61 against 287 ms, bunny + floor at 1024²
// with the 10% guard band, 512 bins, wall-clock). In the tiled layout word w of a
// column lies w planes after its word 0, so the loop over words only strides. (One thread per
// word, with the word in the dispatch's z, was measured slower on lavapipe: 430 against 190 ms.)
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn reduce(@builtin(global_invocation_id) id: vec3u) {
    let l = target_level.x;
    let size = pyramid_size(frame, l);
    let c = id.xy;
    if any(c >= size) {
        return;
    }
    let child_size = pyramid_size(frame, l - 1u);
    let last = child_size - vec2u(1u);
    let c00 = min(c * 2u, last);
    let c11 = min(c * 2u + vec2u(1u), last);
    let c10 = vec2u(c11.x, c00.y);
    let c01 = vec2u(c00.x, c11.y);
    let plane = tiled_index(size, vec2u(0u), 1u);
    let child_plane = tiled_index(child_size, vec2u(0u), 1u);
    let out0 = pyramid_index(frame, l, c, 0u);
    let words = frame.bins / 32u;
    if l > 1u {
        let i00 = pyramid_index(frame, l - 1u, c00, 0u);
        let i10 = pyramid_index(frame, l - 1u, c10, 0u);
        let i01 = pyramid_index(frame, l - 1u, c01, 0u);
        let i11 = pyramid_index(frame, l - 1u, c11, 0u);
        for (var w = 0u; w < words; w++) {
            let o = w * child_plane;
            pyramid[out0 + w * plane] = pyramid[i00 + o] | pyramid[i10 + o] | pyramid[i01 + o] | pyramid[i11 + o];
        }
    } else if frame.slabs == 1u {
        let i00 = voxel_index(frame, c00, 0u);
        let i10 = voxel_index(frame, c10, 0u);
        let i01 = voxel_index(frame, c01, 0u);
        let i11 = voxel_index(frame, c11, 0u);
        for (var w = 0u; w < words; w++) {
            let o = w * child_plane;
            pyramid[out0 + w * plane] = slab0[i00 + o] | slab0[i10 + o] | slab0[i01 + o] | slab0[i11 + o];
        }
    } else {
        // A grid split into slabs: each word picks its slab.
        for (var w = 0u; w < words; w++) {
            pyramid[out0 + w * plane] = voxel_word(c00, w) | voxel_word(c10, w) | voxel_word(c01, w) | voxel_word(c11, w);
        }
    }
}
