//! Scene errors that point into the scene file: `file:line:col: message`, with a hint.

use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

/// A scene file's text, shared by every location inside it.
#[derive(Debug)]
pub struct SourceFile {
    pub path: PathBuf,
    pub text: String,
}

/// A span of a scene file.
#[derive(Clone, Debug)]
pub struct SourceLocation {
    pub file: Arc<SourceFile>,
    /// Byte offset and length of the span.
    pub offset: usize,
    pub len: usize,
    /// 1-based line and column of the span's start.
    pub line: u32,
    pub col: u32,
}

impl SourceLocation {
    /// The location of byte range `start..end` of `file`.
    pub fn new(file: &Arc<SourceFile>, start: usize, end: usize) -> SourceLocation {
        let start = start.min(file.text.len());
        let end = end.clamp(start, file.text.len());
        let before = &file.text[..start];
        let line = before.bytes().filter(|&b| b == b'\n').count() as u32 + 1;
        let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let col = file.text[line_start..start].chars().count() as u32 + 1;
        SourceLocation { file: file.clone(), offset: start, len: end - start, line, col }
    }
}

impl fmt::Display for SourceLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file.path.display(), self.line, self.col)
    }
}

/// What kind of problem a scene error is (for callers that react differently, and for tests).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// The file could not be read.
    Io,
    /// Not well-formed XML.
    Syntax,
    /// A plugin, tag or property Caustica does not know or support.
    Unsupported,
    /// A property or attribute with a wrong type, range or form.
    InvalidValue,
    /// A reference to an id, parameter or file that does not exist.
    Missing,
    /// The scene as a whole cannot be rendered (no sensor, too large, …).
    Scene,
}

/// An error in a scene, with where it is and how to fix it.
#[derive(Clone, Debug)]
pub struct SceneError {
    pub kind: ErrorKind,
    pub message: String,
    pub location: Option<SourceLocation>,
    pub hint: Option<String>,
}

impl SceneError {
    /// An error at `loc`.
    pub fn at(kind: ErrorKind, loc: &SourceLocation, message: impl Into<String>) -> SceneError {
        SceneError { kind, message: message.into(), location: Some(loc.clone()), hint: None }
    }

    /// An error without a position in a file.
    pub fn general(kind: ErrorKind, message: impl Into<String>) -> SceneError {
        SceneError { kind, message: message.into(), location: None, hint: None }
    }

    /// Adds a hint on how to fix the problem.
    pub fn with_hint(mut self, hint: impl Into<String>) -> SceneError {
        self.hint = Some(hint.into());
        self
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(l) = &self.location {
            write!(f, "{l}: ")?;
        }
        write!(f, "{}", self.message)?;
        if let Some(h) = &self.hint {
            write!(f, "\n  hint: {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {}

/// A problem that `--lenient` (or the nature of the property) turns into a message instead of
/// an error.
#[derive(Clone, Debug)]
pub struct SceneWarning {
    pub message: String,
    pub location: Option<SourceLocation>,
}

impl fmt::Display for SceneWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Some(l) => write!(f, "{l}: {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

/// Shorthand for results of scene loading.
pub type SceneResult<T> = Result<T, SceneError>;
