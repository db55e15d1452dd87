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
//   that is not the surface's own solid. The grid's resolution is the only approximation.
// - TRAVERSAL_STEPS (the paper, §6): `steps` points at radii R·s/steps; each point's pixel and
//   view depth name one voxel, and the nearest occupied one is the occluder. What lies between
//   the points is missed.
// The blocked direction's contribution is set by the estimator.
// - The world grid (world_grid.rs): with the exact traversal, a direction that leaves the screen's
//   voxels before R without a hit continues in the world grid from where it left them, by a 3D
//   DDA (Amanatides & Woo 1987), to R. A world voxel blocks it whole.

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
// Whether the pass counts its work into `counters` (counters.rs; its slots, COUNTER_*, are shared
// with the host); a pipeline without it holds none of the counting.
override COUNTERS: bool = false;
// This invocation's voxel words read, screen and world, and the near field's G-buffer texels read
// and directions blocked, for the counters.
var<private> screen_words: u32;
var<private> world_words: u32;
var<private> near_texels: u32;
var<private> near_blocked: u32;
// MAX_TRAVERSAL_CELLS (shared with the host, shader/shared.rs): most cells one traversal visits.
// Cells are found by flooring the segment's position pushed this far (pixels) along its
// direction, so that a position on a cell boundary lies in the cell being entered. Segments
// passing within this distance of a pixel corner are the traversal's only ties.
const BOUNDARY_NUDGE_PX: f32 = 1e-3;

fn voxel_occupied(px: vec2u, bin: u32) -> bool {
    return ((voxel_word(px, bin / 32u) >> (bin % 32u)) & 1u) != 0u;
}

// The bits of word `w` that are bins in [b0, b1].
fn range_mask(w: u32, b0: u32, b1: u32) -> u32 {
    let lo = w * 32u;
    var m = 0xffffffffu;
    if b0 > lo {
        m = m << (b0 - lo);
    }
    if b1 < lo + 31u {
        m = m & (0xffffffffu >> (lo + 31u - b1));
    }
    return m;
}

// Word offset of pyramid level l ≥ 1 in its buffer, by selects: an index into the uniform array
// that differs between invocations is a per-invocation memory read on lavapipe.
fn pyramid_offset(l: u32) -> u32 {
    let o = frame.pyramid_offsets;
    var r = o[0].x;
    r = select(r, o[0].y, l == 2u);
    r = select(r, o[0].z, l == 3u);
    r = select(r, o[0].w, l == 4u);
    r = select(r, o[1].x, l == 5u);
    r = select(r, o[1].y, l == 6u);
    r = select(r, o[1].z, l == 7u);
    return select(r, o[1].w, l == 8u);
}

// The first occupied bin of column `c` (level `l`; level 0 is the grid itself) in [b0, b1],
// nearest first when `ascending`, else farthest first; -1 if none. In the tiled layout word w of a
// column lies w planes after its word 0, so the column's address is found once. The loop breaks
// rather than returns from its body, and tests its end at the bottom (most ranges are one word),
// which lavapipe runs faster (docs/performance.md, "What was removed").
fn first_occupied(l: u32, c: vec2u, b0: u32, b1: u32, ascending: bool) -> i32 {
    let w0 = b0 / 32u;
    let w1 = b1 / 32u;
    let size = pyramid_size(frame, l);
    let base = tiled_index(size, c, 0u);
    let plane = tiled_index(size, vec2u(0u), 1u);
    let offset = select(pyramid_offset(l), 0u, l == 0u);
    var found = -1;
    var k = 0u;
    loop {
        let w = select(w1 - k, w0 + k, ascending);
        var word: u32;
        if COUNTERS {
            screen_words += 1u;
        }
        if PYRAMID_IN_GRID || l > 0u {
            // With the pyramid in the grid's buffer, every level, the grid included (at offset
            // 0), is read through one binding.
            word = pyramid_word(offset + base + w * plane);
        } else if SLABS == 1u {
            word = slab0[base + w * plane];
        } else {
            word = voxel_word(c, w);
        }
        let bits = word & range_mask(w, b0, b1);
        if bits != 0u {
            found = i32(w * 32u + select(firstLeadingBit(bits), firstTrailingBit(bits), ascending));
            break;
        }
        k++;
        if k > w1 - w0 {
            break;
        }
    }
    return found;
}

// The tangent plane through a shaded point `p` with normal `n`, as the shaded point's traversals
// use it: (A, B, C, h) with g(c) = A·c.x + B·c.y + C = n·r(c) for the centre ray r(c) of column c
// at depth 1, and h = n·p. Set up once per pixel, so that each cell costs a multiply-add.
fn tangent_plane(p: vec3f, n: vec3f) -> vec4f {
    let size = vec2f(frame.size_px);
    let t = frame.tan_half_fov;
    // r(c) = ((2(c.x + ½)/W − 1)·t.x, (1 − 2(c.y + ½)/H)·t.y, −1), as position_vs_from_px.
    let a = 2.0 * n.x * t.x / size.x;
    let b = -2.0 * n.y * t.y / size.y;
    let c = n.x * t.x * (1.0 / size.x - 1.0) + n.y * t.y * (1.0 - 1.0 / size.y) - n.z;
    return vec4f(a, b, c, dot(p, n));
}

