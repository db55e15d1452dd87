//! The subcommands, one module each: load, call the library, write files. What several share
//! (loading a scene and its camera, the AO settings from the flags, checking and writing outputs)
//! is in [`shared`].

mod bench;
mod compare;
mod export;
mod info;
mod reference;
mod render;
mod shared;
#[cfg(feature = "viewer")]
mod view;
mod voxelize;

use vsao::Result;

use crate::args::{Cli, Command};

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Info { scene } => match scene {
            Some(scene) => info::scene(&scene),
            None => info::adapter(),
        },
        Command::Render(a) => render::run(a),
        Command::Voxelize(a) => voxelize::run(a),
        Command::Export(a) => export::run(a),
        Command::Reference(a) => reference::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Bench(a) => bench::run(a),
        #[cfg(feature = "viewer")]
        Command::View(a) => view::run(a),
    }
}
