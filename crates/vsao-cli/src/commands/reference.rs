//! `vsao reference`: the ray-traced AO of a view on the CPU, with a progress bar.

use std::time::Instant;

use vsao::image_io;
use vsao::reference::RayScene;
use vsao::Result;

use super::shared::{check_outputs, load, scene_input};
use crate::args::ReferenceArgs;

pub(super) fn run(a: ReferenceArgs) -> Result<()> {
    check_outputs(&[Some(a.output.as_path()), a.exr.as_deref(), a.depth_out.as_deref()], &scene_input(&a.scene))?;
    let loaded = load(&a.scene)?;
    let radius = a.radius.unwrap_or(loaded.default_radius);
    let start = Instant::now();
    let rs = RayScene::new(&loaded.scene.mesh)?;
    let build = start.elapsed();
    let bar = indicatif::ProgressBar::new(loaded.view.height as u64);
    bar.set_style(indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} rows {eta}").expect("valid template"));
    let start = Instant::now();
    let out = rs.render(&loaded.view, a.spp, radius, a.seed, &|rows| bar.set_position(rows as u64))?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    image_io::write_ao_png(&a.output, &out.ao)?;
    if let Some(p) = &a.exr {
        image_io::write_exr(p, &out.ao)?;
    }
    if let Some(p) = &a.depth_out {
        image_io::write_exr(p, &out.depth)?;
    }
    eprintln!(
        "vsao: reference {}x{} {} spp radius {:.4}: BVH {:.2} s, trace {:.2} s, {:.2} Mrays/s on {} threads -> {}",
        loaded.view.width,
        loaded.view.height,
        a.spp,
        radius,
        build.as_secs_f64(),
        secs,
        out.rays as f64 / secs / 1e6,
        rayon::current_num_threads(),
        a.output.display()
    );
    Ok(())
}
