//! Atomic output: every file is written to a temporary file in the same directory and renamed
//! into place, so an interrupted run leaves either the old file or the complete new one.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A file being written; it appears under its name only on [`AtomicFile::commit`], and the
/// temporary file is removed if it is dropped before.
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `target` (through a hidden temporary file beside it).
    pub fn create(target: &Path) -> Result<Self> {
        let dir = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let temp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
        let file = File::create(&temp).map_err(|e| Error::io(&temp, e))?;
        Ok(Self {
            target: target.to_path_buf(),
            temp,
            writer: Some(BufWriter::with_capacity(1 << 16, file)),
        })
    }

    /// The file this becomes.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(mut self) -> Result<()> {
        let Some(w) = self.writer.take() else {
            return Err(Error::io(&self.target, "already committed"));
        };
        let result = w
            .into_inner()
            .map_err(|e| Error::io(&self.target, e.into_error()))
            .and_then(|file| file.sync_all().map_err(|e| Error::io(&self.target, e)))
            .and_then(|()| {
                fs::rename(&self.temp, &self.target).map_err(|e| Error::io(&self.target, e))
            });
        if result.is_err() {
            let _ = fs::remove_file(&self.temp);
        }
        result
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self.writer.as_mut() {
            Some(w) => w.write(buf),
            None => Err(io::Error::other("the file was committed")),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self.writer.as_mut() {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = fs::remove_file(&self.temp);
        }
    }
}

/// Writes `bytes` to `target` atomically.
pub fn write_atomic(target: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = AtomicFile::create(target)?;
    f.write_all(bytes).map_err(|e| Error::io(target, e))?;
    f.commit()
}

/// Creates the output directory (and parents).
pub fn ensure_dir(dir: &Path) -> Result<()> {
    // `--out` naming a file (or a path through one): say so, not the OS's "File exists"
    if let Some(file) = dir.ancestors().find(|a| a.exists() && !a.is_dir()) {
        return Err(Error::io(
            dir,
            format!(
                "cannot create the output directory: {} exists and is not a directory",
                file.display()
            ),
        ));
    }
    fs::create_dir_all(dir)
        .map_err(|e| Error::io(dir, format!("cannot create the output directory: {e}")))
}

/// An exclusive lock on an output directory (on its `.lock` file), held until dropped; the
/// operating system releases it when the process ends, however it ends.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
}

/// The lock file's text: who holds the lock.
fn holder() -> String {
    let host = fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .or_else(|| std::env::var("COMPUTERNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown host".into());
    let since = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    format!(
        "pid {} on {host}, since {}",
        std::process::id(),
        utc_text(since)
    )
}

/// `secs` since 1970 as `YYYY-MM-DDTHH:MM:SSZ` (the proleptic Gregorian calendar).
fn utc_text(secs: u64) -> String {
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // days to civil date (H. Hinnant's algorithm, era of 400 years)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + (m <= 2) as i64;
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// Takes the exclusive lock of output directory `dir` (its `DIR/.lock` file, which then names
/// the holder: pid, host and start time). When another process holds it, this fails at once
/// (bad input: exit 2) naming the holder.
pub fn lock_dir(dir: &Path) -> Result<DirLock> {
    let path = dir.join(".lock");
    let mut file = fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(fs::TryLockError::WouldBlock) => {
            let mut who = String::new();
            let _ = io::Read::read_to_string(&mut file, &mut who);
            let who = who.trim();
            return Err(Error::input(format!(
                "{}: in use by another smcbench ({}); wait for it to finish or choose another --out",
                dir.display(),
                if who.is_empty() {
                    "holder not yet known"
                } else {
                    who
                }
            )));
        }
        Err(fs::TryLockError::Error(e)) => {
            return Err(Error::io(&path, format!("cannot lock: {e}")))
        }
    }
    file.set_len(0).map_err(|e| Error::io(&path, e))?;
    file.write_all(format!("{}\n", holder()).as_bytes())
        .map_err(|e| Error::io(&path, e))?;
    Ok(DirLock { _file: file })
}

/// Files written together: each goes first into a staging directory `DIR/.staging-<pid>`,
/// and only when every one is written are they renamed into `DIR` (the targets checked
/// first, so a target that cannot be replaced, e.g. a directory, fails before any file is
/// replaced). The staging directory is removed in any case. The window that remains: a
/// rename that fails after the checks (or a crash during the renames, a few system calls)
/// leaves some files new and some old.
pub struct Staged {
    dir: PathBuf,
    staging: PathBuf,
    names: Vec<String>,
}

impl Staged {
    /// Starts staging files for `dir` (created when absent).
    pub fn new(dir: &Path) -> Result<Self> {
        ensure_dir(dir)?;
        let staging = dir.join(format!(".staging-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
        }
        fs::create_dir(&staging).map_err(|e| Error::io(&staging, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            staging,
            names: Vec::new(),
        })
    }

    /// Where to write `name` (a file name); it goes to `DIR/name` on [`Staged::commit`].
    pub fn path(&mut self, name: &str) -> PathBuf {
        self.names.push(name.to_string());
        self.staging.join(name)
    }

    /// Writes `name` with `bytes` into the staging directory.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        let p = self.path(name);
        fs::write(&p, bytes).map_err(|e| Error::io(&self.dir.join(name), e))
    }

    /// Checks every target, then renames every staged file into place (in the order
    /// staged), and removes the staging directory.
    pub fn commit(self) -> Result<()> {
        for n in &self.names {
            let target = self.dir.join(n);
            match fs::symlink_metadata(&target) {
                Ok(md) if md.is_dir() => {
                    return Err(Error::io(
                        &target,
                        "is a directory, not a file: nothing was replaced",
                    ))
                }
                _ => {}
            }
            let staged = self.staging.join(n);
            if !staged.is_file() {
                return Err(Error::io(&staged, "was not written: nothing was replaced"));
            }
        }
        for n in &self.names {
            fs::rename(self.staging.join(n), self.dir.join(n))
                .map_err(|e| Error::io(&self.dir.join(n), e))?;
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.staging);
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn an_out_that_is_a_file_is_named_as_not_a_directory() {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("f");
        fs::write(&f, b"x").unwrap();
        for out in [f.clone(), f.join("sub")] {
            let e = ensure_dir(&out).unwrap_err().to_string();
            assert!(
                e.contains(&format!("{} exists and is not a directory", f.display())),
                "{e}"
            );
            assert!(!e.contains("File exists"), "{e}");
        }
        assert!(ensure_dir(&d.path().join("new/dir")).is_ok());
    }

    use super::*;

    #[test]
    fn uncommitted_file_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a.txt");
        {
            let mut f = AtomicFile::create(&target).unwrap();
            f.write_all(b"partial").unwrap();
        }
        assert!(!target.exists());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
        write_atomic(&target, b"done").unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"done");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_failed_rename_leaves_no_temporary_file() {
        // the target is a directory: the rename fails, and the temporary file goes
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("trace.csv");
        fs::create_dir(&target).unwrap();
        let e = write_atomic(&target, b"x").unwrap_err();
        assert!(e.to_string().contains("trace.csv"), "{e}");
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "only the directory remains");
    }
}
