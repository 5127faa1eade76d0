//! The error every file of the model layer reports (model files, posture pools, and the files
//! that borrow its form: timelines, mapping rules, key maps): the file, and the line and column
//! of what is wrong.
//!
//! Touch this to change how file errors read; they are one line, `FILE:LINE:COLUMN: message`.

use std::path::{Path, PathBuf};

use crate::fsutil::line_col;

/// Error reading a model or pool file: what, and where.
#[derive(Debug, thiserror::Error)]
pub enum ModelFileError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file was read but is not a valid model or pool.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong, in one line.
        message: String,
    },
}

impl ModelFileError {
    pub(crate) fn at(path: &Path, text: &str, offset: usize, message: impl Into<String>) -> Self {
        let (line, column) = line_col(text, offset);
        Self::Invalid {
            path: path.to_owned(),
            line,
            column,
            message: message.into(),
        }
    }

    pub(crate) fn from_toml(path: &Path, text: &str, err: &toml::de::Error) -> Self {
        let offset = err.span().map_or(0, |s| s.start);
        Self::at(path, text, offset, err.message().trim().replace('\n', " "))
    }
}
