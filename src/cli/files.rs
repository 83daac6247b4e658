//! Writing results whole or not at all, without ever destroying a file the user did not ask
//! to replace.
//!
//! One rule for every writer:
//! - a symbolic link is followed, and its target is written (the link stays);
//! - a file is written into a temporary file beside its target, synced, and renamed over it
//!   (so other hard links to the old file keep the old contents); an existing target keeps its
//!   permissions;
//! - a report directory replaces only an empty directory or an earlier report (recognised by
//!   its manifest, every file of which it lists); anything else is refused;
//! - a temporary file or directory is removed on SIGINT, SIGTERM or SIGHUP, and the next write
//!   to the same target removes what a killed run (SIGKILL) left behind. Each temporary is
//!   locked while its run lives, so a concurrent run's temporaries are never touched.

use std::fs::{self, File, Permissions};
use std::io::{self, BufWriter, Write};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, Once};

use super::CliError;

/// Temporaries of this process, removed if it is interrupted.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static HANDLER: Once = Once::new();

/// The name every temporary of `target` starts with: `.NAME.biovib-`.
fn temp_prefix(name: &str) -> String {
    format!(".{name}.biovib-")
}

/// Removes the temporaries of this process and ends it as the signal would have.
fn install_signal_handler() {
    HANDLER.call_once(|| {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return;
        };
        std::thread::spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let paths = PENDING
                    .lock()
                    .map(|p| p.clone())
                    .unwrap_or_else(|e| e.into_inner().clone());
                for p in paths {
                    remove_any(&p);
                }
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        });
    });
}

fn remove_any(p: &Path) {
    match fs::symlink_metadata(p) {
        Ok(m) if m.is_dir() => {
            let _ = fs::remove_dir_all(p);
        }
        Ok(_) => {
            let _ = fs::remove_file(p);
        }
        Err(_) => {}
    }
}

/// Creates a temporary with `make` and registers its path for removal on a signal, with the
/// registry locked throughout: a signal arriving between the creation and the registration
/// waits for the registration (the handler takes the same lock), so nothing escapes it.
fn create_registered<T>(
    make: impl FnOnce() -> io::Result<T>,
    path_of: impl Fn(&T) -> &Path,
) -> io::Result<T> {
    install_signal_handler();
    let mut pending = PENDING.lock().unwrap_or_else(|e| e.into_inner());
    let made = make()?;
    pending.push(path_of(&made).to_path_buf());
    Ok(made)
}

fn unregister(p: &Path) {
    if let Ok(mut v) = PENDING.lock() {
        v.retain(|x| x != p);
    }
}

/// Where a write to `path` lands: symbolic links followed (a dangling one to the file it
/// names).
pub fn resolve(path: &Path) -> io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = fs::read_link(&p)?;
                p = match p.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(io::Error::other("too many levels of symbolic links"))
}

/// The directory a path's file lives in (`.` for a bare name).
fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Removes what killed runs left beside `target`: temporaries whose lock nobody holds.
fn sweep_stale(dir: &Path, name: &str) {
    let prefix = temp_prefix(name);
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(n) = file_name.to_str() else {
            continue;
        };
        if !n.starts_with(&prefix) {
            continue;
        }
        let path = entry.path();
        let lock_file = match entry.file_type() {
            Ok(t) if t.is_dir() => path.join(LOCK_NAME),
            Ok(t) if t.is_file() => path.clone(),
            _ => continue,
        };
        // A live run holds the lock; a killed one released it with its process.
        let stale = match File::open(&lock_file) {
            Ok(f) => f.try_lock().is_ok(),
            // A directory without its lock file is a half-made temporary.
            Err(_) => true,
        };
        if stale {
            remove_any(&path);
        }
    }
}

/// A file being written: bytes go to a locked temporary beside the target, which replaces the
/// target only on [`AtomicFile::commit`]. Dropped without committing, it leaves no trace.
pub struct AtomicFile {
    target: PathBuf,
    flag: &'static str,
    writer: Option<BufWriter<tempfile::NamedTempFile>>,
}