// The bins of column `c` that may occlude the shaded point whose tangent plane is `plane`, as
// [lo, hi] (empty when lo > hi): those whose centres lie above the plane by more than
// SELF_MARGIN_BINS (shared with the host, shader/shared.rs, which gives its measure), in depth
// along the column's centre ray. Voxel centres on that ray are r·z, so (r·z − p)·n = g·z − h > 0
// is linear in z: one interval of bins. This is the rule that keeps the surface's own solid from
// occluding it (docs/estimator.md).
fn bins_above_plane(c: vec2f, plane: vec4f) -> vec2i {
    let g = plane.x * c.x + plane.y * c.y + plane.z;
    let h = plane.w;
    let all = vec2i(0, i32(frame.bins) - 1);
    if g == 0.0 {
        return select(vec2i(1, 0), all, h < 0.0);
    }
    // Bin k's centre is at depth bin_near + (k + 0.5)·Δ; the plane meets the ray at depth h/g.
    let x = (h / g - frame.bin_near) / bin_size(frame) - 0.5;
    let xc = clamp(x, -2.0, f32(frame.bins) + 1.0);
    if g < 0.0 {
        return vec2i(0, i32(ceil(xc - SELF_MARGIN_BINS)) - 1);   // in front of the plane: k < x − margin
    }
    return vec2i(i32(floor(xc + SELF_MARGIN_BINS)) + 1, i32(frame.bins) - 1);   // behind it: k > x + margin
}

// WORLD_HIT (shared with the host, shader/shared.rs): trace_step's z for a direction that a world
// voxel blocked; a screen voxel's is its bin, ≥ 0, and nothing's is -1.
// Only world voxels whose boxes lie wholly above the shaded triangle's plane, and this much more
// (voxels), occlude: nearer than that, the voxel may hold the point's own surface, which curves
// away from its triangle's plane (docs/world-grid.md, "Self-occlusion").
const WORLD_SELF_MARGIN: f32 = 0.5;

// A voxel a traversal stopped at: its pixel and bin; bin < 0 when the segment met nothing
// (WORLD_HIT: a world voxel, whose index is in px.x).
struct Hit {
    px: vec2u,
    bin: i32,
    // Cells visited, for the test entry's statistics.
    cells: u32,
}

// Exact traversal of the segment from `p` (on the surface) to `p + dir·R` through the voxel
// grid, coarse to fine over the column pyramid as a Hi-Z trace does.
//
// In screen space the segment is a line from s0 to s0 + d; at screen parameter σ its view depth
// is 1 / mix(1/z0, 1/z1, σ) (perspective-correct interpolation), monotonic in σ. In each cell the
// segment crosses, the bins between its entry and exit depths are tested against the cell's
// column: an empty range skips the cell and steps one level coarser; a set bit at level l > 0
// steps one level finer without moving; at level 0 it is a hit, after removing the bins of the
// surface's own solid. The segment is cut where it leaves the screen (nothing is known there) and
// at the bin range's near end (nothing is voxelized in front of it).
//
// The traversal is a state and a step, so that a pixel's directions run in one loop that starts
// the next direction as soon as one ends (visibility_at): neighbouring invocations, which run in
// lockstep, then wait on the longest sum of their directions' cells, not on the longest cell
// count of each direction in turn (Aila & Laine 2009, "while-while" traversal).
//
// The state holds only what differs between directions (the origin's screen point and inverse
// depth are the pixel's, in Origin), and nothing that follows from the rest. A direction that
// leaves the screen's voxels without a hit is marked `handoff`; its part in the world grid is a
// WorldTrace, run after the pixel's screen traversals (visibility_at).
struct Trace {
    // How far along the direction the screen's voxels reach (known_length), scene units.
    known: f32,
    // The screen's part ended without a hit short of R with a world grid to continue in.
    handoff: bool,
    d: vec2f,
    // σ per pixel along each axis (0 on an axis the segment does not move along).
    inv_d: vec2f,
    // 1/z1 − 1/z0: negative when the segment goes away from the camera.
    dk: f32,
    sigma: f32,
    z_sigma: f32,
    level: u32,
    cells: u32,
    done: bool,
}

// A direction's part in the world grid, [known, R]: the DDA's voxel; the parameters (scene units
// along the direction) where it crosses the next boundary on each axis; the direction in grid
// units, its reciprocal (1e30 on an axis it does not move along) and its squared length's
// reciprocal; the segment's end; and the voxels and blocks visited.
struct WorldTrace {
    voxel: vec3i,
    t_max: vec3f,
    dg: vec3f,
    inv: vec3f,
    inv_len2: f32,
    t_end: f32,
    steps: u32,
    done: bool,
}

// What the traversals of one shaded point share, found once per pixel: its position, screen
// point and inverse depth; in world-grid coordinates, its position and tangent plane (unit
// normal, and the normal's dot product with the position).
struct Origin {
    p: vec3f,
    s0: vec2f,
    k0: f32,
    grid_p: vec3f,
    grid_n: vec3f,
    grid_h: f32,
}

