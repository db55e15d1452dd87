// The VSAO occlusion pass (§4–§6) at full resolution.
// Reads: G-buffer (depth_vs, normal_vs, geometric_normal_vs), the voxel slabs and the column
// pyramid. Writes: visibility (R32Float).
//
// Per pixel: `samples` cosine-weighted directions around the shading normal. How a direction is
// tested (docs/estimator.md):
// - TRAVERSAL_EXACT (the default): a direction below the triangle's own plane (the geometric
//   normal's) enters the surface and is blocked; so is one that, within its first pixels on
//   screen, passes just behind a neighbouring pixel's surface (the near field, for occluders
//   nearer the surface than the grid resolves). Otherwise the whole segment from the shaded point
//   to R is traversed through the voxel columns it crosses, coarse to fine over the column
//   pyramid; the direction is blocked exactly when the segment passes through an occupied voxel
//   that is not the surface's own solid, and not in front of the face its pixel shows (the
//   G-buffer's plane there: a column is flat across its pixel, the face is not). The grid's
//   resolution is the only approximation.
// - TRAVERSAL_STEPS (the paper, §6): `steps` points at radii R·s/steps; each point's pixel and
//   view depth name one voxel, and the nearest occupied one is the occluder. What lies between
//   the points is missed.
// The blocked direction's contribution is set by the estimator.
// - The world grid (world_grid.rs): with the exact traversal, a direction that leaves the screen's
//   voxels before R without a hit continues in the world grid from where it left them, by a 3D
//   DDA (Amanatides & Woo 1987), to R. A world voxel blocks it whole.
//
// This file holds the bindings, the pipeline constants, the per-pixel estimator and the entry
// points; the module is composed with its parts (occlusion.rs, shader): the column pyramid's
// traversal (occlusion/traversal.wgsl), the world grid's DDA (occlusion/world.wgsl), point
// stepping and the area estimator (occlusion/steps.wgsl), the near field
// (occlusion/near_field.wgsl), and the directions and the work counters
// (occlusion/directions.wgsl).

@group(0) @binding(0) var<uniform> frame: Frame;
// The voxel slabs, voxel_word(px, word) and pyramid_word(i) are appended for the grid's shape
// (voxelize/wgsl.rs, slab_wgsl): the column pyramid is binding 8, or the grid's first slab after the
// grid.
@group(2) @binding(0) var depth_vs_tex: texture_2d<f32>;
@group(2) @binding(1) var normal_vs_tex: texture_2d<f32>;
@group(2) @binding(2) var visibility_out: VisibilityStorage;
@group(2) @binding(3) var geometric_normal_vs_tex: texture_2d<f32>;

// How a direction is tested and how a blocked one counts: pipeline constants, so that each
// pipeline holds only its own path. The host sets both for every pipeline (occlusion.rs,
// Variant::constants) to one of the TRAVERSAL_* and ESTIMATOR_* that the host shares
// (shader/shared.rs); the defaults are the default variant's.
override TRAVERSAL: u32 = TRAVERSAL_EXACT;
override ESTIMATOR: u32 = ESTIMATOR_VISIBILITY;
// How many invocations share one point's directions (1, 2, 4 or 8), each tracing a contiguous
// part of its sequence (part_of), their occlusion summed in workgroup memory. lavapipe ends an
// invocation's loops once they have run 65,535 iterations in all (gallivm's
// LP_MAX_TGSI_LOOP_ITERATIONS, one count shared between every loop of a shader), silently: the
// directions after that are never traced, and the point comes out too open. A direction's
// traversal runs up to a few hundred iterations (its cells, the words it reads, its world voxels),
// so the host sets SPLIT (occlusion.rs, direction_split) to keep a part at most
// MAX_PART_DIRECTIONS; at 12 directions a pixel, and up to 32 (128 at a coarse texel), it is 1.
override SPLIT: u32 = 1u;
// Whether the pass counts its work into `counters` (counters.rs; its slots, COUNTER_*, are shared
// with the host); a pipeline without it holds none of the counting.
override COUNTERS: bool = false;
// This invocation's voxel words read, screen and world, and the near field's G-buffer texels read
// and directions blocked, for the counters.
var<private> screen_words: u32;
var<private> world_words: u32;
var<private> near_texels: u32;
var<private> near_blocked: u32;

