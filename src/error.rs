//! The library's error type.

use std::fmt;

/// Everything that can go wrong in seamark's library functions. Algorithms never panic on bad
/// input; they return one of these.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Error {
    /// A parameter is out of its valid range (message says which and why).
    InvalidArgument(String),
    /// Input bytes could not be decoded as an image or stream.
    Decode(String),
    /// A file's content is malformed (camera files, parameter files).
    Format(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidArgument(m) => write!(f, "invalid argument: {m}"),
            Error::Decode(m) => write!(f, "cannot decode: {m}"),
            Error::Format(m) => write!(f, "malformed: {m}"),
        }
    }
}

impl std::error::Error for Error {}
