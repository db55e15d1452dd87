// The world grid's build (world_grid.rs, which documents the layout and the test), for one
// instance of one draw: each triangle's vertices are snapped to 1/SUBVOXELS of a voxel, and every
// voxel whose inscribed octahedron the triangle meets is set with atomicOr: Schwarz & Seidel
// 2010's 6-separating surface voxelization, one voxel thick where their conservative one is up to
// √3 (world_grid.rs, triangle_sets_voxel).
//
// The voxels of the triangle's bounding box are visited column by column along the axis the
// triangle's normal is most aligned with: a column's candidates are the voxels its rectangle's
// four corners put the plane in, found in floating point and widened by a voxel on each side, so
// that they hold every voxel the exact test can pass; each candidate is then decided by the exact
// integer test, the same as the CPU model's. Along the dominant axis a column holds at most a few
// candidates, so a chunk of BUILD_CHUNK columns bounds an invocation's work whatever the
// triangle's shape.

@group(0) @binding(0) var<uniform> build: WorldBuild;
@group(0) @binding(1) var<storage, read> positions: array<u32>;
@group(0) @binding(2) var<storage, read> indices: array<u32>;
// Seven vec4f an instance (geometry.rs, INSTANCE_STRIDE): world from object's columns first.
@group(0) @binding(3) var<storage, read> instances: array<vec4f>;
@group(0) @binding(4) var<storage, read_write> grid: array<atomic<u32>>;

const S: i32 = SUBVOXELS;

fn vertex_index(i: u32) -> u32 {
    var v: u32;
    if build.index_u16 != 0u {
        v = (indices[i / 2u] >> (16u * (i % 2u))) & 0xffffu;
    } else {
        v = indices[i];
    }
    return u32(i32(v) + build.base_vertex);
}

// Vertex `v`, in world space, snapped to the grid's integer steps (WorldGridLayout::snap).
fn snapped_vertex(v: u32) -> vec3i {
    let base = build.position_offset + v * build.position_stride;
    let p = vec3f(bitcast<f32>(positions[base]), bitcast<f32>(positions[base + 1u]), bitcast<f32>(positions[base + 2u]));
    let m = 7u * build.first_instance;
    let world = (instances[m] * p.x + instances[m + 1u] * p.y + instances[m + 2u] * p.z + instances[m + 3u]).xyz;
    let u = (world - build.origin) * build.steps_per_unit;
    return clamp(vec3i(floor(u + 0.5)), vec3i(0), vec3i(build.dims) * S);
}

// The sign of n·d for |n_i| < 2^30 and |d_i| < 2^15, which overflows 32 bits: n_i is split as
// hi·2^15 + lo (lo in [0, 2^15)), and n·d = A·2^15 + B with A = Σ hi·d and B = Σ lo·d, each
// within 32 bits; B's high part is then carried into A. -1, 0 or 1.
fn plane_sign(n: vec3i, d: vec3i) -> i32 {
    let hi = n >> vec3u(15u);
    let lo = n & vec3i(0x7fff);
    let b = dot(lo, d);
    let a = dot(hi, d) + (b >> 15u);
    let r = b & 0x7fff;
    if a != 0 {
        return select(-1, 1, a > 0);
    }
    return select(0, 1, r > 0);
}

// Voxels are half-open: the tests are the closed tests for the voxel moved by an infinitesimal
// (ε, ε², ε³) towards the origin, whose ties (a value exactly 0) go by the first non-zero
// coefficient of the perturbation (world_grid.rs, triangle_sets_voxel).