fn trace_origin(p: vec3f, n: vec3f) -> Origin {
    let m = frame.grid_from_view;
    let gp = (m * vec4f(p, 1.0)).xyz;
    let gn = normalize((m * vec4f(n, 0.0)).xyz);
    return Origin(p, px_from_position_vs(frame, p).xy, 1.0 / -p.z, gp, gn, dot(gn, gp));
}

// How far from p along `dir` the screen's voxels hold the scene, at most R: to where the ray
// leaves the guard-banded frustum (its side planes ±x = tan·depth, ±y likewise) or the bins'
// depths. That region is convex and holds p, so the segment is inside it up to this length and
// outside after.
fn known_length(p: vec3f, dir: vec3f) -> f32 {
    var t = frame.radius;
    let depth_rate = -dir.z;
    if depth_rate < 0.0 {
        t = min(t, (frame.bin_near + p.z) / depth_rate);
    } else if depth_rate > 0.0 {
        t = min(t, (frame.bin_far + p.z) / depth_rate);
    }
    // Inside where ±x + tan·z ≤ 0 (z = −depth): each plane's value at p and its rate along dir.
    let tf = vec4f(frame.tan_half_fov.xx, frame.tan_half_fov.yy);
    let f0 = vec4f(p.x, -p.x, p.y, -p.y) + tf * p.z;
    let rate = vec4f(dir.x, -dir.x, dir.y, -dir.y) + tf * dir.z;
    let exits = select(vec4f(frame.radius), -f0 / rate, rate > vec4f(0.0));
    t = min(t, min(min(exits.x, exits.y), min(exits.z, exits.w)));
    return max(t, 0.0);
}

// Bit index of world voxel c (world_grid.rs, WorldGridLayout::index).
fn world_index(c: vec3i) -> u32 {
    let d = frame.world_dims.xyz;
    return u32(c.x) + d.x * (u32(c.y) + d.y * u32(c.z));
}

fn world_occupied(c: vec3i) -> bool {
    if COUNTERS {
        world_words += 1u;
    }
    let i = world_index(c);
    return ((world_grid[i / 32u] >> (i % 32u)) & 1u) != 0u;
}

// The axis of `t`'s smallest component (ties: x, then y): the boundary a DDA meets first.
fn first_axis(t: vec3f) -> u32 {
    return select(select(2u, 1u, t.y <= t.z), 0u, t.x <= t.y && t.x <= t.z);
}

// The world grid's coordinates of one scene unit along `dir`.
fn grid_direction(dir: vec3f) -> vec3f {
    return (frame.grid_from_view * vec4f(dir, 0.0)).xyz;
}

// The DDA over the part of the segment the screen's voxels do not hold, [known, R], clipped to
// the grid's box; done at once when there is none or the world grid is off.
fn world_begin(o: Origin, dir: vec3f, known: f32) -> WorldTrace {
    var w: WorldTrace;
    w.done = true;
    if frame.world_dims.w == 0u || known >= frame.radius {
        return w;
    }
    let dg = grid_direction(dir);
    let moving = dg != vec3f(0.0);
    let inv = select(vec3f(1e30), 1.0 / dg, moving);
    let ta = -o.grid_p * inv;
    let tb = (vec3f(frame.world_dims.xyz) - o.grid_p) * inv;
    let lo = min(ta, tb);
    let hi = max(ta, tb);
    let t0 = max(known, max(max(lo.x, lo.y), lo.z));
    let t1 = min(frame.radius, min(min(hi.x, hi.y), hi.z));
    if t0 >= t1 {
        return w;
    }
    let start = o.grid_p + dg * t0;
    let dims = vec3i(frame.world_dims.xyz);
    w.dg = dg;
    w.inv = inv;
    w.inv_len2 = 1.0 / dot(dg, dg);
    w.t_end = t1;
    w.steps = 0u;
    w.done = false;
    world_enter(&w, o, clamp(vec3i(floor(start + sign(dg) * 1e-4)), vec3i(0), dims - 1));
    return w;
}

// Puts the DDA at voxel `v`, which the segment passes through: the parameters of the voxel's far
// faces on each axis the segment moves along.
fn world_enter(t: ptr<function, WorldTrace>, o: Origin, v: vec3i) {
    let exit_face = vec3f(v) + select(vec3f(0.0), vec3f(1.0), (*t).dg > vec3f(0.0));
    (*t).t_max = select(vec3f(3e38), (exit_face - o.grid_p) * (*t).inv, (*t).dg != vec3f(0.0));
    (*t).voxel = v;
}

fn block_occupied(b: vec3u) -> bool {
    if COUNTERS {
        world_words += 1u;
    }
    let d = frame.world_blocks.xyz;
    let i = b.x + d.x * (b.y + d.y * b.z);
    return ((world_grid[frame.world_blocks.w + i / 32u] >> (i % 32u)) & 1u) != 0u;
}

