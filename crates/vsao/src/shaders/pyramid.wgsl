// The column pyramid: OR-reduced voxel columns, for the exact traversal of the occlusion pass.
// Reads: the voxel slabs (level 1) or the pyramid's level below, and their occupied-word masks.
// Writes: one pyramid level and its masks.
//
// Column c of level l holds, in every bin, the OR of that bin over the 2^l × 2^l pixels it
// covers. A segment whose depth range in a level-l cell meets no set bit of the cell's column
// meets no occupied voxel in any pixel of the cell: the traversal skips the cell whole, as a
// Hi-Z trace skips empty depth tiles (Uludag 2014, "Hi-Z Screen-Space Cone-Traced Reflections").

@group(0) @binding(0) var<uniform> frame: Frame;
// The voxelization's own bind group (read-write slabs), declared with voxel_word(px, word) for
// the grid's slab count (voxelize/wgsl.rs, slab_wgsl): reading the grid through it keeps the pass free
// of a second, read-only binding of the same buffers.
@group(2) @binding(0) var<uniform> target_level: PyramidLevel;
// The pyramid's buffer (its own at group 2, binding 1, or the grid's first slab), read and written
// through pyramid_word(i) and pyramid_store(i, value), declared with the slabs.


// One thread per column of the target level: each word is the OR of that word of the 2 × 2
// child columns. The children are clamped to the level below, so that at an odd edge a child
// repeats, which the OR ignores: no branch and no per-thread array, which lavapipe keeps in
// memory. In the tiled layout word w of a column lies w planes after its word 0, so the loop over
// words only strides; a thread a column runs faster on lavapipe than a thread a word
// (docs/performance.md, "What was removed" and "Tried and not kept"). Level 1 reads the grid and
// the levels above read the pyramid: two entry points.
struct Children {
    c00: vec2u,
    c10: vec2u,
    c01: vec2u,
    c11: vec2u,
    out0: u32,
    plane: u32,
    child_plane: u32,
    // Columns of the target level and of the level below.
    size: vec2u,
    child_size: vec2u,
}

fn children(c: vec2u, l: u32) -> Children {
    let size = pyramid_size(frame, l);
    let child_size = pyramid_size(frame, l - 1u);
    let last = child_size - vec2u(1u);
    let c00 = min(c * 2u, last);
    let c11 = min(c * 2u + vec2u(1u), last);
    return Children(
        c00,
        vec2u(c11.x, c00.y),
        vec2u(c00.x, c11.y),
        c11,
        pyramid_index(frame, l, c, 0u),
        tiled_index(size, vec2u(0u), 1u),
        tiled_index(child_size, vec2u(0u), 1u),
        size,
        child_size,
    );
}

// Index of column c's occupied-word mask in a level of `size` columns whose masks start at
// `offset` (PyramidLevel's mask_below and mask_level).
fn mask_index(offset: u32, size: vec2u, c: vec2u) -> u32 {
    return offset + c.y * size.x + c.x;
}

// The children's occupied-word masks, and the target's (their OR), which the level above reads.
// Only the words it names are reduced: every other word is zero in all four children, and the
// pass clears the pyramid before the first level (PyramidPass::record).
fn child_masks(k: Children, c: vec2u) -> vec4u {
    let below = target_level.mask_below;
    let m = vec4u(word_masks[mask_index(below, k.child_size, k.c00)], word_masks[mask_index(below, k.child_size, k.c10)],
                  word_masks[mask_index(below, k.child_size, k.c01)], word_masks[mask_index(below, k.child_size, k.c11)]);
    word_masks[mask_index(target_level.mask_level, k.size, c)] = m.x | m.y | m.z | m.w;
    return m;
}

// Level 1, from the grid.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn reduce_grid(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= pyramid_size(frame, 1u)) {
        return;
    }
    let k = children(id.xy, 1u);
    let m = child_masks(k, id.xy);
    var bits = m.x | m.y | m.z | m.w;
    if SLABS == 1u {
        let i00 = voxel_index(frame, k.c00, 0u);
        let i10 = voxel_index(frame, k.c10, 0u);
        let i01 = voxel_index(frame, k.c01, 0u);
        let i11 = voxel_index(frame, k.c11, 0u);
        while bits != 0u {
            let w = firstTrailingBit(bits);
            bits &= bits - 1u;
            let o = w * k.child_plane;
            pyramid_store(k.out0 + w * k.plane, slab0[i00 + o] | slab0[i10 + o] | slab0[i01 + o] | slab0[i11 + o]);
        }
    } else {
        // A grid split into slabs: each word picks its slab.
        while bits != 0u {
            let w = firstTrailingBit(bits);
            bits &= bits - 1u;
            pyramid_store(k.out0 + w * k.plane, voxel_word(k.c00, w) | voxel_word(k.c10, w) | voxel_word(k.c01, w) | voxel_word(k.c11, w));
        }
    }
}

// Level l > 1, from level l − 1.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn reduce_pyramid(@builtin(global_invocation_id) id: vec3u) {
    let l = target_level.level;
    if any(id.xy >= pyramid_size(frame, l)) {
        return;
    }
    let k = children(id.xy, l);
    let m = child_masks(k, id.xy);
    var bits = m.x | m.y | m.z | m.w;
    let i00 = pyramid_index(frame, l - 1u, k.c00, 0u);
    let i10 = pyramid_index(frame, l - 1u, k.c10, 0u);
    let i01 = pyramid_index(frame, l - 1u, k.c01, 0u);
    let i11 = pyramid_index(frame, l - 1u, k.c11, 0u);
    while bits != 0u {
        let w = firstTrailingBit(bits);
        bits &= bits - 1u;
        let o = w * k.child_plane;
        pyramid_store(k.out0 + w * k.plane, pyramid_word(i00 + o) | pyramid_word(i10 + o) | pyramid_word(i01 + o) | pyramid_word(i11 + o));
    }
}