// Whether projection `k` (0: onto xy, oriented by n.z; 1: yz, by n.x; 2: zx, by n.y) of the
// triangle meets the projection of the octahedron of the voxel whose low corner is `lo` (in
// steps): a diamond about the voxel's centre, reaching half a voxel along each axis, whose extent
// along an edge's normal ne is half a voxel times max(|ne.x|, |ne.y|).
fn projection_meets(k: u32, v: array<vec3i, 3>, e: array<vec3i, 3>, n: vec3i, lo: vec3i) -> bool {
    let axes = array<vec3u, 3>(vec3u(0u, 1u, 2u), vec3u(1u, 2u, 0u), vec3u(2u, 0u, 1u))[k];
    let sign = select(-1, 1, n[axes.z] >= 0);
    let h = S / 2;
    for (var m = 0u; m < 3u; m++) {
        let ne = vec2i(-e[m][axes.y], e[m][axes.x]) * sign;
        let value = ne.x * (lo[axes.x] + h - v[m][axes.x]) + ne.y * (lo[axes.y] + h - v[m][axes.y])
            + h * max(abs(ne.x), abs(ne.y));
        // The perturbation's leading term: the lower axis's coefficient, unless it is zero.
        var lead = select(ne.x, ne.y, ne.x == 0);
        if axes.x > axes.y {
            lead = select(ne.y, ne.x, ne.y == 0);
        }
        if value < 0 || (value == 0 && lead > 0) {
            return false;
        }
    }
    return true;
}

// Whether the plane of the triangle meets the octahedron of the voxel whose low corner is `lo`:
// whether it crosses the voxel's axis along c (the normal's largest component), from the centre
// of one face to the centre of the opposite one — its value is ≤ 0 at one end and ≥ 0 at the
// other, perturbed.
fn plane_meets(v0: vec3i, n: vec3i, lo: vec3i, c: u32) -> bool {
    var low = lo + vec3i(S / 2);
    var high = low;
    low[c] = lo[c] + select(0, S, n[c] < 0);
    high[c] = lo[c] + select(0, S, n[c] > 0);
    let at_low = plane_sign(n, low - v0);
    let at_high = plane_sign(n, high - v0);
    let first = select(select(n.z, n.y, n.y != 0), n.x, n.x != 0);
    return (at_low < 0 || (at_low == 0 && first > 0)) && (at_high > 0 || (at_high == 0 && first < 0));
}

