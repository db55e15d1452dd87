// Depth bins fitted to the view (settings::DepthRange::FitView): the nearest and farthest view
// depth the G-buffer holds, widened by the radius, become the bin range of this frame.
// Reads: depth_vs. Writes: fit (min and max depth as f32 bits, then the range), which the host
// copies into the frame's bin_near and bin_far before the voxelization.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var depth_vs: texture_2d<f32>;
// [0]: min depth bits, [1]: max depth bits (positive floats order as their bits do),
// [2]: the nearest bin_near may be, then the range's near; [3]: the camera's far, then its far.
@group(1) @binding(1) var<storage, read_write> fit: array<atomic<u32>, 4>;

var<workgroup> wg_min: atomic<u32>;
var<workgroup> wg_max: atomic<u32>;

// Pixels a thread reduces along each axis, in registers, before the workgroup's atomics: on
// lavapipe an atomic costs far more than a texel read (docs/performance.md, "What was removed").
// depth_fit.rs dispatches a thread per block.
const BLOCK: u32 = DEPTH_FIT_BLOCK;

@compute @workgroup_size(WORKGROUP, WORKGROUP)
fn reduce(@builtin(global_invocation_id) id: vec3u, @builtin(local_invocation_index) local: u32) {
    if local == 0u {
        atomicStore(&wg_min, 0x7f800000u);
        atomicStore(&wg_max, 0u);
    }
    workgroupBarrier();
    var lo = 0x7f800000u;
    var hi = 0u;
    for (var k = 0u; k < BLOCK * BLOCK; k++) {
        let px = id.xy * BLOCK + vec2u(k % BLOCK, k / BLOCK);
        if all(px < frame.size_px) {
            let d = textureLoad(depth_vs, px, 0).r;
            // 0 is the background.
            if d > 0.0 {
                lo = min(lo, bitcast<u32>(d));
                hi = max(hi, bitcast<u32>(d));
            }
        }
    }
    if hi != 0u {
        atomicMin(&wg_min, lo);
        atomicMax(&wg_max, hi);
    }
    workgroupBarrier();
    if local == 0u {
        atomicMin(&fit[0], atomicLoad(&wg_min));
        atomicMax(&fit[1], atomicLoad(&wg_max));
    }
}

// Every sample segment ends within R of a visible point, so the bins need only span the visible
// depths widened by R, and never more than the scene's own fit (the frame's range on entry).
@compute @workgroup_size(1)
fn finish() {
    let lo = bitcast<f32>(atomicLoad(&fit[0]));
    let hi = bitcast<f32>(atomicLoad(&fit[1]));
    var near = frame.bin_near;
    var far = frame.bin_far;
    if hi >= lo {
        near = max(max(lo - frame.radius, bitcast<f32>(atomicLoad(&fit[2]))), frame.bin_near);
        far = min(min(hi + frame.radius, bitcast<f32>(atomicLoad(&fit[3]))), frame.bin_far);
        // As the scene fit does: a little room, so the nearest and farthest surfaces fall inside.
        let pad = 1e-3 * (far - near);
        near = max(near - pad, frame.bin_near);
        far = min(far + pad, frame.bin_far);
        if !(far > near) {
            near = frame.bin_near;
            far = frame.bin_far;
        }
    }
    atomicStore(&fit[2], bitcast<u32>(near));
    atomicStore(&fit[3], bitcast<u32>(far));
}
