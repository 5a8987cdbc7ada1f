//! The one way this project writes files: to a temporary sibling, then renamed into place,
//! so an interrupted run never leaves a half-written file that looks valid.
//!
//! Temporary files and folders are created exclusively (`O_CREAT | O_EXCL`, which never
//! follows a symlink planted at the name) under an unpredictable name in the target's own
//! folder (so the rename cannot cross file systems), `.<name>.btf-tmp-<16 hex digits>`.
//! Every live one is recorded in a process-wide registry, so a signal handler can remove
//! them ([`remove_temporaries`]) and folder readers can skip them ([`is_temporary`],
//! [`list_files`]).

use std::ffi::OsString;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::{Error, Result};

/// The marker inside every temporary name this crate makes.
const TEMP_MARK: &str = ".btf-tmp-";

/// Temporary files and folders of this process that are not yet renamed or removed.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    // A panic while holding the lock leaves the list usable: it is only paths.
    LIVE.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn register(path: &Path) {
    live().push(path.to_path_buf());
}

fn unregister(path: &Path) {
    let mut list = live();
    if let Some(i) = list.iter().position(|p| p == path) {
        list.swap_remove(i);
    }
}

/// Removes every temporary file and folder this process is writing. Meant for a SIGINT or
/// SIGTERM handler (run on an ordinary thread, as the `ctrlc` crate does) just before the
/// process exits; a write still under way then fails, and its target is left as it was.
pub fn remove_temporaries() {
    remove_where(|_| true);
}

fn remove_where(select: impl Fn(&Path) -> bool) {
    let paths: Vec<PathBuf> = {
        let mut list = live();
        let (chosen, kept) = list.drain(..).partition(|p| select(p));
        *list = kept;
        chosen
    };
    for path in paths {
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.is_dir() => {
                let _ = std::fs::remove_dir_all(&path);
            }
            Ok(_) => {
                let _ = std::fs::remove_file(&path);
            }
            Err(_) => {}
        }
    }
}

/// Whether `path` names a temporary file or folder of this crate's writers (of any
/// process): readers that list folders skip these.
pub fn is_temporary(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with('.') && n.contains(TEMP_MARK))
}

