//! Errors of the model layer: a bad file names the file, the JSON path and the offending value.
use std::path::PathBuf;

/// A model, spec or case file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid JSON, or does not match the format (missing/unknown field, type).
    #[error("{file}: at `{path}`: {message}")]
    Format {
        /// The file.
        file: PathBuf,
        /// JSON path of the offending field (`.` for the root).
        path: String,
        /// What was wrong.
        message: String,
    },
    /// The file parsed, but a value is not acceptable (non-positive mass, unknown body, …).
    #[error("{file}: at `{path}`: {message}")]
    Invalid {
        /// The file.
        file: PathBuf,
        /// JSON path of the offending field.
        path: String,
        /// What was wrong, with the value found and what was expected.
        message: String,
    },
}

impl ModelError {
    /// The JSON path of the error (empty for I/O errors).
    pub fn path(&self) -> &str {
        match self {
            ModelError::Io { .. } => "",
            ModelError::Format { path, .. } | ModelError::Invalid { path, .. } => path,
        }
    }
}

/// Collects validation failures with the path they occurred at; the first one is reported.
#[derive(Debug, Default)]
pub(crate) struct Check {
    pub(crate) first: Option<(String, String)>,
}

impl Check {
    pub(crate) fn fail(&mut self, path: impl Into<String>, message: impl Into<String>) {
        if self.first.is_none() {
            self.first = Some((path.into(), message.into()));
        }
    }

    pub(crate) fn finish(self, file: &std::path::Path) -> Result<(), ModelError> {
        match self.first {
            None => Ok(()),
            Some((path, message)) => Err(ModelError::Invalid {
                file: file.to_path_buf(),
                path,
                message,
            }),
        }
    }
}

/// Parse a JSON file into `T`, reporting the JSON path of the first mismatch.
pub(crate) fn parse_json<T: serde::de::DeserializeOwned>(
    file: &std::path::Path,
    text: &str,
) -> Result<T, ModelError> {
    let mut de = serde_json::Deserializer::from_str(text);
    match serde_path_to_error::deserialize::<_, T>(&mut de) {
        Ok(v) => {
            // Trailing characters after the document are an error too.
            if let Err(e) = de.end() {
                return Err(ModelError::Format {
                    file: file.to_path_buf(),
                    path: ".".into(),
                    message: e.to_string(),
                });
            }
            Ok(v)
        }
        Err(e) => {
            let path = e.path().to_string();
            let inner = e.into_inner();
            Err(ModelError::Format {
                file: file.to_path_buf(),
                path,
                message: inner.to_string(),
            })
        }
    }
}

/// Read a file to a string.
pub(crate) fn read(file: &std::path::Path) -> Result<String, ModelError> {
    std::fs::read_to_string(file).map_err(|source| ModelError::Io {
        file: file.to_path_buf(),
        source,
    })
}
