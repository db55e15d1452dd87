//! vsao's built-in `default` scene as Bevy meshes under one directional light and an ambient
//! light, rendered without a window three times in one app: with vsao's AO, with Bevy's SSAO at
//! High, and with none. Writes, in DIR:
//!
//! - `ao.png`: the AO texture Bevy's PBR read, as vsao's 16-bit grey + alpha PNG;
//! - `lit.png`, `lit-bevy-ssao.png`, `lit-no-ao.png`: the lit frames;
//! - `camera.json`: the view, for `vsao render default --eye … --target … --up … --fov … --radius
//!   … --size WxH`, which gives the same AO (with `--preset temporal`, add `--temporal FRAMES`);
//! - with `--bench N`, `bench.json`: each camera's frame time alone, the median of 3 rounds of N
//!   frames; with `--moving`, while a box slides across the floor.
//!
//! Run from the repository's root:
//!
//! ```text
//! cargo run --manifest-path crates/bevy-vsao/Cargo.toml --release --ignore-rust-version \
//!     --example headless -- --out DIR [--size WxH] [--preset NAME] [--frames N] [--bench N] [--moving]
//! ```

mod app;

use std::path::PathBuf;
use std::time::Instant;

use app::Ao;
use bevy::prelude::*;

struct Args {
    out: PathBuf,
    width: u32,
    height: u32,
    preset: vsao::Preset,
    frames: u32,
    bench: u32,
    moving: bool,
}

fn parse() -> Result<Args, String> {
    let mut args = Args { out: PathBuf::new(), width: 512, height: 384, preset: vsao::Preset::High, frames: 8, bench: 0, moving: false };
    let mut out = None;
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--out" => out = Some(PathBuf::from(value()?)),
            "--size" => {
                let v = value()?;
                let (w, h) = v.split_once('x').ok_or(format!("--size {v}: expected WxH"))?;
                let parse =
                    |s: &str| s.parse::<u32>().ok().filter(|&n| (8..=4096).contains(&n)).ok_or(format!("--size {v}: each side 8 to 4096"));
                (args.width, args.height) = (parse(w)?, parse(h)?);
            }
            "--preset" => {
                let v = value()?;
                args.preset = vsao::Preset::parse(&v).map_err(|e| format!("--preset: {e}"))?;
            }
            "--frames" => {
                let v = value()?;
                args.frames = v.parse().ok().filter(|&n| (1..=4096).contains(&n)).ok_or(format!("--frames {v}: 1 to 4096"))?;
            }
            "--bench" => {
                let v = value()?;
                args.bench = v.parse().ok().filter(|&n| (1..=10_000).contains(&n)).ok_or(format!("--bench {v}: 1 to 10000"))?;
            }
            "--moving" => args.moving = true,
            other => {
                return Err(format!(
                    "unknown argument {other}; usage: --out DIR [--size WxH] [--preset NAME] [--frames N] [--bench N] [--moving]"
                ))
            }
        }
    }
    args.out = out.ok_or("--out DIR is required")?;
    Ok(args)
}