// Crosses the empty block that holds the DDA's voxel in one step: to the voxel beyond the face
// where the segment leaves the block (the first boundary of the block's box it meets), or ends the
// traversal when that lies past the segment's end or outside the grid.
fn world_skip_block(t: ptr<function, WorldTrace>, o: Origin, block: vec3u) {
    let lo = vec3i(block * WORLD_BLOCK);
    let hi = lo + i32(WORLD_BLOCK);
    let dg = (*t).dg;
    let face = vec3f(select(lo, hi, dg > vec3f(0.0)));
    let te = select(vec3f(3e38), (face - o.grid_p) * (*t).inv, dg != vec3f(0.0));
    let exit = min(min(te.x, te.y), te.z);
    if exit >= (*t).t_end {
        (*t).done = true;
        return;
    }
    let axis = first_axis(te);
    // On the other axes the exit point lies within the block's range; on the exit axis, one past it.
    var v = clamp(vec3i(floor(o.grid_p + dg * exit)), lo, hi - 1);
    v[axis] = select(lo[axis] - 1, hi[axis], dg[axis] > 0.0);
    if any(v < vec3i(0)) || any(v >= vec3i(frame.world_dims.xyz)) {
        (*t).done = true;
        return;
    }
    world_enter(t, o, v);
}

// Visits one world voxel, or crosses its block when the block is empty: a hit when it is set, lies
// above the tangent plane (by WORLD_SELF_MARGIN beyond the half-extent of its box along the
// normal) and its centre lies within R along the direction; else steps to the next voxel the
// segment crosses, or ends the traversal at the segment's end. A surface is anywhere in the voxels it touches: taking it at
// their centres, as the screen's voxels are taken at theirs, leaves the radius unbiased, where
// taking it at the voxels' near faces would lengthen it by up to a voxel (docs/world-grid.md).
fn world_step(t: ptr<function, WorldTrace>, o: Origin) -> vec3i {
    let c = (*t).voxel;
    (*t).steps += 1u;
    if (*t).steps > MAX_WORLD_STEPS {
        (*t).done = true;
        return vec3i(0, 0, -1);
    }
    let block = vec3u(c) / WORLD_BLOCK;
    if !block_occupied(block) {
        world_skip_block(t, o, block);
        return vec3i(0, 0, -1);
    }
    let n = o.grid_n;
    let centre = vec3f(c) + 0.5;
    let above = dot(n, centre) - o.grid_h - 0.5 * (abs(n.x) + abs(n.y) + abs(n.z));
    let along = dot(centre - o.grid_p, (*t).dg) * (*t).inv_len2;
    if above > WORLD_SELF_MARGIN && along <= frame.radius && world_occupied(c) {
        (*t).done = true;
        return vec3i(i32(world_index(c)), 0, WORLD_HIT);
    }
    let tm = (*t).t_max;
    let next = min(min(tm.x, tm.y), tm.z);
    if next >= (*t).t_end {
        (*t).done = true;
        return vec3i(0, 0, -1);
    }
    let axis = first_axis(tm);
    let step = vec3i(sign((*t).dg));
    var v = (*t).voxel;
    var m = tm;
    v[axis] += step[axis];
    m[axis] += abs((*t).inv[axis]);
    if any(v < vec3i(0)) || any(v >= vec3i(frame.world_dims.xyz)) {
        (*t).done = true;
        return vec3i(0, 0, -1);
    }
    (*t).voxel = v;
    (*t).t_max = m;
    return vec3i(0, 0, -1);
}

fn trace_begin(o: Origin, dir: vec3f) -> Trace {
    var t: Trace;
    let p = o.p;
    var q = p + dir * frame.radius;
    let z0 = -p.z;
    var z1 = -q.z;
    t.done = false;
    if z1 < frame.bin_near {
        if z0 <= frame.bin_near {
            t.done = true;
            z1 = z0;
        } else {
            q = p + dir * (frame.radius * (z0 - frame.bin_near) / (z0 - z1));
            z1 = frame.bin_near;
        }
    }
    t.known = known_length(p, dir);
    t.handoff = false;
    t.d = px_from_position_vs(frame, q).xy - o.s0;
    t.inv_d = select(vec2f(0.0), 1.0 / t.d, t.d != vec2f(0.0));
    t.dk = 1.0 / z1 - o.k0;
    t.sigma = 0.0;
    t.z_sigma = z0;
    t.level = 0u;
    t.cells = 0u;
    return t;
}

// As trace_begin for direction `i` of the pixel's sequence, but one already known blocked counts
// so and its trace is over before it starts: a direction below the facet `ng` (the triangle's
// plane), which enters the surface, and one the near field found blocked.
fn trace_begin_above(o: Origin, dir: vec3f, ng: vec3f, i: u32, occlusion: ptr<function, f32>) -> Trace {
    var t = trace_begin(o, dir);
    let near = NEAR_FIELD && (near_bits[i / 32u] & (1u << (i % 32u))) != 0u;
    if dot(dir, ng) < 0.0 || near {
        t.done = true;
        // Known to R: trace_step then leaves nothing for the world grid to continue.
        t.known = frame.radius;
        *occlusion += 1.0;
    }
    return t;
}

