//! Opening inputs: only regular files are read (a FIFO would block, a device never ends).
//! A program that is one run (the CLI) can also have every input remembered
//! ([`protect_inputs`]), so that no output of the run replaces one ([`crate::write_atomic`]
//! and [`crate::TempFolder::commit`] refuse such a target). Off by default: a long-lived
//! process legitimately rewrites files it read, and inode numbers are reused.

use std::fs::File;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::{Error, Result};

/// Identities of the files and folders this process has read, once [`protect_inputs`].
static INPUTS: Mutex<Vec<Identity>> = Mutex::new(Vec::new());
static PROTECT: AtomicBool = AtomicBool::new(false);

/// From now on, remember every input of this process and refuse outputs onto them.
pub fn protect_inputs() {
    PROTECT.store(true, Ordering::SeqCst);
}

/// What makes two paths the same file: device and inode on Unix, else the canonical path.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Identity {
    #[cfg(unix)]
    Inode(u64, u64),
    #[cfg(not(unix))]
    Path(std::path::PathBuf),
}

fn identity(path: &Path, meta: &std::fs::Metadata) -> Option<Identity> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let _ = path;
        Some(Identity::Inode(meta.dev(), meta.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        std::fs::canonicalize(path).ok().map(Identity::Path)
    }
}

fn inputs() -> std::sync::MutexGuard<'static, Vec<Identity>> {
    INPUTS.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Remembers `path` (a file or folder) as an input of this process (if
/// [`protect_inputs`] was called).
pub fn note_input(path: &Path) {
    if !PROTECT.load(Ordering::SeqCst) {
        return;
    }
    if let Ok(meta) = std::fs::metadata(path)
        && let Some(id) = identity(path, &meta)
    {
        let mut list = inputs();
        if !list.contains(&id) {
            list.push(id);
        }
    }
}

/// Whether `path` exists and is (a link to) a file or folder this process has read.
pub fn is_input(path: &Path) -> bool {
    std::fs::metadata(path)
        .ok()
        .and_then(|meta| identity(path, &meta))
        .is_some_and(|id| inputs().contains(&id))
}

/// Refuses an output that is one of this process's inputs.
pub(crate) fn check_not_input(path: &Path) -> Result<()> {
    if is_input(path) {
        return Err(Error::Refused {
            path: path.to_path_buf(),
            what: "is an input of this run; writing it would destroy the input (choose another output)"
                .into(),
        });
    }
    Ok(())
}

/// Opens `path` for reading if it is a regular file (or a link to one), and remembers it
/// as an input. The file type is checked before opening, so a FIFO never blocks.
///
/// # Errors
/// [`Error::Refused`] for a folder, FIFO, device or socket; [`Error::Io`].
pub fn open_input(path: &Path) -> Result<File> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(Error::Refused {
            path: path.to_path_buf(),
            what: format!("is {}, not a regular file", file_kind(&meta)),
        });
    }
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    note_input(path);
    Ok(file)
}

fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    if meta.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "a special file"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn only_regular_files_are_opened_and_fifos_never_block() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
        assert!(made.success());
        for (path, kind) in [
            (fifo.as_path(), "a FIFO"),
            (dir.path(), "a folder"),
            (Path::new("/dev/zero"), "a device"),
        ] {
            match open_input(path).unwrap_err() {
                Error::Refused { path: p, what } => {
                    assert_eq!(p, path);
                    assert_eq!(what, format!("is {kind}, not a regular file"));
                }
                other => panic!("{}: expected Refused, got {other:?}", path.display()),
            }
        }
    }
}
