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
