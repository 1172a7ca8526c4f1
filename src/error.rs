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
