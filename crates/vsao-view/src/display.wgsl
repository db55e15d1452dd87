// The viewer's display of the accumulated AO (shaded, as AO, or as a G-buffer channel) into the
// image egui shows.

// `struct Display` and the modes MODE_SHADED, MODE_AO, MODE_NORMALS and MODE_DEPTH of its `mode`
// are declared from the Rust side (present.rs, DisplayUniforms and Shown); pixels left of
// `split` show `mean_a`, the rest `mean_b`.

@group(0) @binding(0) var<uniform> display: Display;
@group(0) @binding(1) var<storage, read> mean_a: array<f32>;
@group(0) @binding(2) var<storage, read> mean_b: array<f32>;
@group(0) @binding(3) var normals: texture_2d<f32>;
@group(0) @binding(4) var depth: texture_2d<f32>;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
}

// One triangle that covers the target.
@vertex
fn fullscreen(@builtin(vertex_index) i: u32) -> VertexOut {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return VertexOut(vec4<f32>(uv * vec2<f32>(2.0, -2.0) + vec2<f32>(-1.0, 1.0), 0.0, 1.0));
}

fn srgb_from_linear(v: vec3<f32>) -> vec3<f32> {
    let c = clamp(v, vec3<f32>(0.0), vec3<f32>(1.0));
    return select(1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055, 12.92 * c, c <= vec3<f32>(0.0031308));
}

// The same shading as `vsao render --shaded` (vsao::debug::shade); written gamma-encoded, as egui
// expects of its textures.
@fragment
fn show(in: VertexOut) -> @location(0) vec4<f32> {
    let p = vec2<u32>(in.position.xy);
    let g = vec2<i32>(p + vec2<u32>(display.origin_x, display.origin_y));
    let d = textureLoad(depth, g, 0).r;
    if d <= 0.0 {
        // Background: dark, so that the image's extent shows.
        return vec4<f32>(0.08, 0.08, 0.09, 1.0);
    }
    let i = p.y * display.width + p.x;
    var v = mean_a[i];
    if p.x >= display.split {
        v = mean_b[i];
    }
    let n = textureLoad(normals, g, 0).xyz;
    var linear = vec3<f32>(v);
    switch display.mode {
        case MODE_SHADED: {
            linear = vec3<f32>(display.albedo * (display.ambient * v + (1.0 - display.ambient) * max(dot(n, display.light), 0.0)));
        }
        case MODE_NORMALS: {
            return vec4<f32>(n * 0.5 + 0.5, 1.0);
        }
        case MODE_DEPTH: {
            return vec4<f32>(vec3<f32>(clamp(1.0 - (d - display.near) / (display.far - display.near), 0.0, 1.0)), 1.0);
        }
        default: {
            // MODE_AO: visibility stored linearly, shown as the 16-bit PNG of `render` shows it.
            return vec4<f32>(vec3<f32>(v), 1.0);
        }
    }
    return vec4<f32>(srgb_from_linear(linear), 1.0);
}
