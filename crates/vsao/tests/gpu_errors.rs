//! GPU errors become `Error::Gpu`, not a panic or an abort: inside an error scope, and outside
//! one (the uncaptured-error handler `GpuContext::from_device` installs).

use vsao::wgpu;
use vsao::{Error, GpuContext};

/// A buffer wgpu must refuse: MAP_READ may only be combined with COPY_DST.
fn invalid_buffer(ctx: &GpuContext) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("invalid"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    })
}

#[test]
fn a_validation_error_in_a_scope_is_an_error() {
    let ctx = GpuContext::new_headless().expect("a GPU adapter");
    let e = ctx.scoped("making a test buffer", || invalid_buffer(&ctx)).unwrap_err();
    assert!(matches!(&e, Error::Gpu(m) if m.contains("making a test buffer")), "{e}");
    // The context stays usable.
    ctx.scoped("making a good buffer", || {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        })
    })
    .unwrap();
}

#[test]
fn an_uncaptured_error_is_reported_once() {
    let ctx = GpuContext::new_headless().expect("a GPU adapter");
    let _buffer = invalid_buffer(&ctx);
    let e = ctx.wait().unwrap_err();
    assert!(matches!(e, Error::Gpu(_)), "{e}");
    ctx.check().expect("reported once, then cleared");
}

/// A shader that does not compile is reported at its file and line, not at the line of the
/// composed source, and before the errors of the pipelines made from it.
#[test]
fn a_shader_error_names_its_file_and_line() {
    use vsao::testing::shaders::{ShaderSource, WgslFile};
    let ctx = GpuContext::new_headless().expect("a GPU adapter");
    let broken = WgslFile { name: "broken.wgsl", text: "@compute @workgroup_size(1)\nfn main() {\n    let x: u32 = 1.5;\n}\n" };
    let source = ShaderSource::new("vsao_broken_shader", &[broken]);
    let e = ctx
        .scoped("making a broken pipeline", || {
            let module = ctx.create_shader_module(&source);
            let layout = ctx.device.create_pipeline_layout(&Default::default());
            ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("vsao_broken_pipeline"),
                layout: Some(&layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            })
        })
        .unwrap_err();
    let Error::Gpu(message) = &e else { panic!("{e}") };
    assert!(message.starts_with("making a broken pipeline: "), "{message}");
    assert!(message.contains("broken.wgsl:3:"), "{message}");
    assert!(message.contains("3 │     let x: u32 = 1.5;"), "{message}");
    ctx.check().expect("reported once, then cleared");
}