// Visits one cell. Returns the voxel (x, y, bin) hit, with bin = -1 if none; sets `done` when the
// screen's part is over (a hit, or the segment's end, the screen's edge or MAX_TRAVERSAL_CELLS),
// and `handoff` when it ended without a hit where a world grid holds the rest of the segment.
fn trace_step(t: ptr<function, Trace>, o: Origin, plane: vec4f) -> vec3i {
    let none = vec3i(0, 0, -1);
    let pos = o.s0 + (*t).d * (*t).sigma + sign((*t).d) * BOUNDARY_NUDGE_PX;
    if (*t).done || (*t).sigma >= 1.0 || (*t).cells >= MAX_TRAVERSAL_CELLS
        || any(pos < vec2f(0.0)) || any(pos >= vec2f(frame.size_px)) {
        (*t).done = true;
        (*t).handoff = frame.world_dims.w != 0u && (*t).known < frame.radius;
        return none;
    }
    (*t).cells += 1u;
    let level = (*t).level;
    let cell_px = f32(1u << level);
    let cell = floor(pos * (1.0 / cell_px));
    // The screen parameter where the segment leaves the cell.
    let far_edge = (cell + select(vec2f(0.0), vec2f(1.0), (*t).d > vec2f(0.0))) * cell_px;
    let te = select(vec2f(2.0), (far_edge - o.s0) * (*t).inv_d, (*t).d != vec2f(0.0));
    let exit = max(min(1.0, min(te.x, te.y)), (*t).sigma);
    let z_exit = 1.0 / (o.k0 + (*t).dk * exit);
    let bins_per_depth = 1.0 / bin_size(frame);
    var b0 = i32(floor((min((*t).z_sigma, z_exit) - frame.bin_near) * bins_per_depth));
    var b1 = i32(floor((max((*t).z_sigma, z_exit) - frame.bin_near) * bins_per_depth));
    if level == 0u {
        let above = bins_above_plane(cell, plane);
        b0 = max(b0, above.x);
        b1 = min(b1, above.y);
    }
    b0 = max(b0, 0);
    b1 = min(b1, i32(frame.bins) - 1);
    var found = -1;
    if b0 <= b1 {
        found = first_occupied(level, vec2u(cell), u32(b0), u32(b1), (*t).dk < 0.0);
    }
    if found >= 0 {
        if level == 0u {
            (*t).done = true;
            return vec3i(vec2i(cell), found);
        }
        (*t).level = level - 1u;
    } else {
        (*t).sigma = exit;
        (*t).z_sigma = z_exit;
        (*t).level = min(level + 1u, frame.pyramid_levels);
    }
    return none;
}

// One whole traversal (the test entry's): the screen's part, then the world grid's. Its cells
// count the world voxels visited too.
fn trace_exact(p: vec3f, n: vec3f, dir: vec3f) -> Hit {
    let origin = trace_origin(p, n);
    let plane = tangent_plane(p, n);
    var t = trace_begin(origin, dir);
    loop {
        let r = trace_step(&t, origin, plane);
        if r.z >= 0 {
            return Hit(vec2u(u32(r.x), u32(r.y)), r.z, t.cells);
        }
        if t.done {
            break;
        }
    }
    if !t.handoff {
        return Hit(vec2u(0u), -1, t.cells);
    }
    var w = world_begin(origin, dir, t.known);
    while !w.done {
        let r = world_step(&w, origin);
        if r.z == WORLD_HIT {
            return Hit(vec2u(u32(r.x), u32(r.y)), r.z, t.cells + w.steps);
        }
    }
    return Hit(vec2u(0u), -1, t.cells + w.steps);
}

// The paper's point stepping (§6): the nearest occupied voxel among the `steps` step points.
fn trace_steps(p: vec3f, n: vec3f, dir: vec3f) -> Hit {
    var miss: Hit;
    miss.bin = -1;
    for (var s = 1u; s <= frame.steps; s++) {
        let q = p + dir * (frame.radius * f32(s) / f32(frame.steps));
        let q_px = px_from_position_vs(frame, q);
        if q_px.z <= 0.0 || any(q_px.xy < vec2f(0.0)) || any(q_px.xy >= vec2f(frame.size_px)) {
            continue;   // off screen: nothing is known there, so nothing occludes
        }
        let bin = bin_of_depth(frame, q_px.z);
        if bin < 0 {
            continue;
        }
        let vpx = vec2u(q_px.xy);
        if !voxel_occupied(vpx, u32(bin)) {
            continue;
        }
        // Occupancy is known at voxel centres only. A centre at or below the tangent plane
        // is the surface's own solid, not an occluder of the upper hemisphere.
        let centre = position_vs_from_px(frame, vec2f(vpx) + 0.5, frame.bin_near + (f32(bin) + 0.5) * bin_size(frame));
        if dot(centre - p, n) <= 0.0 {
            continue;
        }
        return Hit(vpx, bin, s);   // the nearest occupied voxel wins (§6)
    }
    return miss;
}

