//! Typed errors of the library. The CLI turns each into one line and a non-zero exit.

use std::path::PathBuf;

/// Everything that can go wrong in vsao, from a malformed file to a lost GPU device.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file could not be read or parsed.
    #[error("{path}: {reason}")]
    Load { path: PathBuf, reason: String },
    /// A scene was built, but its content is unusable (empty, NaN, bad indices).
    #[error("invalid scene: {0}")]
    Scene(String),
    /// A setting is outside its accepted range: `param` names it, so that a front end can name
    /// its own flag or keyword for it.
    #[error("invalid setting: `{}` {message}", param.name())]
    Invalid { param: Param, message: String },
    /// Settings that do not go together, or a value that is not one setting's.
    #[error("invalid setting: {0}")]
    Setting(String),
    /// A frame's results were asked for before any frame was rendered.
    #[error("no frame has been rendered yet")]
    NoFrame,
    /// No GPU adapter could be found or a device could not be created.
    #[error("no usable GPU adapter: {0}")]
    Adapter(String),
    /// The adapter lacks a feature or limit that a pass needs.
    #[error("the GPU adapter {adapter:?} lacks {missing}")]
    Unsupported { adapter: String, missing: String },
    /// The GPU reported an error (out of memory, validation, device lost).
    #[error("GPU error: {0}")]
    Gpu(String),
    /// An image or data file could not be written or read.
    #[error("{path}: {reason}")]
    Io { path: PathBuf, reason: String },
}

/// A setting an error can be about, by the library's name for it ([`Param::name`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    Bins,
    Samples,
    Steps,
    Radius,
    Levels,
    GuardBand,
    Thickness,
    Denoise,
    CurvatureThreshold,
    DepthThreshold,
    CoarseBlend,
    Preset,
    Traversal,
    DepthRange,
    Method,
    Estimator,
    Voxelizer,
    Seed,
    SurfaceAware,
    WorldGrid,
    NearField,
    WorldVoxel,
    Size,
    Eye,
    Target,
    Up,
    Fov,
    Near,
    Far,
    Spp,
    DebugSlice,
    Frames,
    History,
    TopUp,
    Temporal,
    Orbit,
}

impl Param {
    /// The setting's name in the library: a field of [`crate::Settings`] or [`crate::Camera`],
    /// or an argument of the function that takes it.
    pub fn name(self) -> &'static str {
        match self {
            Param::Bins => "bins",
            Param::Samples => "samples",
            Param::Steps => "steps",
            Param::Radius => "radius",
            Param::Levels => "levels",
            Param::GuardBand => "guard_band",
            Param::Thickness => "thickness",
            Param::Denoise => "denoise",
            Param::CurvatureThreshold => "curvature_threshold",
            Param::DepthThreshold => "depth_threshold",
            Param::CoarseBlend => "coarse_blend",
            Param::Preset => "preset",
            Param::Traversal => "traversal",
            Param::DepthRange => "depth_range",
            Param::Method => "method",
            Param::Estimator => "estimator",
            Param::Voxelizer => "voxelizer",
            Param::Seed => "seed",
            Param::SurfaceAware => "surface_aware",
            Param::WorldGrid => "world_grid",
            Param::NearField => "near_field",
            Param::WorldVoxel => "world_voxel",
            Param::Size => "size",
            Param::Eye => "eye",
            Param::Target => "target",
            Param::Up => "up",
            Param::Fov => "fov_y_deg",
            Param::Near => "near",
            Param::Far => "far",
            Param::Spp => "spp",
            Param::DebugSlice => "debug_slice",
            Param::Frames => "frames",
            Param::History => "history",
            Param::TopUp => "top_up",
            Param::Temporal => "temporal",
            Param::Orbit => "orbit",
        }
    }
}

impl Error {
    /// The error as one line (a parser's message may span several), a setting named by `name`
    /// (the front end's flag or keyword for it, as it should be printed).
    pub fn line(&self, name: impl Fn(Param) -> String) -> String {
        let line = match self {
            Error::Invalid { param, message } => format!("invalid setting: {} {message}", name(*param)),
            e => e.to_string(),
        };
        line.split_whitespace().collect::<Vec<_>>().join(" ")
    }

    /// A setting outside its range: `message` follows the setting's name, as in
    /// "`samples` 0 is outside [1, 1024]".
    pub fn invalid(param: Param, message: impl Into<String>) -> Self {
        Error::Invalid { param, message: message.into() }
    }

    pub(crate) fn load(path: impl Into<PathBuf>, reason: impl std::fmt::Display) -> Self {
        Error::Load { path: path.into(), reason: reason.to_string() }
    }
    pub(crate) fn io(path: impl Into<PathBuf>, reason: impl std::fmt::Display) -> Self {
        Error::Io { path: path.into(), reason: reason.to_string() }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
