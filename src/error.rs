//! The one error type of the library. Every variant renders as a single line that names
//! the file (or flag) and what is wrong, which is what the CLI prints.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum Error {
    #[error("{path}: {what}: {source}")]
    Io {
        path: String,
        what: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: {msg}")]
    Urdf { file: String, msg: String },
    #[error("{file}: {msg}")]
    Config { file: String, msg: String },
    /// A bad command-line value or API argument: `what` names it.
    #[error("{what}: {msg}")]
    Invalid { what: String, msg: String },
}

impl Error {
    pub fn invalid(what: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Invalid {
            what: what.into(),
            msg: msg.into(),
        }
    }
}

/// Reads a whole file; a failure names the file and `what` it was for.
pub fn read_bytes(path: &std::path::Path, what: &str) -> Result<Vec<u8>, Error> {
    std::fs::read(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        what: what.into(),
        source: e,
    })
}

/// Creates an output folder (and its parents); a failure names it.
pub fn create_out_dir(path: &std::path::Path) -> Result<(), Error> {
    std::fs::create_dir_all(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        what: "cannot create the output folder".into(),
        source: e,
    })
}

/// [`read_bytes`] for text.
pub fn read_text(path: &std::path::Path, what: &str) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        what: what.into(),
        source: e,
    })
}