// Occlusion at pixel `px` of the G-buffer, 0 on background, summed over part `part` of its
// sequence of `samples` directions rotated by `jitter` (pixel_jitter): the per-pixel estimator
// that vsao-full, every level of the multiresolution pipeline and the top-up run. The point's
// visibility is 1 − (the sum over its parts) / samples.
fn occlusion_at(px: vec2u, jitter: vec2f, samples: u32, part_index: u32) -> f32 {
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    let part = part_of(samples, part_index);
    if depth <= 0.0 || part.count == 0u {
        return 0.0;
    }
    let p = position_vs_from_px(frame, vec2f(px) + 0.5, depth);
    let n = normalize(textureLoad(normal_vs_tex, px, 0).xyz);
    let basis = tangent_frame(n);
    var occlusion = 0.0;
    if TRAVERSAL == TRAVERSAL_EXACT {
        // All directions in one loop: when one ends, the next begins in the same iteration. Those
        // the world grid continues are marked, and traversed there after the loop (world_hits):
        // lavapipe runs every branch of a loop's body in every iteration, so that the DDA's code
        // in this loop would cost its whole body in each cell step of every direction.
        var i = 0u;
        // The triangle's own plane bounds the surface's solid: directions below it enter the
        // surface (trace_begin_above), and only voxels above it by more than the margin occlude.
        // The shading normal, tilted against it, orients the cosine lobe alone.
        let ng = normalize(textureLoad(geometric_normal_vs_tex, px, 0).xyz);
        let origin = trace_origin(p, ng);
        let plane = tangent_plane(p, ng);
        if NEAR_FIELD {
            near_field(origin, basis, ng, jitter, part);
        }
        var dirs = directions_begin(part, jitter);
        var dir = basis * directions_next(&dirs, 0u);
        var t = trace_begin_above(origin, dir, ng, 0u, &occlusion);
        var handoff = false;
        // For the counters: cells and world voxels visited, directions cut short and handed off.
        var tally = vec4u(0u);
        loop {
            let r = trace_step(&t, origin, plane);
            if r.z >= 0 {
                occlusion += occlusion_of(p, n, vec2u(r.xy), u32(r.z));
            }
            if t.done {
                if t.handoff {
                    handoff_bits[i / 32u] |= 1u << (i % 32u);
                    handoff = true;
                }
                if COUNTERS {
                    let cut = t.cells >= MAX_TRAVERSAL_CELLS;
                    tally += vec4u(t.cells, 0u, u32(cut), 0u);
                    cut_bits[i / 32u] |= u32(cut) << (i % 32u);
                }
                i++;
                if i >= part.count {
                    break;
                }
                dir = basis * directions_next(&dirs, i);
                t = trace_begin_above(origin, dir, ng, i, &occlusion);
            }
        }
        if handoff {
            let world = world_hits(origin, basis, jitter, part);
            occlusion += f32(world.x);
            tally += vec4u(0u, world.yzw);
        }
        if COUNTERS {
            count_point(part, tally);
        }
    } else {
        for (var i = part.first; i < part.first + part.count; i++) {
            let hit = trace_steps(p, n, basis * cosine_direction(i, samples, jitter));
            if hit.bin >= 0 {
                occlusion += occlusion_of(p, n, hit.px, u32(hit.bin));
            }
        }
    }
    return occlusion;
}

// Each invocation's part of its point's occlusion, for the sums over a point's SPLIT parts (its
// invocations lie side by side in one workgroup).
var<workgroup> parts: array<f32, LIST_WORKGROUP>;

// The visibility of the point whose part `part_index` this invocation traced, `occlusion` its
// part, for the invocation of part 0 (the others' result is not used). Every invocation of the
// workgroup calls it, in uniform control flow.
fn point_visibility(occlusion: f32, samples: u32, lane: u32, part_index: u32) -> f32 {
    if SPLIT == 1u {
        return 1.0 - occlusion / f32(samples);
    }
    parts[lane] = occlusion;
    workgroupBarrier();
    var sum = 0.0;
    if part_index == 0u {
        for (var k = 0u; k < SPLIT; k++) {
            sum += parts[lane + k];
        }
    }
    return 1.0 - sum / f32(samples);
}

// One invocation per pixel and part: the dispatch is SPLIT times the image's width, a pixel's
// parts side by side along x (SPLIT divides WORKGROUP, so they share a workgroup).
@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn occlusion_full(@builtin(global_invocation_id) id: vec3u, @builtin(local_invocation_index) lane: u32) {
    let px = vec2u(id.x / SPLIT, id.y);
    let part = id.x % SPLIT;
    let shaded = all(px < frame.size_px) && is_active(frame, px);
    var occlusion = 0.0;
    if shaded {
        occlusion = occlusion_at(px, pixel_jitter(px, frame.seed), frame.samples, part);
    }
    let visibility = point_visibility(occlusion, frame.samples, lane, part);
    if shaded && part == 0u {
        textureStore(visibility_out, px, vec4f(visibility));
    }
}

// Multiresolution (§7.2): AO only at the texels that refinement marked for this level, at the
// texel's representative pixel, one thread per entry of the level's list of marked texels. The
// sample pattern is indexed by texel, so that a level's texels, which upsampling blends, hold
// well-spread rotations among themselves.
@group(3) @binding(0) var<uniform> level: Level;
@group(3) @binding(1) var<storage, read_write> multires: array<vec4f>;
@group(3) @binding(2) var<storage, read_write> worklist: array<u32>;
@group(3) @binding(3) var<storage, read_write> counts: array<u32>;

