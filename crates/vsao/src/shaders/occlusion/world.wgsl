// The occlusion pass's continuation of a direction in the world grid (world_grid.rs): a 3D DDA
// (Amanatides & Woo 1987) over the part of the segment the screen's voxels do not hold.

// Only world voxels whose boxes lie wholly above the shaded triangle's plane, and this much more
// (voxels), occlude: nearer than that, the voxel may hold the point's own surface, which curves
// away from its triangle's plane (docs/world-grid.md, "Self-occlusion").
const WORLD_SELF_MARGIN: f32 = 0.5;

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

// Whether cell `c` of a coarse level is set: `level` holds the level's cells a side and the
// word where its bits start (frame.world_blocks, frame.world_regions).
fn cell_occupied(level: vec4u, c: vec3u) -> bool {
    if COUNTERS {
        world_words += 1u;
    }
    let i = c.x + level.x * (c.y + level.y * c.z);
    return ((world_grid[level.w + i / 32u] >> (i % 32u)) & 1u) != 0u;
}

// Crosses an empty cube of voxels, `side` a side from `lo` (a block or a region), in one step:
// to the voxel beyond the face where the segment leaves it (the first boundary of the cube it
// meets), or ends the traversal when that lies past the segment's end or outside the grid.
fn world_skip(t: ptr<function, WorldTrace>, o: Origin, lo: vec3i, side: i32) {
    let hi = lo + side;
    let dg = (*t).dg;
    let face = vec3f(select(lo, hi, dg > vec3f(0.0)));
    let te = select(vec3f(3e38), (face - o.grid_p) * (*t).inv, dg != vec3f(0.0));
    let exit = min(min(te.x, te.y), te.z);
    if exit >= (*t).t_end {
        (*t).done = true;
        return;
    }
    let axis = first_axis(te);
    // On the other axes the exit point lies within the cube's range; on the exit axis, one past it.
    var v = clamp(vec3i(floor(o.grid_p + dg * exit)), lo, hi - 1);
    v[axis] = select(lo[axis] - 1, hi[axis], dg[axis] > 0.0);
    if any(v < vec3i(0)) || any(v >= vec3i(frame.world_dims.xyz)) {
        (*t).done = true;
        return;
    }
    world_enter(t, o, v);
}

// Visits one world voxel, or crosses its block (or its region) when that is empty: a hit when it is set, lies
// above the tangent plane (by WORLD_SELF_MARGIN beyond the half-extent of its box along the
// normal) and its centre lies within R along the direction; else steps to the next voxel the
// segment crosses, or ends the traversal at the segment's end. A surface is anywhere in the voxels it sets: taking it at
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
    if !cell_occupied(frame.world_blocks, block) {
        // The region is read only past an empty block, where it may let the DDA skip more.
        let region = block / WORLD_BLOCK;
        if cell_occupied(frame.world_regions, region) {
            world_skip(t, o, vec3i(block * WORLD_BLOCK), i32(WORLD_BLOCK));
        } else {
            world_skip(t, o, vec3i(region * WORLD_BLOCK * WORLD_BLOCK), i32(WORLD_BLOCK * WORLD_BLOCK));
        }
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

// The directions of the invocation's part that the world grid continues (bit k of word k / 32 for
// the part's direction k), and, for the counters, those cut short on the screen. Private variables
// start at zero in each invocation, and each invocation shades one part of one point.
var<private> handoff_bits: array<u32, HANDOFF_WORDS>;
var<private> cut_bits: array<u32, HANDOFF_WORDS>;

// The world grid's part of the marked directions (handoff_bits), in the same sequence as the
// screen's loop draws them, one DDA after the other in one loop: how many a world voxel blocked,
// and for the counters the world voxels visited, the directions cut short there (not already cut
// on the screen) and those handed off.
fn world_hits(o: Origin, basis: mat3x3f, jitter: vec2f, part: Part) -> vec4u {
    var dirs = directions_begin(part, jitter);
    var i = 0u;
    var w: WorldTrace;
    w.done = true;
    var out = vec4u(0u);
    loop {
        if w.done {
            if i >= part.count {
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