/// The regular files of `dir` (symlinks to regular files included), sorted by path,
/// without temporaries of interrupted writes ([`is_temporary`]).
///
/// # Errors
/// [`Error::Io`] if the folder cannot be read.
pub fn list_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        if !is_temporary(&path) && std::fs::metadata(&path).is_ok_and(|m| m.is_file()) {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

/// `.<name>.btf-tmp-<random>` beside `path`.
fn temporary_sibling(path: &Path) -> Result<PathBuf> {
    let file_name = path.file_name().ok_or_else(|| {
        Error::invalid_parameter("output path", format!("{}: not a file path", path.display()))
    })?;
    let mut random = [0u8; 8];
    getrandom::fill(&mut random)
        .map_err(|e| Error::io(path, std::io::Error::other(format!("no random name: {e}"))))?;
    let mut name = OsString::from(".");
    name.push(file_name);
    name.push(format!("{TEMP_MARK}{:016x}", u64::from_le_bytes(random)));
    Ok(path.with_file_name(name))
}

/// Tries fresh names until one can be created (a clash with 64 random bits means someone
/// is guessing; a few attempts are plenty).
fn create_exclusive<T>(
    path: &Path,
    mut create: impl FnMut(&Path) -> std::io::Result<T>,
) -> Result<(PathBuf, T)> {
    let mut last = None;
    for _ in 0..8 {
        let tmp = temporary_sibling(path)?;
        match create(&tmp) {
            Ok(made) => {
                register(&tmp);
                return Ok((tmp, made));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(Error::io(path, e)),
        }
    }
    Err(Error::io(path, last.expect("at least one attempt")))
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes `path` atomically through a buffered writer handed to `write`.
///
/// The data go to a new temporary file beside `path` (see the module docs), are flushed
/// and synced, and the file is renamed onto `path`. On any error the temporary file is
/// removed and `path` is left as it was. An existing device or FIFO at `path`
/// (`/dev/null`, `/dev/stdout`) is written directly, never replaced.
///
/// # Errors
/// [`Error::Refused`] if `path` is a folder or an input of this process
/// ([`crate::open_input`]); [`Error::Io`].
pub fn write_atomic_with<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
{
    crate::input::check_not_input(path)?;
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            return Err(Error::Refused {
                path: path.to_path_buf(),
                what: "is a folder; a file was to be written".into(),
            });
        }
        if !meta.is_file() {
            let direct = (|| {
                let mut writer = BufWriter::new(OpenOptions::new().write(true).open(path)?);
                write(&mut writer)?;
                writer.flush()
            })();
            return direct.map_err(|e| Error::io(path, e));
        }
    }
    let (tmp, file) =
        create_exclusive(path, |p| OpenOptions::new().write(true).create_new(true).open(p))?;
    let result = (|| {
        let mut writer = BufWriter::with_capacity(1 << 20, file);
        write(&mut writer)?;
        let file = writer.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    unregister(&tmp);
    result.map_err(|e| Error::io(path, e))
}

/// A folder output under construction: a fresh temporary folder beside `target`, renamed
/// onto it by [`TempFolder::commit`] once complete, and removed if dropped before.
#[derive(Debug)]
pub struct TempFolder {
    path: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl TempFolder {
    /// Creates the temporary folder beside `target` (the parent must exist).
    ///
    /// # Errors
    /// [`Error::Io`] if it cannot be created.
    pub fn new(target: &Path) -> Result<TempFolder> {
        let (path, ()) = create_exclusive(target, |p| std::fs::create_dir(p))?;
        Ok(TempFolder { path, target: target.to_path_buf(), committed: false })
    }

    /// Where the output is built.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Puts the finished folder in place of the target. An existing target is first moved
    /// aside (to a temporary name) and removed only once the new folder is in place, so
    /// at every moment one complete version exists under the target's name or beside it.
    ///
    /// # Errors
    /// [`Error::Refused`] if the target is an input of this process; [`Error::Io`] if a
    /// rename fails (the new folder is then removed, the old one kept).
    pub fn commit(mut self) -> Result<()> {
        let target = self.target.clone();
        crate::input::check_not_input(&target)?;
        let old = match std::fs::symlink_metadata(&target) {
            Ok(_) => {
                let (old, ()) = create_exclusive(&target, |p| std::fs::rename(&target, p))?;
                Some(old)
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(Error::io(&target, e)),
        };
        if let Err(e) = std::fs::rename(&self.path, &target) {
            if let Some(old) = &old {
                let _ = std::fs::rename(old, &target);
                unregister(old);
            }
            return Err(Error::io(&target, e));
        }
        unregister(&self.path);
        self.committed = true;
        if let Some(old) = old {
            // The registry removes it if a signal comes in the middle.
            let removed = std::fs::remove_dir_all(&old);
            unregister(&old);
            removed.map_err(|e| Error::io(&old, e))?;
        }
        Ok(())
    }
}

impl Drop for TempFolder {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.path);
            unregister(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.bin");
        let err = write_atomic_with(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(err.is_err());
        assert!(!path.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "temp file left behind");
        write_atomic(&path, b"whole").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"whole");
    }

    /// A temporary name is unpredictable, so a symlink planted at any guessable name is
    /// never written through; and the file is created exclusively, so even a planted link
    /// at the very name chosen is refused rather than followed.
    #[cfg(unix)]
    #[test]
    fn planted_symlinks_are_never_followed() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, b"precious").unwrap();
        let path = dir.path().join("model.safetensors");
        for guess in [
            format!("model.safetensors.partial-{}", std::process::id()),
            ".model.safetensors.btf-tmp-0000000000000000".to_string(),
        ] {
            std::os::unix::fs::symlink(&victim, dir.path().join(guess)).unwrap();
        }
        write_atomic(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        assert_eq!(std::fs::read(&path).unwrap(), b"new");

        let planted = dir.path().join("planted");
        std::os::unix::fs::symlink(&victim, &planted).unwrap();
        let err = create_exclusive(&path, |_| {
            OpenOptions::new().write(true).create_new(true).open(&planted)
        })
        .unwrap_err();
        assert!(
            matches!(&err, Error::Io { source, .. } if source.kind() == std::io::ErrorKind::AlreadyExists),
            "{err}"
        );
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
    }

    #[test]
    fn temporaries_are_registered_removed_and_skipped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.bin");
        std::fs::write(dir.path().join("kept.bin"), b"x").unwrap();
        let mut seen = None;
        let err = write_atomic_with(&path, |w| {
            w.write_all(b"half")?;
            w.flush()?;
            let tmp = live().iter().find(|p| p.starts_with(dir.path())).cloned();
            let tmp = tmp.expect("registered while writing");
            assert!(is_temporary(&tmp) && tmp.exists(), "{}", tmp.display());
            assert_eq!(list_files(dir.path()).unwrap(), vec![dir.path().join("kept.bin")]);
            // What a signal handler does in the middle of a write (limited to this test's
            // folder: other tests write concurrently in this process).
            remove_where(|p| p.starts_with(dir.path()));
            seen = Some(tmp);
            Err(std::io::Error::other("interrupted"))
        });
        assert!(err.is_err());
        assert!(!seen.unwrap().exists());
        assert!(!path.exists());
        assert!(!live().iter().any(|p| p.starts_with(dir.path())));
    }

    #[test]
    fn temp_folder_replaces_the_target_only_when_committed() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("old.txt"), b"old").unwrap();
        let folder = TempFolder::new(&target).unwrap();
        std::fs::write(folder.path().join("new.txt"), b"new").unwrap();
        assert!(target.join("old.txt").exists(), "nothing replaced before commit");
        drop(folder);
        assert_eq!(list_files(&target).unwrap(), vec![target.join("old.txt")]);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "dropped folder removed");

        let folder = TempFolder::new(&target).unwrap();
        std::fs::write(folder.path().join("new.txt"), b"new").unwrap();
        folder.commit().unwrap();
        assert_eq!(list_files(&target).unwrap(), vec![target.join("new.txt")]);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "old folder removed");
    }
}