// The area form (eq. 8) over one voxel's six faces, seen from p with normal n: the fraction of
// the voxel's projected solid angle that lies above the tangent plane, the AO integral's domain.
// 1 for a voxel small against its distance and wholly above the horizon; less for one that
// straddles it (the surface's own neighbourhood). The radius is not tested here: the step point
// lies within R by construction, and the voxel only witnesses that the ray entered solid before
// that point.
fn voxel_area_weight(p: vec3f, n: vec3f, px: vec2u, bin: u32) -> f32 {
    let dz = bin_size(frame);
    let d0 = frame.bin_near + f32(bin) * dz;
    let d1 = d0 + dz;
    let c = vec2f(px);
    // Corners: front (d0) then back (d1), each (x0,y0), (x1,y0), (x1,y1), (x0,y1).
    var k: array<vec3f, 8>;
    let q = array<vec2f, 4>(c, c + vec2f(1.0, 0.0), c + vec2f(1.0, 1.0), c + vec2f(0.0, 1.0));
    for (var i = 0u; i < 4u; i++) {
        k[i] = position_vs_from_px(frame, q[i], d0);
        k[i + 4u] = position_vs_from_px(frame, q[i], d1);
    }
    // Faces as corner indices wound outward: front, back, left, right, top, bottom.
    let faces = array<vec4u, 6>(vec4u(0u, 3u, 2u, 1u), vec4u(4u, 5u, 6u, 7u), vec4u(0u, 4u, 7u, 3u),
                                vec4u(1u, 2u, 6u, 5u), vec4u(0u, 1u, 5u, 4u), vec4u(3u, 7u, 6u, 2u));
    var inside = 0.0;
    var total = 0.0;
    for (var f = 0u; f < 6u; f++) {
        let idx = faces[f];
        let a = k[idx.x];
        let b = k[idx.y];
        let cc = k[idx.z];
        let d = k[idx.w];
        let n2 = cross(cc - a, d - b);        // |n2| = 2 · area, outward
        let centre = 0.25 * (a + b + cc + d);
        let to_face = centre - p;
        let r2 = max(dot(to_face, to_face), 1e-20);
        let psi = to_face * inverseSqrt(r2);
        // (N_y · −ψ) dA: the face's area projected towards p; only faces turned to p count.
        let facing = 0.5 * dot(n2, -psi);
        if facing <= 0.0 {
            continue;
        }
        // (N_x · ψ) (N_y · −ψ) dA / r², eq. 8's term for this face.
        let cos_x = dot(n, psi);
        let g = abs(cos_x) * facing / r2;
        total += g;
        if cos_x > 0.0 {
            inside += g;
        }
    }
    if total <= 0.0 {
        // No face turns towards p: p lies inside the voxel, which then blocks the direction whole.
        return 1.0;
    }
    return inside / total;
}

// What a blocked direction whose first occupied voxel is (px, bin) adds to the occlusion.
fn occlusion_of(p: vec3f, n: vec3f, px: vec2u, bin: u32) -> f32 {
    if ESTIMATOR == ESTIMATOR_AREA {
        return voxel_area_weight(p, n, px, bin);
    }
    return 1.0;
}

// The near field (docs/estimator.md, "The near field"). The grid cannot tell an occluder within
// SELF_MARGIN_BINS of the shaded triangle's plane from the surface's own solid: a strap laid on a
// strap, a lens's rim, a step lower than a bin. The G-buffer holds those surfaces' depths exactly,
// so each direction is first tested against them over the first NEAR_FIELD_PX pixels of its path
// on screen, as a screen-space method tests it: the direction is blocked where it passes behind a
// neighbouring pixel's surface (its triangle's plane, by NEAR_FIELD_EPSILON_BINS to
// NEAR_FIELD_THICKNESS_BINS in depth) that stands above the shaded triangle's plane. Beyond that,
// and for everything thicker, the voxels answer. The host sets NEAR_FIELD (occlusion.rs,
// Variant::constants) for the exact traversal only.
override NEAR_FIELD: bool = true;
const NEAR_FIELD_PX: u32 = 2u;
// How far behind a neighbour's surface (in depth) a direction counts as inside it: half a bin,
// within the margin where the voxels cannot answer. Farther behind, it may pass behind a thin part
// rather than through it, and the voxels decide; the thicker the assumed solid, the more such
// directions are blocked by mistake (docs/estimator.md, "The near field", measured 0.25 to 1 bin).
const NEAR_FIELD_THICKNESS_BINS: f32 = 0.5;
// Passing this close behind a neighbour's plane is the neighbour's own depth's rounding.
const NEAR_FIELD_EPSILON_BINS: f32 = 0.02;
// The directions of the pixel being shaded that the near field found blocked (bit i of word
// i / 32 for direction i).
var<private> near_bits: array<u32, HANDOFF_WORDS>;

