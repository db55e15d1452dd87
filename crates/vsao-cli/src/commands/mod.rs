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

use crate::args::{Cli, Command};

/// What ends a command: the library's errors, and the viewer's.
#[derive(Debug)]
pub enum Failure {
    Vsao(vsao::Error),
    #[cfg(feature = "viewer")]
    View(vsao_view::ViewError),
}

impl From<vsao::Error> for Failure {
    fn from(e: vsao::Error) -> Self {
        Failure::Vsao(e)
    }
}

impl Failure {
    /// The error as one line, a setting named by `name` (its flag), and the exit code: 2 for a
    /// bad flag or setting, 1 otherwise.
    pub fn line_and_code(&self, name: impl Fn(vsao::error::Param) -> String) -> (String, u8) {
        let code = |e: &vsao::Error| if matches!(e, vsao::Error::Setting(_) | vsao::Error::Invalid { .. }) { 2 } else { 1 };
        match self {
            Failure::Vsao(e) => (e.line(name), code(e)),
            #[cfg(feature = "viewer")]
            Failure::View(vsao_view::ViewError::Vsao(e)) => (e.line(name), code(e)),
            #[cfg(feature = "viewer")]
            Failure::View(e @ vsao_view::ViewError::Invalid { .. }) => (e.line(name), 2),
            #[cfg(feature = "viewer")]
            Failure::View(e) => (e.line(name), 1),
        }
    }
}

pub fn run(cli: Cli) -> Result<(), Failure> {
    Ok(match cli.command {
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
        Command::View(a) => return view::run(a).map_err(Failure::View),
    }?)
}