impl AtomicFile {
    /// Starts writing `path` for the option `flag` (named in errors).
    pub fn create(flag: &'static str, path: &Path) -> Result<AtomicFile, CliError> {
        let usage = |msg: String| CliError::Usage(format!("{flag}: {}: {msg}", path.display()));
        let target = resolve(path).map_err(|e| usage(e.to_string()))?;
        match fs::metadata(&target) {
            Ok(m) if !m.is_file() => {
                return Err(usage(
                    "exists and is not a regular file; it is never replaced".into(),
                ));
            }
            _ => {}
        }
        let name = target
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| usage("is not a file name".into()))?
            .to_string();
        let dir = parent_of(&target);
        if !dir.is_dir() {
            return Err(usage(format!(
                "the directory {} does not exist",
                dir.display()
            )));
        }
        sweep_stale(&dir, &name);
        let existing = fs::metadata(&target).ok().map(|m| m.permissions());
        let temp = create_registered(
            || {
                tempfile::Builder::new()
                    .prefix(&temp_prefix(&name))
                    .suffix(".tmp")
                    .permissions(Permissions::from_mode(0o666))
                    .tempfile_in(&dir)
            },
            |t| t.path(),
        )
        .map_err(|e| usage(format!("cannot write into {}: {e}", dir.display())))?;
        // Held until the process ends: a concurrent sweep leaves this file alone.
        let _ = temp.as_file().try_lock();
        if let Some(perm) = existing {
            // The replacement keeps the target's permissions (its mode bits, not the umask's).
            let _ = temp.as_file().set_permissions(perm);
        }
        Ok(AtomicFile {
            target,
            flag,
            writer: Some(BufWriter::with_capacity(1 << 16, temp)),
        })
    }

    /// Where the bytes go.
    pub fn writer(&mut self) -> &mut dyn Write {
        self.writer.as_mut().expect("not committed")
    }

    /// Syncs the temporary and renames it over the target.
    pub fn commit(mut self) -> Result<(), CliError> {
        let writer = self.writer.take().expect("committed once");
        let fail = |e: String| {
            CliError::Failed(format!(
                "{}: cannot write {}: {e}",
                self.flag,
                self.target.display()
            ))
        };
        let temp = writer
            .into_inner()
            .map_err(|e| fail(e.error().to_string()))?;
        temp.as_file().sync_all().map_err(|e| fail(e.to_string()))?;
        let temp_path = temp.path().to_path_buf();
        let result = temp.persist(&self.target);
        unregister(&temp_path);
        result.map_err(|e| fail(e.error.to_string()))?;
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // NamedTempFile removes itself when dropped.
        if let Some(w) = self.writer.take()
            && let Ok(temp) = w.into_inner()
        {
            unregister(temp.path());
        }
    }
}

/// Writes `bytes` to `path` whole or not at all (see [`AtomicFile`]).
pub fn write_whole(flag: &'static str, path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let mut f = AtomicFile::create(flag, path)?;
    f.writer()
        .write_all(bytes)
        .map_err(|e| CliError::Failed(format!("{flag}: cannot write {}: {e}", path.display())))?;
    f.commit()
}

/// The file that marks a directory as a biovib report and lists its files.
pub const MANIFEST: &str = "biovib-report.json";
/// The lock file of a temporary directory.
const LOCK_NAME: &str = ".biovib-lock";

/// A report directory being written: files go into a locked temporary directory beside the
/// target, which replaces the target only on [`AtomicDir::commit`].
pub struct AtomicDir {
    target: PathBuf,
    temp: Option<tempfile::TempDir>,
    _lock: File,
    files: Vec<String>,
}