// a × b in integers (WGSL's cross is for floats).
fn cross_i(a: vec3i, b: vec3i) -> vec3i {
    return vec3i(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

// Sets voxel c, its block and its region. Whoever sets a bit first sets the level above: where
// the bit was set already, so is the rest (by the end of the dispatch), and the atomics on the
// few words of the blocks and regions stay few.
fn set_voxel(c: vec3i) {
    let d = build.dims;
    let i = u32(c.x) + d.x * (u32(c.y) + d.y * u32(c.z));
    let bit = 1u << (i % 32u);
    if (atomicOr(&grid[i / 32u], bit) & bit) != 0u {
        return;
    }
    let b = vec3u(c) / WORLD_BLOCK;
    let k = b.x + build.block_dims.x * (b.y + build.block_dims.y * b.z);
    let block_bit = 1u << (k % 32u);
    if (atomicOr(&grid[build.block_offset + k / 32u], block_bit) & block_bit) != 0u {
        return;
    }
    let r = b / WORLD_BLOCK;
    let m = r.x + build.region_dims.x * (r.y + build.region_dims.y * r.z);
    atomicOr(&grid[build.region_offset + m / 32u], 1u << (m % 32u));
}

// A triangle as the build sees it: snapped vertices, edges, normal (zero for a degenerate one),
// the voxels of its bounding box, and the column axis c (the normal's largest component), the
// other two, a and b, and the projection k onto (a, b), which decides a whole column.
struct Triangle {
    v: array<vec3i, 3>,
    e: array<vec3i, 3>,
    n: vec3i,
    lo: vec3i,
    hi: vec3i,
    c: u32,
    a: u32,
    b: u32,
    k: u32,
}

fn triangle(t: u32) -> Triangle {
    var r: Triangle;
    let first = build.first_index + 3u * t;
    r.v = array<vec3i, 3>(snapped_vertex(vertex_index(first)), snapped_vertex(vertex_index(first + 1u)),
                          snapped_vertex(vertex_index(first + 2u)));
    r.e = array<vec3i, 3>(r.v[1] - r.v[0], r.v[2] - r.v[1], r.v[0] - r.v[2]);
    r.n = cross_i(r.e[0], r.e[1]);
    // The voxels of the triangle's bounding box (world_grid.rs, voxel_bounds).
    r.lo = min(min(r.v[0], r.v[1]), r.v[2]) / S;
    r.hi = min(max(max(r.v[0], r.v[1]), r.v[2]) / S, vec3i(build.dims) - 1);
    let an = abs(r.n);
    r.c = 2u;
    r.k = 0u;
    if an.x > an.y && an.x > an.z {
        r.c = 0u;
        r.k = 1u;
    } else if an.y > an.z {
        r.c = 1u;
        r.k = 2u;
    }
    r.a = (r.c + 1u) % 3u;
    r.b = (r.c + 2u) % 3u;
    return r;
}

// Columns of the triangle's bounding box along c; none for a degenerate triangle, which has no
// area and blocks no line.
fn column_count(r: Triangle) -> u32 {
    if all(r.n == vec3i(0)) {
        return 0u;
    }
    return u32(r.hi[r.a] - r.lo[r.a] + 1) * u32(r.hi[r.b] - r.lo[r.b] + 1);
}

fn chunk_count(r: Triangle) -> u32 {
    return (column_count(r) + BUILD_CHUNK - 1u) / BUILD_CHUNK;
}

// The count pass: each triangle's chunks of BUILD_CHUNK columns, for the host to list.
@group(0) @binding(5) var<storage, read_write> chunks: array<u32>;

@compute @workgroup_size(BUILD_WORKGROUP)
fn count_world_chunks(@builtin(global_invocation_id) id: vec3u) {
    let t = id.y * build.row + id.x;
    if t >= build.triangles {
        return;
    }
    chunks[t] = chunk_count(triangle(t));
}

// The build: invocation i < triangles voxelizes chunk 0 of triangle i; invocation triangles + j
// voxelizes the chunk that entry j of the host's list names (triangle, chunk), for triangles
// with more than one. A chunk is BUILD_CHUNK columns, so that no invocation runs more loop
// iterations than lavapipe allows one (docs/world-grid.md, "The build").
@group(0) @binding(6) var<storage, read> entries: array<vec2u>;

@compute @workgroup_size(BUILD_WORKGROUP)
fn build_world_grid(@builtin(global_invocation_id) id: vec3u) {
    let i = id.y * build.row + id.x;
    var t = i;
    var chunk = 0u;
    if i >= build.triangles {
        if i - build.triangles >= build.entries {
            return;
        }
        let e = entries[i - build.triangles];
        t = e.x;
        chunk = e.y;
    }
    let r = triangle(t);
    let count = column_count(r);
    let width = u32(r.hi[r.b] - r.lo[r.b] + 1);
    let nf = vec3f(r.n);
    let h = dot(nf, vec3f(r.v[0]));
    let a = r.a;
    let b = r.b;
    let c = r.c;
    for (var j = chunk * BUILD_CHUNK; j < min(count, (chunk + 1u) * BUILD_CHUNK); j++) {
        let ia = r.lo[a] + i32(j / width);
        let ib = r.lo[b] + i32(j % width);
        var column = vec3i(0);
        column[a] = ia * S;
        column[b] = ib * S;
        if !projection_meets(r.k, r.v, r.e, r.n, column) {
            continue;
        }
        // The plane's coordinate along c at the rectangle's corners: n_c·x_c = h − n_a·x_a − n_b·x_b.
        let pa = vec2f(f32(ia * S), f32((ia + 1) * S)) * nf[a];
        let pb = vec2f(f32(ib * S), f32((ib + 1) * S)) * nf[b];
        let q = (vec4f(h) - vec4f(pa.x + pb.x, pa.y + pb.x, pa.x + pb.y, pa.y + pb.y)) / nf[c];
        let c0 = max(r.lo[c], i32(floor(min(min(q.x, q.y), min(q.z, q.w)) / f32(S))) - 1);
        let c1 = min(r.hi[c], i32(floor(max(max(q.x, q.y), max(q.z, q.w)) / f32(S))) + 1);
        for (var ic = c0; ic <= c1; ic++) {
            var box = column;
            box[c] = ic * S;
            if plane_meets(r.v[0], r.n, box, c) && projection_meets(0u, r.v, r.e, r.n, box)
                && projection_meets(1u, r.v, r.e, r.n, box) && projection_meets(2u, r.v, r.e, r.n, box) {
                var voxel = vec3i(0);
                voxel[a] = ia;
                voxel[b] = ib;
                voxel[c] = ic;
                set_voxel(voxel);
            }
        }
    }
}