// With SPLIT > 1, SPLIT invocations an entry, its parts side by side (the dispatch is SPLIT times
// as long: level.occlusion_split, the same number).
@compute @workgroup_size(LIST_WORKGROUP)
fn occlusion_level(@builtin(workgroup_id) group: vec3u, @builtin(num_workgroups) groups: vec3u,
                   @builtin(local_invocation_index) lane: u32) {
    // The list's entry: the dispatch is rows of workgroups (multires.wgsl, prepare_dispatch).
    let entry = (group.y * groups.x + group.x) * (LIST_WORKGROUP / SPLIT) + lane / SPLIT;
    let part = lane % SPLIT;
    let listed = entry < counts[level.level];
    var local = 0u;
    var occlusion = 0.0;
    if listed {
        local = worklist[level.offset + entry];
        let t = vec2u(local % level.size.x, local / level.size.x);
        occlusion = occlusion_at(representative_px(t, level.level, frame.size_px), pixel_jitter(t, frame.seed), level.samples, part);
    }
    let visibility = point_visibility(occlusion, level.samples, lane, part);
    if listed && part == 0u {
        multires[level.offset + local].z = visibility;
    }
}

// The temporal stage's top-up (temporal.wgsl, list_top_up): at each pixel it listed, whose
// history lost frames, `temporal.top_up_samples` more directions this frame (twice as many where
// it held fewer than a still image's, `top_up_few_samples`), or, where the list is longer than
// the frame's `top_up_budget` of directions covers at those counts, each pixel's share of it in
// whole frames of directions (at least one: temporal.rs, top_up_share), at a seed no frame of the sequence
// takes (TOP_UP_SEED), averaged into the stage's blend by their weight in frames. Writes the AO
// (visibility_out) and the history texel the stage wrote this frame. One invocation an entry
// (the pipeline's SPLIT is 1: the top-up's directions are at most MAX_PART_DIRECTIONS); the
// dispatch is rows of workgroups, as the stage sized it.
struct TopUpList {
    count: u32,
    entries: array<vec2u>,
}
@group(3) @binding(6) var<storage, read> top_up: TopUpList;
// The stage's blend, and the history texture it wrote.
@group(3) @binding(7) var blend_tex: texture_2d<f32>;
@group(3) @binding(8) var history_out: texture_storage_2d<rg32uint, write>;
@group(3) @binding(9) var<uniform> temporal: Temporal;

@compute @workgroup_size(LIST_WORKGROUP)
fn occlusion_top_up(@builtin(workgroup_id) group: vec3u, @builtin(num_workgroups) groups: vec3u,
                    @builtin(local_invocation_index) lane: u32) {
    let entry = (group.y * groups.x + group.x) * LIST_WORKGROUP + lane;
    if entry >= min(top_up.count, arrayLength(&top_up.entries)) {
        return;
    }
    let e = top_up.entries[entry];
    let px = vec2u(e.x & 0xffffu, e.x >> 16u);
    let held = bitcast<f32>(e.y);
    let frames = abs(held);
    let listed = min(top_up.count, arrayLength(&top_up.entries));
    let share = temporal.top_up_budget / max(listed, 1u) / frame.samples * frame.samples;
    let most = min(max(share, frame.samples), temporal.top_up_samples);
    let samples = select(most, min(2u * most, temporal.top_up_few_samples), held < 0.0);
    let fresh = 1.0 - occlusion_at(px, pixel_jitter(px, frame.seed + TOP_UP_SEED), samples, 0u) / f32(samples);
    // The frame's directions weigh one frame (no top-up follows a reset, whose frame weighs more).
    let w = f32(samples) / f32(frame.samples);
    let ao = (frames * textureLoad(blend_tex, px, 0).r + w * fresh) / (frames + w);
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    let code = encode_normal(normalize(textureLoad(normal_vs_tex, px, 0).xyz));
    // Its frames count the top-up's too, past the history's: all are this frame's, none stale.
    // The next frame keeps a moved pixel to the history's as it blends.
    textureStore(history_out, px, vec4u(pack_history(ao, frames + w, depth, code, temporal.far), 0u, 0u));
    textureStore(visibility_out, px, vec4f(ao));
}

// Test entry (Renderer::trace_segments): one traversal per query, for checking against the CPU
// model. A query is three vec4f: the point p, its normal n and the direction (view space).
// Its result is [hit pixel x, y, bin, cells visited] with bin = -1 (as u32) on a miss and
// WORLD_HIT for a world voxel, whose index is then in x.
@group(3) @binding(4) var<storage, read> queries: array<vec4f>;
@group(3) @binding(5) var<storage, read_write> results: array<vec4u>;

@compute @workgroup_size(LIST_WORKGROUP)
fn trace_queries(@builtin(global_invocation_id) id: vec3u) {
    if id.x >= arrayLength(&results) {
        return;
    }
    let p = queries[3u * id.x].xyz;
    let n = queries[3u * id.x + 1u].xyz;
    let dir = queries[3u * id.x + 2u].xyz;
    var hit: Hit;
    if TRAVERSAL == TRAVERSAL_EXACT {
        hit = trace_exact(p, n, dir);
    } else {
        hit = trace_steps(p, n, dir);
    }
    results[id.x] = vec4u(hit.px, u32(hit.bin), hit.cells);
}
