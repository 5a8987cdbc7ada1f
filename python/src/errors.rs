//! The libraries' errors as Python exceptions, each carrying the Rust message: `OSError`
//! for files (the errno subclass, e.g. `FileNotFoundError`, when the system gave one),
//! `ValueError` for arguments or data that do not fit, `MemoryError` for data beyond the
//! memory limits, `KeyboardInterrupt` for work stopped by the caller, `RuntimeError` for
//! numerical failures.

use pyo3::PyErr;
use pyo3::exceptions::{
    PyKeyboardInterrupt, PyMemoryError, PyOSError, PyRuntimeError, PyValueError,
};

/// A library error that knows which Python exception it is.
pub trait ToPyErr {
    /// The exception, with the error's message.
    fn to_py_err(self) -> PyErr;
}

/// `?` for library results inside Python-facing functions: `result.py()?`.
pub trait PyResultExt<T> {
    /// The result with its error turned into the matching Python exception.
    fn py(self) -> pyo3::PyResult<T>;
}

impl<T, E: ToPyErr> PyResultExt<T> for Result<T, E> {
    fn py(self) -> pyo3::PyResult<T> {
        self.map_err(ToPyErr::to_py_err)
    }
}

/// A `ValueError` with `message`: the bindings' own argument checks.
pub fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

fn os_error(message: String, source: Option<&std::io::Error>) -> PyErr {
    // OSError(errno, text) picks the errno's subclass (FileNotFoundError, PermissionError…).
    match source.and_then(std::io::Error::raw_os_error) {
        Some(errno) => PyOSError::new_err((errno, message)),
        None => PyOSError::new_err(message),
    }
}

impl ToPyErr for btf_io::Error {
    fn to_py_err(self) -> PyErr {
        let message = self.to_string();
        match &self {
            btf_io::Error::Io { source, .. } => os_error(message, Some(source)),
            btf_io::Error::Invalid { .. }
            | btf_io::Error::Unsupported { .. }
            | btf_io::Error::Refused { .. } => os_error(message, None),
            btf_io::Error::TooLarge { .. } => PyMemoryError::new_err(message),
            btf_io::Error::InvalidParameter { .. }
            | btf_io::Error::PairOutOfRange { .. }
            | btf_io::Error::DuplicatePair { .. }
            | btf_io::Error::Color(_) => PyValueError::new_err(message),
            _ => PyRuntimeError::new_err(message),
        }
    }
}

impl ToPyErr for btf_model::Error {
    fn to_py_err(self) -> PyErr {
        match self {
            btf_model::Error::Io(e) => e.to_py_err(),
            e @ btf_model::Error::File { .. } => os_error(e.to_string(), None),
            e @ (btf_model::Error::Mismatch { .. } | btf_model::Error::InvalidParameter { .. }) => {
                PyValueError::new_err(e.to_string())
            }
            e => PyRuntimeError::new_err(e.to_string()),
        }
    }
}

impl ToPyErr for btf_sampling::Error {
    fn to_py_err(self) -> PyErr {
        match self {
            btf_sampling::Error::Io(e) => e.to_py_err(),
            e @ btf_sampling::Error::File { .. } => os_error(e.to_string(), None),
            e @ (btf_sampling::Error::Infeasible(_)
            | btf_sampling::Error::InvalidParameter { .. }) => PyValueError::new_err(e.to_string()),
            e @ btf_sampling::Error::Cancelled => PyKeyboardInterrupt::new_err(e.to_string()),
            e => PyRuntimeError::new_err(e.to_string()),
        }
    }
}

impl ToPyErr for btf_recon::Error {
    fn to_py_err(self) -> PyErr {
        use btf_recon::Error as E;
        match self {
            E::Io(e) => e.to_py_err(),
            E::Model(e) => e.to_py_err(),
            E::Sampling(e) => e.to_py_err(),
            e @ E::Tile { .. } => os_error(e.to_string(), None),
            e @ E::Cancelled => PyKeyboardInterrupt::new_err(e.to_string()),
            e @ (E::RankDeficient { .. }
            | E::PairOutOfRange { .. }
            | E::DuplicatePair { .. }
            | E::MissingPair { .. }
            | E::UnmatchedDirection { .. }
            | E::AmbiguousImages { .. }
            | E::TextureTooSmall { .. }
            | E::Mismatch { .. }
            | E::InvalidParameter { .. }) => PyValueError::new_err(e.to_string()),
            e => PyRuntimeError::new_err(e.to_string()),
        }
    }
}

impl ToPyErr for btf_synth::Error {
    fn to_py_err(self) -> PyErr {
        match self {
            btf_synth::Error::Io(e) => e.to_py_err(),
            e @ (btf_synth::Error::InvalidParameter { .. }
            | btf_synth::Error::UnknownClass { .. }) => PyValueError::new_err(e.to_string()),
            e @ btf_synth::Error::Cancelled => PyKeyboardInterrupt::new_err(e.to_string()),
            e => PyRuntimeError::new_err(e.to_string()),
        }
    }
}