fn near_field_blocked(o: Origin, dir: vec3f, ng: vec3f) -> bool {
    // The segment as the traversal takes it: screen point o.s0 + d·σ at inverse depth k0 + dk·σ.
    let t = trace_begin(o, dir);
    if t.done || all(t.d == vec2f(0.0)) {
        return false;
    }
    let bin = bin_size(frame);
    // The pixels the path enters, in turn, each tested where the path enters it: there the
    // direction is lowest over the pixel (it rises from the surface), and the neighbour's
    // surface is taken to reach its pixel's edge.
    var cell = floor(o.s0);
    let toward = select(vec2f(0.0), vec2f(1.0), t.d > vec2f(0.0));
    let step = vec2f(sign(t.d));
    for (var k = 1u; k <= NEAR_FIELD_PX; k++) {
        let te = select(vec2f(2.0), (cell + toward - o.s0) * t.inv_d, t.d != vec2f(0.0));
        let sigma = min(te.x, te.y);
        cell += select(vec2f(0.0, step.y), vec2f(step.x, 0.0), te.x <= te.y);
        let s = o.s0 + t.d * sigma;
        if sigma > 1.0 || any(cell < vec2f(0.0)) || any(cell >= vec2f(frame.size_px)) {
            break;
        }
        let c = vec2u(cell);
        let depth = textureLoad(depth_vs_tex, c, 0).r;
        if COUNTERS {
            near_texels += 1u;
        }
        if depth <= 0.0 {
            continue;
        }
        // Only a surface above the shaded triangle's plane occludes: a neighbour below it is the
        // far side of a convex edge, which the direction leaves behind.
        let pc = position_vs_from_px(frame, vec2f(c) + 0.5, depth);
        if dot(pc - o.p, ng) <= 0.0 {
            continue;
        }
        // The neighbour's triangle's plane, where the view ray through s meets it (depth ray·z).
        let nc = normalize(textureLoad(geometric_normal_vs_tex, c, 0).xyz);
        if COUNTERS {
            near_texels += 1u;
        }
        let ray = position_vs_from_px(frame, s, 1.0);
        let rn = dot(ray, nc);
        if rn == 0.0 {
            continue;
        }
        let behind = 1.0 / (o.k0 + t.dk * sigma) - dot(pc, nc) / rn;
        if behind > NEAR_FIELD_EPSILON_BINS * bin && behind < NEAR_FIELD_THICKNESS_BINS * bin {
            return true;
        }
    }
    return false;
}

// Marks in near_bits the directions of the pixel's sequence that the near field finds blocked.
fn near_field(o: Origin, basis: mat3x3f, ng: vec3f, jitter: vec2f, samples: u32) {
    var dirs = directions_begin(samples, jitter);
    for (var i = 0u; i < samples; i++) {
        let dir = basis * directions_next(&dirs, i);
        if dot(dir, ng) >= 0.0 && near_field_blocked(o, dir, ng) {
            near_bits[i / 32u] |= 1u << (i % 32u);
            if COUNTERS {
                near_blocked += 1u;
            }
        }
    }
}

// cosine_direction's sequence for one pixel, with the azimuth's cosine and sine carried from one
// direction to the next by a fixed rotation of 2π·GOLDEN instead of evaluated anew: the traversal
// loop (visibility_at) starts a direction in any iteration where one of its neighbouring
// invocations needs one, and on lavapipe it then pays for sin and cos in every invocation
// (docs/performance.md, "What was removed"). The rotation and the evaluated angle each round by a
// few ulps a direction: the two sequences differ by under 4.7e-7 per direction, 3e-6 over 12 and
// 4e-4 over 1024 (sampling.rs, cosine_directions_rotated, checks it).
struct Directions {
    azimuth: vec2f,
    jitter_u: f32,
    n: u32,
}

// GOLDEN_ROTATION, (cos, sin)(2π·GOLDEN), is shared with the host (shader/shared.rs).

fn directions_begin(n: u32, jitter: vec2f) -> Directions {
    let phi = 2.0 * PI * jitter.y;
    return Directions(vec2f(cos(phi), sin(phi)), jitter.x, n);
}

// Direction i of the sequence in the local frame; call with i = 0, 1, 2, … in turn.
fn directions_next(d: ptr<function, Directions>, i: u32) -> vec3f {
    let a = (*d).azimuth;
    let u = fract((f32(i) + 0.5) / f32((*d).n) + (*d).jitter_u);
    let r = GOLDEN_ROTATION;
    (*d).azimuth = vec2f(a.x * r.x - a.y * r.y, a.x * r.y + a.y * r.x);
    return vec3f(sqrt(u) * a, sqrt(max(0.0, 1.0 - u)));
}

// Adds one AO sample point's work to the counters (counters.rs): its directions, the voxel words
// it read, and `tally` (cells, world voxels, directions cut short, directions handed off).
fn count_point(samples: u32, tally: vec4u) {
    atomicAdd(&counters[COUNTER_POINTS], 1u);
    atomicAdd(&counters[COUNTER_DIRECTIONS], samples);
    atomicAdd(&counters[COUNTER_SCREEN_WORDS], screen_words);
    atomicAdd(&counters[COUNTER_SCREEN_CELLS], tally.x);
    atomicAdd(&counters[COUNTER_WORLD_VOXELS], tally.y);
    atomicAdd(&counters[COUNTER_WORLD_WORDS], world_words);
    atomicAdd(&counters[COUNTER_CUT_SHORT], tally.z);
    atomicAdd(&counters[COUNTER_HANDED_OFF], tally.w);
    atomicAdd(&counters[COUNTER_NEAR_FIELD_TEXELS], near_texels);
    atomicAdd(&counters[COUNTER_NEAR_FIELD_BLOCKED], near_blocked);
    let bucket = min((screen_words + world_words) / COUNTER_BUCKET_WORDS, COUNTER_BUCKETS - 1u);
    atomicAdd(&counters[COUNTER_TOTALS + bucket], 1u);
}