impl AtomicDir {
    /// Starts writing the report directory `path` for the option `flag`, creating missing
    /// parent directories. Refuses (changing nothing) when `path` is not a directory, or is a
    /// non-empty directory that is not an earlier report.
    pub fn create(flag: &'static str, path: &Path) -> Result<AtomicDir, CliError> {
        let usage = |msg: String| CliError::Usage(format!("{flag}: {}: {msg}", path.display()));
        let target = resolve(path).map_err(|e| usage(e.to_string()))?;
        if let Ok(m) = fs::metadata(&target) {
            if !m.is_dir() {
                return Err(usage(
                    "exists and is not a directory; it is never replaced".into(),
                ));
            }
            check_replaceable(&target).map_err(usage)?;
        }
        let name = target
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| usage("is not a directory name".into()))?
            .to_string();
        let dir = parent_of(&target);
        fs::create_dir_all(&dir).map_err(|e| {
            CliError::Failed(format!("{flag}: cannot create {}: {e}", dir.display()))
        })?;
        sweep_stale(&dir, &name);
        let temp = create_registered(
            || {
                tempfile::Builder::new()
                    .prefix(&temp_prefix(&name))
                    .tempdir_in(&dir)
            },
            |t| t.path(),
        )
        .map_err(|e| {
            CliError::Failed(format!("{flag}: cannot write into {}: {e}", dir.display()))
        })?;
        let lock = File::create(temp.path().join(LOCK_NAME)).map_err(|e| {
            CliError::Failed(format!("{flag}: cannot write into {}: {e}", dir.display()))
        })?;
        let _ = lock.try_lock();
        Ok(AtomicDir {
            target,
            temp: Some(temp),
            _lock: lock,
            files: Vec::new(),
        })
    }

    /// Writes one file of the report.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<(), CliError> {
        // Only plain names inside the directory: nothing is ever written beside it.
        let plain = std::path::Path::new(name)
            .file_name()
            .is_some_and(|f| f == std::ffi::OsStr::new(name));
        if !plain || name.starts_with('.') {
            return Err(CliError::Failed(format!(
                "internal error: '{name}' is not a file name inside {}",
                self.target.display()
            )));
        }
        let dir = self.temp.as_ref().expect("not committed").path();
        fs::write(dir.join(name), bytes).map_err(|e| {
            CliError::Failed(format!(
                "cannot write {}: {e}",
                self.target.join(name).display()
            ))
        })?;
        self.files.push(name.to_string());
        Ok(())
    }

    /// Writes the manifest and puts the directory in place of the target.
    pub fn commit(mut self) -> Result<(), CliError> {
        let temp = self.temp.take().expect("committed once");
        let fail =
            |e: String| CliError::Failed(format!("cannot write {}: {e}", self.target.display()));
        let manifest = serde_json::json!({
            "generator": "biovib",
            "version": env!("CARGO_PKG_VERSION"),
            "files": self.files,
        });
        let text = serde_json::to_string_pretty(&manifest).map_err(|e| fail(e.to_string()))?;
        fs::write(temp.path().join(MANIFEST), text).map_err(|e| fail(e.to_string()))?;
        let _ = fs::remove_file(temp.path().join(LOCK_NAME));
        let temp_path = temp.keep();
        let result = swap_into_place(&temp_path, &self.target);
        unregister(&temp_path);
        if let Err(e) = result {
            remove_any(&temp_path);
            return Err(fail(e.to_string()));
        }
        Ok(())
    }
}

impl Drop for AtomicDir {
    fn drop(&mut self) {
        if let Some(temp) = self.temp.take() {
            unregister(temp.path());
        }
    }
}

/// Whether `dir` may be replaced by a new report: it is empty, or it is a report whose manifest
/// lists every file in it. The message says why not.
fn check_replaceable(dir: &Path) -> Result<(), String> {
    let entries: Vec<String> = fs::read_dir(dir)
        .map_err(|e| e.to_string())?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    if entries.is_empty() {
        return Ok(());
    }
    let Ok(text) = fs::read_to_string(dir.join(MANIFEST)) else {
        return Err(format!(
            "is a directory that is not a biovib report (no {MANIFEST}); choose another --out or remove it"
        ));
    };
    let listed: Vec<String> = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v["files"].as_array().cloned())
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let foreign: Vec<&String> = entries
        .iter()
        .filter(|e| *e != MANIFEST && !listed.contains(e))
        .collect();
    if !foreign.is_empty() {
        let names: Vec<&str> = foreign.iter().take(3).map(|s| s.as_str()).collect();
        return Err(format!(
            "holds files that are not part of the report ({}{}); it is not replaced",
            names.join(", "),
            if foreign.len() > 3 { ", …" } else { "" }
        ));
    }
    Ok(())
}

/// Puts the directory `from` at `to`: exchanged atomically with an existing `to` (which is
/// then removed), or renamed when there is none.
fn swap_into_place(from: &Path, to: &Path) -> io::Result<()> {
    if fs::symlink_metadata(to).is_err() {
        return fs::rename(from, to);
    }
    if let Ok(meta) = fs::metadata(to) {
        // The new report keeps the old one's permissions.
        let _ = fs::set_permissions(from, meta.permissions());
    }
    let exchanged = rustix::fs::renameat_with(
        rustix::fs::CWD,
        from,
        rustix::fs::CWD,
        to,
        rustix::fs::RenameFlags::EXCHANGE,
    );
    match exchanged {
        // `from` now holds the old report.
        Ok(()) => fs::remove_dir_all(from),
        // A file system without the exchange: move the old report aside first.
        Err(rustix::io::Errno::INVAL | rustix::io::Errno::NOSYS | rustix::io::Errno::OPNOTSUPP) => {
            let mut aside = from.as_os_str().to_owned();
            aside.push(".old");
            let aside = PathBuf::from(aside);
            fs::rename(to, &aside)?;
            if let Err(e) = fs::rename(from, to) {
                let _ = fs::rename(&aside, to);
                return Err(e);
            }
            fs::remove_dir_all(aside)
        }
        Err(e) => Err(io::Error::from(e)),
    }
}
