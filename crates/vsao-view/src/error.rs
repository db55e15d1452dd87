//! What ends the viewer: the library's errors, and the viewer's own (the window, its flags).

/// An error of the viewer.
#[derive(Debug)]
pub enum ViewError {
    /// From the library: the scene, the settings, the adapter, the GPU.
    Vsao(vsao::Error),
    /// The window could not be opened or drawn into, or the AO not saved from it.
    Window(String),
    /// A value of one of the viewer's own flags is bad: `flag` names it (`--wipe`, `--show`).
    Invalid { flag: &'static str, message: String },
}

impl ViewError {
    /// The error as one line, a library setting named by `name` (the front end's flag for it).
    pub fn line(&self, name: impl Fn(vsao::error::Param) -> String) -> String {
        match self {
            ViewError::Vsao(e) => e.line(name),
            e => e.to_string(),
        }
    }
}

impl std::fmt::Display for ViewError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ViewError::Vsao(e) => e.fmt(f),
            ViewError::Window(message) => f.write_str(message),
            ViewError::Invalid { flag, message } => write!(f, "invalid setting: {flag} {message}"),
        }
    }
}

impl std::error::Error for ViewError {}

impl From<vsao::Error> for ViewError {
    fn from(e: vsao::Error) -> Self {
        ViewError::Vsao(e)
    }
}
