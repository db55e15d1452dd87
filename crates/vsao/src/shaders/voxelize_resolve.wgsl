// The voxelization's compute passes (voxelize/pass.rs): the parity resolve, and the union of a parity
// layer from the scratch grid into the grid. Reads and writes the voxel slabs and the word masks
// with plain loads and stores: nothing runs beside these passes, so they need no atomics
// (voxel_load, voxel_store are appended for the grid's slab count, voxelize/wgsl.rs, slab_wgsl).

@group(0) @binding(0) var<uniform> frame: Frame;

// Whether the passes count the words they read and write into `counters` (counters.rs; declared
// with the slabs); a pipeline without it holds none of the counting.
override COUNTERS: bool = false;

// Adds an invocation's words read and written to the counters.
fn count_words(read: u32, written: u32) {
    atomicAdd(&counters[COUNTER_RESOLVE_READ], read);
    atomicAdd(&counters[COUNTER_RESOLVE_WRITTEN], written);
}


// The running XOR of a word's bits from bin 0 up (five shift-XORs), continued from `carry`, the
// parity of everything before the word (all ones or all zeros).
fn prefix_xor(word: u32, carry: u32) -> u32 {
    var x = word;
    x ^= x << 1u;
    x ^= x << 2u;
    x ^= x << 4u;
    x ^= x << 8u;
    x ^= x << 16u;
    return x ^ carry;
}

// Turns parity flips into occupancy: bin k = XOR of the flips at bins 0..=k, a running XOR
// along depth. Within a word the prefix XOR takes five shift-XORs; the carry into the next word
// is the parity of everything before it. Only the words the pixel's flip mask names are read: the
// others are zero, so that a word before the first flip stays zero, a word between flips is the
// carry, and past the last flip the carry runs to the far plane. The flip mask is zeroed for the
// next layer, and the occupied-word mask written.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn resolve_parity(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= frame.size_px) {
        return;
    }
    let flips = word_masks[flip_mask_index(frame, id.xy)];
    var occupied = 0u;
    // For the counters: the grid words stored.
    var stored = 0u;
    if flips != 0u {
        word_masks[flip_mask_index(frame, id.xy)] = 0u;
        var carry = 0u;
        let last = firstLeadingBit(flips);
        for (var w = firstTrailingBit(flips); w <= last; w++) {
            var x = carry;
            if ((flips >> w) & 1u) != 0u {
                x = prefix_xor(voxel_load(id.xy, w), carry);
                voxel_store(id.xy, w, x);
                stored++;
            } else if carry != 0u {
                voxel_store(id.xy, w, x);
                stored++;
            }
            carry = select(0u, 0xffffffffu, (x >> 31u) != 0u);
            occupied |= u32(x != 0u) << w;
        }
        if carry != 0u {
            for (var w = last + 1u; w < frame.bins / 32u; w++) {
                voxel_store(id.xy, w, 0xffffffffu);
            }
            stored += frame.bins / 32u - 1u - last;
            occupied |= word_bits(last + 1u, frame.bins / 32u - 1u);
        }
    }
    word_masks[occupied_mask_index(frame, id.xy)] = occupied;
    if COUNTERS {
        // The flip mask and its flip words read; those words, the carry's and the masks written.
        count_words(1u + countOneBits(flips), stored + 1u + u32(flips != 0u));
    }
}

// The union scratch grid (group 2): one parity layer's flips, laid out as the grid, read and
// written with scratch_load and scratch_store (appended with the slabs' functions).

// Where the layer being resolved can have fragments (`struct LayerExtent`, declared from the
// host's LayerExtent, shader/shared.rs; found by LayerExtent::of in voxelize/pass.rs).
@group(3) @binding(0) var<uniform> layer: LayerExtent;

// Whether resolve_union clears the tail of an odd column (a layer of nearly closed meshes).
override CLIP_TAIL: bool = false;

// Resolves the layer in `scratch` (a running XOR along depth, as resolve_parity) and ORs it into
// the grid: closed solids of different layers unite instead of cancelling. With CLIP_TAIL, a
// column whose flips are odd in number (a view ray that came in through a hole) is cleared from
// its last flip on: without it the inversion would run to the far plane.
//
// Only the layer's pixels, and of each only the scratch words its flip mask names, are visited:
// every other scratch word is zero, and past the last flip the parity holds. Each scratch word
// read is zeroed for the next layer, and so is the flip mask; the grid's occupied-word mask gains
// the words written.
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn resolve_union(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= layer.size) {
        return;
    }
    let px = layer.origin + id.xy;
    if any(px >= frame.size_px) {
        return;
    }
    let flips = word_masks[flip_mask_index(frame, px)];
    if flips == 0u {
        if COUNTERS {
            count_words(1u, 0u);
        }
        return;
    }
    word_masks[flip_mask_index(frame, px)] = 0u;
    let words = frame.bins / 32u;
    let w_lo = firstTrailingBit(flips);
    let w_hi = firstLeadingBit(flips);
    // The tail: bins from `tail` on are cleared (bins when nothing is clipped).
    var tail = frame.bins;
    if CLIP_TAIL {
        var odd = 0u;
        var last = 0u;
        for (var w = w_lo; w <= w_hi; w++) {
            if ((flips >> w) & 1u) != 0u {
                let f = scratch_load(px, w);
                odd ^= countOneBits(f) & 1u;
                if f != 0u {
                    last = w * 32u + 31u - countLeadingZeros(f);
                }
            }
        }
        if odd != 0u {
            tail = last;
        }
    }
    var carry = 0u;
    var occupied = 0u;
    for (var w = w_lo; w <= w_hi; w++) {
        var x = carry;
        if ((flips >> w) & 1u) != 0u {
            x = prefix_xor(scratch_load(px, w), carry);
            scratch_store(px, w, 0u);
        }
        carry = select(0u, 0xffffffffu, (x >> 31u) != 0u);
        // Keep the bins below the tail.
        if tail <= w * 32u {
            x = 0u;
        } else if tail < w * 32u + 32u {
            x &= (1u << (tail - w * 32u)) - 1u;
        }
        if x != 0u {
            voxel_store(px, w, voxel_load(px, w) | x);
            occupied |= 1u << w;
        }
    }
    // A solid that reaches past the bins' far end (its back face is not in the grid) fills the
    // rest of the column; a clipped tail has already ended.
    // For the counters: the grid words ORed into (read and written) and filled (written).
    let ored = countOneBits(occupied);
    var filled = 0u;
    if carry != 0u && tail == frame.bins {
        for (var w = w_hi + 1u; w < words; w++) {
            voxel_store(px, w, 0xffffffffu);
        }
        filled = words - 1u - w_hi;
        occupied |= word_bits(w_hi + 1u, words - 1u);
    }
    if occupied != 0u {
        let m = occupied_mask_index(frame, px);
        word_masks[m] |= occupied;
    }
    if COUNTERS {
        // Read: the flip mask, the flip words (twice with the tail clipped), the grid words ORed
        // into and the occupied mask; written: the flip mask and flip words zeroed, the grid
        // words, the occupied mask.
        let n = countOneBits(flips);
        let masks = u32(occupied != 0u);
        count_words(1u + select(1u, 2u, CLIP_TAIL) * n + ored + masks, 1u + n + ored + filled + masks);
    }
}