// The directions of the pixel being shaded that the world grid continues (bit i of word i / 32
// for direction i), and, for the counters, those cut short on the screen. Private variables start
// at zero in each invocation, and each invocation shades one point.
var<private> handoff_bits: array<u32, HANDOFF_WORDS>;
var<private> cut_bits: array<u32, HANDOFF_WORDS>;

// The world grid's part of the marked directions (handoff_bits), in the same sequence as the
// screen's loop draws them, one DDA after the other in one loop: how many a world voxel blocked,
// and for the counters the world voxels visited, the directions cut short there (not already cut
// on the screen) and those handed off.
fn world_hits(o: Origin, basis: mat3x3f, jitter: vec2f, samples: u32) -> vec4u {
    var dirs = directions_begin(samples, jitter);
    var i = 0u;
    var w: WorldTrace;
    w.done = true;
    var out = vec4u(0u);
    loop {
        if w.done {
            if i >= samples {
                break;
            }
            let dir = basis * directions_next(&dirs, i);
            if (handoff_bits[i / 32u] & (1u << (i % 32u))) != 0u {
                w = world_begin(o, dir, known_length(o.p, dir));
                if COUNTERS && !w.done {
                    out.w += 1u;
                }
            }
            i++;
            continue;
        }
        let r = world_step(&w, o);
        if r.z == WORLD_HIT {
            out.x += 1u;
        }
        if COUNTERS && w.done {
            let screen_cut = (cut_bits[(i - 1u) / 32u] & (1u << ((i - 1u) % 32u))) != 0u;
            out.y += w.steps;
            out.z += u32(w.steps > MAX_WORLD_STEPS && !screen_cut);
        }
    }
    return out;
}

// Visibility at pixel `px` of the G-buffer, 1 on background, from `samples` directions rotated
// by the jitter of `pattern_px`: the per-pixel estimator that both vsao-full and every level of
// the multiresolution pipeline run.
fn visibility_at(px: vec2u, pattern_px: vec2u, samples: u32) -> f32 {
    let depth = textureLoad(depth_vs_tex, px, 0).r;
    if depth <= 0.0 {
        return 1.0;
    }
    let p = position_vs_from_px(frame, vec2f(px) + 0.5, depth);
    let n = normalize(textureLoad(normal_vs_tex, px, 0).xyz);
    let basis = tangent_frame(n);
    let jitter = pixel_jitter(pattern_px, frame.seed);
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
            near_field(origin, basis, ng, jitter, samples);
        }
        var dirs = directions_begin(samples, jitter);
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
                if i >= samples {
                    break;
                }
                dir = basis * directions_next(&dirs, i);
                t = trace_begin_above(origin, dir, ng, i, &occlusion);
            }
        }
        if handoff {
            let world = world_hits(origin, basis, jitter, samples);
            occlusion += f32(world.x);
            tally += vec4u(0u, world.yzw);
        }
        if COUNTERS {
            count_point(samples, tally);
        }
    } else {
        for (var i = 0u; i < samples; i++) {
            let hit = trace_steps(p, n, basis * cosine_direction(i, samples, jitter));
            if hit.bin >= 0 {
                occlusion += occlusion_of(p, n, hit.px, u32(hit.bin));
            }
        }
    }
    return 1.0 - occlusion / f32(samples);
}

@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn occlusion_full(@builtin(global_invocation_id) id: vec3u) {
    if any(id.xy >= frame.size_px) || !is_active(frame, id.xy) {
        return;
    }
    textureStore(visibility_out, id.xy, vec4f(visibility_at(id.xy, id.xy, frame.samples)));
}

// Multiresolution (§7.2): AO only at the texels that refinement marked for this level, at the
// texel's representative pixel, one thread per entry of the level's list of marked texels. The
// sample pattern is indexed by texel, so that a level's texels, which upsampling blends, hold
// well-spread rotations among themselves.
@group(3) @binding(0) var<uniform> level: Level;
@group(3) @binding(1) var<storage, read_write> multires: array<vec4f>;
@group(3) @binding(2) var<storage, read_write> worklist: array<u32>;
@group(3) @binding(3) var<storage, read_write> counts: array<u32>;

@compute @workgroup_size(LIST_WORKGROUP)
fn occlusion_level(@builtin(workgroup_id) group: vec3u, @builtin(num_workgroups) groups: vec3u,
                   @builtin(local_invocation_index) lane: u32) {
    // The list's entry: the dispatch is rows of workgroups (multires.wgsl, prepare_dispatch).
    let entry = (group.y * groups.x + group.x) * LIST_WORKGROUP + lane;
    if entry >= counts[level.level] {
        return;
    }
    let local = worklist[level.offset + entry];
    let t = vec2u(local % level.size.x, local / level.size.x);
    multires[level.offset + local].z = visibility_at(representative_px(t, level.level, frame.size_px), t, level.samples);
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