fn main() {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("headless: {e}");
            std::process::exit(2);
        }
    };
    if let Err(e) = run(&args) {
        eprintln!("headless: {e}");
        std::process::exit(1);
    }
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let mut app = app::app(true);
    app::lights(&mut app);
    let (view, radius) = app::default_scene(&mut app, args.width, args.height);
    let vsao = bevy_vsao::Vsao { settings: vsao::Settings { radius, ..args.preset.settings() }, method: vsao::Method::Vsao };
    let cameras: Vec<_> = Ao::ALL.iter().enumerate().map(|(i, &ao)| app::camera(&mut app, &view, ao, &vsao, i as isize)).collect();
    // Frames 0 … N − 1: for a preset with a history, `vsao render --temporal N`'s sequence.
    app::run(&mut app, args.frames);

    std::fs::create_dir_all(&args.out)?;
    for c in &cameras {
        let (w, h, rgba) = app::read_image(&mut app, &c.lit);
        let name = match c.ao {
            Ao::Vsao => "lit.png".to_string(),
            other => format!("lit-{}.png", other.name()),
        };
        write_rgba(&args.out.join(name), w, h, &rgba)?;
        if let Some(ao) = &c.ao_image {
            let mut image = app::read_ao(&mut app, ao);
            // Background: where the lit frame kept the transparent clear colour.
            image.covered = rgba.chunks_exact(4).map(|p| p[3] > 0).collect();
            vsao::image_io::write_ao_png(&args.out.join("ao.png"), &image)?;
        }
    }
    let camera = serde_json::json!({
        "eye": view.eye.to_array(), "target": view.target.to_array(), "up": view.up.to_array(),
        "fov_y_deg": view.fov_y_deg, "radius": radius, "width": view.width, "height": view.height,
        "preset": args.preset.name(), "frames": args.frames,
    });
    std::fs::write(args.out.join("camera.json"), serde_json::to_string_pretty(&camera)? + "\n")?;

    if args.bench > 0 {
        // With --moving, a small box slides across the floor in front of the torus, a centimetre
        // a frame: every frame's geometry differs from the last's.
        let slider = args.moving.then(|| {
            let mesh = app.world_mut().resource_mut::<Assets<Mesh>>().add(Cuboid::new(0.5, 0.5, 0.5));
            let material = app::grey(&mut app);
            app.world_mut().spawn((Mesh3d(mesh), MeshMaterial3d(material), Transform::from_xyz(0.5, 0.25, 2.6))).id()
        });
        // Each camera alone (the others inactive) for N frames, in turn, three rounds: a machine
        // whose speed drifts slows all three alike. The median of each camera's 3N frames.
        let mut times: Vec<Vec<f64>> = vec![Vec::new(); cameras.len()];
        for _round in 0..3 {
            for (k, c) in cameras.iter().enumerate() {
                for o in &cameras {
                    app.world_mut().get_mut::<Camera>(o.camera).expect("a camera").is_active = o.camera == c.camera;
                }
                app::run(&mut app, 3);
                for _ in 0..args.bench {
                    if let Some(e) = slider {
                        app.world_mut().get_mut::<Transform>(e).expect("the box").translation.x += 0.01;
                    }
                    let start = Instant::now();
                    app::run(&mut app, 1);
                    times[k].push(start.elapsed().as_secs_f64() * 1e3);
                }
            }
        }
        let medians: Vec<(&str, f64)> = cameras
            .iter()
            .zip(&mut times)
            .map(|(c, t)| {
                t.sort_by(f64::total_cmp);
                (c.ao.name(), t[t.len() / 2])
            })
            .collect();
        let none = medians.iter().find(|(n, _)| *n == Ao::None.name()).map(|m| m.1).expect("the camera without AO");
        let adapter = app.sub_app(bevy::render::RenderApp).world().resource::<bevy::render::renderer::RenderAdapterInfo>().name.clone();
        let moving = if args.moving { ", a box moving" } else { "" };
        println!("{}x{} on {adapter}, {}{moving}, median of 3 x {} frames:", view.width, view.height, args.preset.name(), args.bench);
        for (name, ms) in &medians {
            println!("  {name:10} {ms:8.1} ms a frame  ({:.2}x the frame without AO)", ms / none);
        }
        let json = serde_json::json!({
            "adapter": adapter, "width": view.width, "height": view.height, "frames": 3 * args.bench, "preset": args.preset.name(), "moving": args.moving,
            "median_ms": medians.iter().map(|(n, ms)| (n.to_string(), serde_json::json!(ms))).collect::<serde_json::Map<_, _>>(),
        });
        std::fs::write(args.out.join("bench.json"), serde_json::to_string_pretty(&json)? + "\n")?;
    }
    println!("wrote {}", args.out.display());
    Ok(())
}

fn write_rgba(path: &std::path::Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), Box<dyn std::error::Error>> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut encoder = png::Encoder::new(file, width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    encoder.write_header()?.write_image_data(rgba)?;
    Ok(())
}
