//! Criterion benchmarks of the CPU-side hot paths: the mesh loaders, the reference's ray tracing
//! (reported as rays per second) and the image metrics.
//!
//! `cargo bench -p vsao`. The loader benchmarks read `../shared/models` and are skipped, saying
//! so, where it is missing.

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use vsao::compare::{compare, HaloBand};
use vsao::image_io::AoImage;
use vsao::reference::RayScene;
use vsao::scene::{Format, Scene};
use vsao::View;

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models")
}

fn loaders(c: &mut Criterion) {
    let mut group = c.benchmark_group("load");
    group.sample_size(10);
    for (file, format) in [("stanford-bunny.obj", Format::Obj), ("igea.ply", Format::Ply), ("cow.obj", Format::Obj)] {
        let Ok(bytes) = std::fs::read(models().join(file)) else {
            eprintln!("skipped load/{file}: {} not found", models().join(file).display());
            continue;
        };
        // Parsing, normals and the watertightness count: everything `Scene::load_file` does after reading.
        group.throughput(Throughput::Bytes(bytes.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(file), &bytes, |b, bytes| {
            b.iter(|| Scene::from_bytes(format, black_box(bytes), file).unwrap())
        });
    }
    group.finish();
}

fn reference(c: &mut Criterion) {
    let scene = Scene::load("default").unwrap();
    let camera = scene.camera.unwrap();
    let rays = RayScene::new(&scene.mesh).unwrap();
    let radius = scene.default_radius();
    let mut group = c.benchmark_group("reference");
    group.sample_size(10);
    for (size, spp) in [(128u32, 16u32), (256, 36)] {
        let view = View::new(camera, size, size);
        // Rays per frame as the reference counts them: primary rays plus AO rays.
        let traced = rays.render(&view, spp, radius, 0, &|_| {}).unwrap().rays;
        group.throughput(Throughput::Elements(traced));
        group.bench_function(BenchmarkId::new("default scene", format!("{size}x{size} {spp} spp")), |b| {
            b.iter(|| rays.render(black_box(&view), spp, radius, 0, &|_| {}).unwrap())
        });
    }
    // Triangles per second.
    group.throughput(Throughput::Elements(scene.mesh.triangle_count() as u64));
    group.bench_function("build BVH (default scene)", |b| b.iter(|| RayScene::new(black_box(&scene.mesh)).unwrap()));
    group.finish();
}

/// A smooth synthetic image with a background disc, and a noisy copy of it.
fn images(size: u32) -> (AoImage, AoImage, AoImage) {
    let mut a = AoImage::new(size, size);
    let mut b = AoImage::new(size, size);
    let mut depth = AoImage::new(size, size);
    let mut state = 1u32;
    for y in 0..size {
        for x in 0..size {
            let i = (y * size + x) as usize;
            let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
            let covered = (u - 0.5).powi(2) + (v - 0.5).powi(2) < 0.2;
            state = state.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
            let noise = (state >> 8) as f32 / 16_777_216.0 - 0.5;
            a.value[i] = 0.5 + 0.5 * (6.0 * u).sin() * (4.0 * v).cos();
            b.value[i] = (a.value[i] + 0.1 * noise).clamp(0.0, 1.0);
            depth.value[i] = if covered { 1.0 + u } else { 0.0 };
            for img in [&mut a, &mut b, &mut depth] {
                img.covered[i] = covered;
            }
        }
    }
    (a, b, depth)
}

fn metrics(c: &mut Criterion) {
    let mut group = c.benchmark_group("compare");
    group.sample_size(20);
    for size in [256u32, 1024] {
        let (a, b, depth) = images(size);
        group.throughput(Throughput::Elements(size as u64 * size as u64));
        group.bench_function(BenchmarkId::new("mae rmse ssim", format!("{size}x{size}")), |bench| {
            bench.iter(|| compare(black_box(&a), black_box(&b), None).unwrap())
        });
        group.bench_function(BenchmarkId::new("with halo band", format!("{size}x{size}")), |bench| {
            bench.iter(|| compare(black_box(&a), black_box(&b), Some(HaloBand::new(&depth, 1.0, 45.0))).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, loaders, reference, metrics);
criterion_main!(benches);
