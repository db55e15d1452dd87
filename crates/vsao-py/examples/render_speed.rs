//! The Rust side of the bindings' speed check (`python3 crates/vsao-py/examples/render_speed.py`):
//! the same `Renderer` calls a `vsao.Renderer.render` makes, from Rust: one renderer and one
//! uploaded scene, then each frame rendered and its AO read back. Prints each frame's wall time in
//! milliseconds, one a line.
//!
//!     cargo run --release --manifest-path crates/vsao-py/Cargo.toml --example render_speed -- default 512 20

use std::time::Instant;

fn main() -> vsao::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = args.first().map_or("default", String::as_str);
    let side: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(512);
    let frames: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let framed = vsao::Scene::load(scene)?.framed(false, 1.0);
    let view = vsao::View::new(framed.camera, side, side);
    let mut settings = vsao::Settings::high();
    settings.radius = framed.default_radius;
    let mut r = vsao::Renderer::new(vsao::GpuContext::new_headless()?)?;
    let geometry = vsao::SceneGeometry::upload(r.context(), &framed.scene.mesh)?;
    for _ in 0..frames {
        let start = Instant::now();
        r.render(&vsao::FrameInput::new(&geometry, &view, &settings, vsao::Method::Vsao))?;
        let ao = r.last_frame().read_ao()?;
        std::hint::black_box(&ao);
        println!("{:.3}", start.elapsed().as_secs_f64() * 1e3);
    }
    Ok(())
}
