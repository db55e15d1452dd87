// The viewer's temporal accumulation: a running mean of the frames' AO while the view is still.

// `struct Accumulate` is declared from the Rust side (present.rs, AccumulateUniforms).

@group(0) @binding(0) var<uniform> acc: Accumulate;
@group(0) @binding(1) var ao: texture_2d<f32>;
@group(0) @binding(2) var<storage, read_write> mean: array<f32>;

// The running mean of the frames' AO: after n + 1 frames, mean + (ao − mean) / (n + 1), which is
// their plain average (each frame's sample offsets differ, so the average converges).
@compute @workgroup_size(8, 8)
fn accumulate(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= acc.width || id.y >= acc.height {
        return;
    }
    let i = id.y * acc.width + id.x;
    let v = textureLoad(ao, vec2<i32>(id.xy), 0).r;
    if acc.frames == 0u {
        mean[i] = v;
    } else {
        mean[i] = mean[i] + (v - mean[i]) / f32(acc.frames + 1u);
    }
}
