//! Output: the one way smcbench writes files.
//!
//! - Every file is written to a temporary file `.NAME.tmp.PID` in the same directory (created
//!   with `O_EXCL`, so a planted link is never followed) and renamed into place, so an
//!   interrupted run leaves either the old file or the complete new one.
//! - **A target that exists and is not a regular file is refused** (a directory, FIFO,
//!   character or block device, socket): smcbench never writes *through* a device such as
//!   `/dev/null`, because it writes by renaming, which would replace the node. For `--out`
//!   itself this is bad input (exit 2, [`OutputDir::open`], [`claim_file`]); for a file
//!   inside an output directory that is in the way, an I/O failure (exit 1) before anything
//!   is written.
//! - An output directory is opened with [`OutputDir`]: it knows the command's inputs and
//!   refuses an output that *is* one of them (by file identity, device and inode, not by
//!   spelling); it holds an exclusive lock on the directory (never following a planted
//!   `.lock` link); it removes the temporaries of dead processes (`.NAME.tmp.PID`,
//!   `.staging-PID`); and on [`OutputDir::finish`] it removes the files of an earlier output
//!   set that this set did not write (the names it owns are a pattern list per command).

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::arg::Arg;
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
        check_in_the_way(target)?;
        let temp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
        // a file of this pid is left by an earlier process with the same pid (or planted):
        // removed, never followed (a symbolic link is removed, not its target)
        if fs::symlink_metadata(&temp).is_ok() {
            remove_any(&temp).map_err(|e| Error::io(&temp, e))?;
        }
        let file = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
            .map_err(|e| Error::io(&temp, e))?;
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
    let mut opts = fs::OpenOptions::new();
    opts.read(true).write(true).create(true).truncate(false);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // a planted symbolic link is not followed (the open fails with ELOOP), and a FIFO
        // does not block the open
        opts.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
    }
    let mut file = match opts.open(&path) {
        Ok(f) => f,
        Err(e) => {
            let link = fs::symlink_metadata(&path).is_ok_and(|m| m.file_type().is_symlink());
            return Err(if link {
                Error::input(format!(
                    "{}: is a symbolic link; smcbench never follows it (remove it)",
                    path.display()
                ))
            } else {
                Error::io(&path, e)
            });
        }
    };
    // only a regular file with one name is ours to truncate: a hard link to another file, a
    // FIFO or a device planted as the lock is refused
    let md = file.metadata().map_err(|e| Error::io(&path, e))?;
    if !md.is_file() || links(&md) > 1 {
        return Err(Error::input(format!(
            "{}: is {}, not the lock file smcbench makes (remove it)",
            path.display(),
            if md.is_file() {
                "a hard link to another file".to_string()
            } else {
                kind(&md.file_type()).to_string()
            }
        )));
    }
    match file.try_lock() {
        Ok(()) => {}
        Err(fs::TryLockError::WouldBlock) => {
            let mut who = String::new();
            let _ = io::Read::read_to_string(&mut file, &mut who);
            let who = who.trim();
            return Err(Error::argument(crate::message![
                format!(
                    "{}: in use by another smcbench ({}); wait for it to finish or choose another ",
                    dir.display(),
                    if who.is_empty() {
                        "holder not yet known"
                    } else {
                        who
                    }
                ),
                Arg::Out
            ]));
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

/// What a file type is, for messages (`a FIFO`).
fn kind(ft: &fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO";
        }
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    if ft.is_dir() {
        "a directory"
    } else if ft.is_file() {
        "a regular file"
    } else if ft.is_symlink() {
        "a symbolic link"
    } else {
        "not a regular file"
    }
}

#[cfg(unix)]
fn links(md: &fs::Metadata) -> u64 {
    std::os::unix::fs::MetadataExt::nlink(md)
}

#[cfg(not(unix))]
fn links(_: &fs::Metadata) -> u64 {
    1
}

/// A file's identity: device and inode on unix (the canonical path elsewhere), following
/// symbolic links; `None` when it does not exist.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileId(#[cfg(unix)] (u64, u64), #[cfg(not(unix))] PathBuf);

impl FileId {
    /// The identity of `path` (`None` when it does not exist).
    pub fn of(path: &Path) -> Option<Self> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            fs::metadata(path).ok().map(|m| Self((m.dev(), m.ino())))
        }
        #[cfg(not(unix))]
        {
            fs::canonicalize(path).ok().map(Self)
        }
    }
}

/// A file in `target`'s place that a write must not replace: anything but a regular file
/// (an I/O failure naming it, before anything is written).
fn check_in_the_way(target: &Path) -> Result<()> {
    match fs::metadata(target) {
        Ok(md) if !md.is_file() => Err(Error::io(
            target,
            format!(
                "is {}, not a regular file: nothing was replaced",
                kind(&md.file_type())
            ),
        )),
        _ => Ok(()),
    }
}

/// Removes a file, a link or a directory tree (never following a link).
fn remove_any(p: &Path) -> io::Result<()> {
    match fs::symlink_metadata(p) {
        Ok(md) if md.is_dir() => fs::remove_dir_all(p),
        Ok(_) => fs::remove_file(p),
        Err(e) => Err(e),
    }
}

/// Whether process `pid` is alive (`true` when it cannot be told: such a file is kept).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    #[cfg(target_os = "linux")]
    {
        Path::new("/proc").join(pid.to_string()).exists() || !Path::new("/proc/self").exists()
    }
    #[cfg(all(unix, not(target_os = "linux")))]
    {
        // `kill -0 PID` sends nothing: it succeeds when the process exists (or cannot be
        // signalled by us: then it also fails, and the file is kept only if it runs)
        std::process::Command::new("kill")
            .args(["-0", &pid.to_string()])
            .stderr(std::process::Stdio::null())
            .status()
            .map_or(true, |s| s.success())
    }
    #[cfg(not(unix))]
    {
        true
    }
}

/// The pid of a temporary smcbench writes (`.NAME.tmp.PID`, `.staging-PID`), if `name` is one.
fn temporary_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let pid = if let Some(p) = rest.strip_prefix("staging-") {
        p
    } else {
        let (_, p) = rest.rsplit_once(".tmp.")?;
        p
    };
    if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// Removes from `dir` the temporaries smcbench left when a process died before it could
/// (`.NAME.tmp.PID` files, `.staging-PID` directories) whose process is not alive; with
/// `only`, just the temporaries of that file name. Returns the names removed.
pub fn remove_stale_temporaries(dir: &Path, only: Option<&str>) -> Result<Vec<String>> {
    let mut removed = Vec::new();
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(removed),
        Err(e) => return Err(Error::io(dir, e)),
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = temporary_pid(&name) else {
            continue;
        };
        if only.is_some_and(|n| !name.starts_with(&format!(".{n}.tmp."))) || alive(pid) {
            continue;
        }
        let p = dir.join(&name);
        remove_any(&p)
            .map_err(|e| Error::io(&p, format!("cannot remove a stale temporary: {e}")))?;
        removed.push(name);
    }
    removed.sort();
    Ok(removed)
}

/// Whether `name` matches `pattern` (literal text with at most one `*`, any run of characters).
fn matches(pattern: &str, name: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == name,
        Some((pre, post)) => {
            name.len() >= pre.len() + post.len() && name.starts_with(pre) && name.ends_with(post)
        }
    }
}

/// The inputs' identities, with their spelling for messages.
fn identities(inputs: &[&Path]) -> Vec<(FileId, PathBuf)> {
    inputs
        .iter()
        .filter_map(|p| FileId::of(p).map(|id| (id, p.to_path_buf())))
        .collect()
}

/// Checks the single-file output `target` (`tuner --out FILE`) before it is written: it must
/// be absent or a regular file (bad input otherwise: a device, FIFO or directory is never
/// written through nor replaced) and none of `inputs` (by identity); the temporaries of
/// `target` left by dead processes are removed; a missing parent directory is made.
pub fn claim_file(target: &Path, inputs: &[&Path]) -> Result<()> {
    if let Ok(md) = fs::metadata(target) {
        if !md.is_file() {
            return Err(Error::input(format!(
                "{}: is {}, not a regular file; smcbench writes a complete file and renames \
                 it into place, so it never writes to a device, FIFO or directory (choose a file path)",
                target.display(),
                kind(&md.file_type())
            )));
        }
    }
    let id = FileId::of(target);
    if let Some((_, input)) = identities(inputs)
        .into_iter()
        .find(|(i, _)| Some(i) == id.as_ref())
    {
        return Err(Error::argument(crate::message![
            format!(
                "{}: is the input {}; writing there would replace it (choose another ",
                target.display(),
                input.display()
            ),
            Arg::Out,
            ")"
        ]));
    }
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    // `--out results/tuner.html` makes results/, as a directory output makes its directory
    fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    if let Some(name) = target.file_name() {
        remove_stale_temporaries(dir, Some(&name.to_string_lossy()))?;
    }
    Ok(())
}

/// An output directory of one command, open while the command writes into it (see the module
/// documentation): built with [`OutputDir::new`], then [`OutputDir::owns`],
/// [`OutputDir::inputs`], and [`OutputDir::open`]ed.
#[derive(Debug)]
pub struct OutputDir {
    dir: PathBuf,
    owns: &'static [&'static str],
    inputs: Vec<PathBuf>,
    holder_lock: bool,
    /// The owned files found on open, with their identity then.
    earlier: Vec<(String, FileId)>,
    kept: Vec<String>,
    _lock: Option<DirLock>,
    _dir_lock: Option<File>,
}

impl OutputDir {
    /// The output directory `dir`, not open yet.
    pub fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
            owns: &[],
            inputs: Vec::new(),
            holder_lock: false,
            earlier: Vec::new(),
            kept: Vec::new(),
            _lock: None,
            _dir_lock: None,
        }
    }

    /// The names the command writes (`trace-*.csv`: one `*` matches any run of characters):
    /// on [`OutputDir::finish`], those of an earlier set that this one did not write are
    /// removed.
    pub fn owns(mut self, patterns: &'static [&'static str]) -> Self {
        self.owns = patterns;
        self
    }

    /// The files (or directories) the command reads: an output that is one of them is
    /// refused.
    pub fn inputs<P: AsRef<Path>>(mut self, inputs: impl IntoIterator<Item = P>) -> Self {
        self.inputs
            .extend(inputs.into_iter().map(|p| p.as_ref().to_path_buf()));
        self
    }

    /// Lock with the `DIR/.lock` file naming the holder ([`lock_dir`]) rather than a lock on
    /// the directory itself (which leaves no file behind).
    pub fn holder_lock(mut self) -> Self {
        self.holder_lock = true;
        self
    }

    /// Checks the directory (bad input when it exists and is not a directory, or is one of
    /// the inputs, or holds an input under a name the command writes), creates it, locks it
    /// and removes the temporaries of dead processes.
    pub fn open(mut self) -> Result<Self> {
        let dir = &self.dir;
        if let Ok(md) = fs::metadata(dir) {
            if !md.is_dir() {
                return Err(Error::argument(crate::message![
                    format!(
                        "{}: is {}, not a directory (choose another ",
                        dir.display(),
                        kind(&md.file_type())
                    ),
                    Arg::Out,
                    ")"
                ]));
            }
        }
        let inputs: Vec<&Path> = self.inputs.iter().map(PathBuf::as_path).collect();
        let ids = identities(&inputs);
        let dir_id = FileId::of(dir);
        if let Some((_, input)) = ids.iter().find(|(i, _)| Some(i) == dir_id.as_ref()) {
            return Err(Error::argument(crate::message![
                format!(
                    "{}: is the input {}; the output would replace it (choose another ",
                    dir.display(),
                    input.display()
                ),
                Arg::Out,
                ")"
            ]));
        }
        // the owned files there now, checked against the inputs before anything is created
        // (a set another process completes meanwhile only replaces files: they no longer
        // match their identity here and are not removed on finish)
        let mut earlier = Vec::new();
        let entries = match fs::read_dir(dir) {
            Ok(e) => Some(e),
            Err(e) if e.kind() == io::ErrorKind::NotFound => None,
            Err(e) => return Err(Error::io(dir, e)),
        };
        for e in entries.into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if !self.owns.iter().any(|p| matches(p, &name)) {
                continue;
            }
            let p = dir.join(&name);
            let Some(id) = FileId::of(&p) else {
                continue;
            };
            if let Some((_, input)) = ids.iter().find(|(i, _)| *i == id) {
                return Err(Error::argument(crate::message![
                    format!(
                        "{}: is the input {}; the output would replace it (choose another ",
                        p.display(),
                        input.display()
                    ),
                    Arg::Out,
                    ")"
                ]));
            }
            earlier.push((name, id));
        }
        earlier.sort_by(|a, b| a.0.cmp(&b.0));
        self.earlier = earlier;
        ensure_dir(dir)?;
        if self.holder_lock {
            self._lock = Some(lock_dir(dir)?);
        } else {
            self._dir_lock = lock_directory(dir)?;
        }
        remove_stale_temporaries(dir, None)?;
        Ok(self)
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// `DIR/name`.
    pub fn join(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Marks `name` as part of this set although it was not rewritten (a file appended to in
    /// place, such as a resumed sweep's `results.csv`).
    pub fn keep(&mut self, name: &str) {
        self.kept.push(name.to_string());
    }

    /// The set is complete: removes the owned files of an earlier set that this one did not
    /// write (every write renames a new file into place, so a file still the one found on
    /// open was not written), and returns their names.
    pub fn finish(self) -> Result<Vec<String>> {
        let mut removed = Vec::new();
        for (name, id) in &self.earlier {
            if self.kept.contains(name) {
                continue;
            }
            let p = self.dir.join(name);
            if FileId::of(&p).as_ref() == Some(id) {
                fs::remove_file(&p)
                    .map_err(|e| Error::io(&p, format!("cannot remove a stale output: {e}")))?;
                removed.push(name.clone());
            }
        }
        Ok(removed)
    }
}

/// An exclusive lock on the directory itself (unix: `flock` on the directory), or `None`
/// where directories cannot be opened as files.
fn lock_directory(dir: &Path) -> Result<Option<File>> {
    #[cfg(unix)]
    {
        let f = File::open(dir).map_err(|e| Error::io(dir, e))?;
        match f.try_lock() {
            Ok(()) => Ok(Some(f)),
            Err(fs::TryLockError::WouldBlock) => Err(Error::argument(crate::message![
                format!(
                    "{}: in use by another smcbench; wait for it to finish or choose another ",
                    dir.display()
                ),
                Arg::Out
            ])),
            Err(fs::TryLockError::Error(e)) => Err(Error::io(dir, format!("cannot lock: {e}"))),
        }
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(None)
    }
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
            match fs::metadata(&target) {
                Ok(md) if md.is_dir() => {
                    return Err(Error::io(
                        &target,
                        "is a directory, not a file: nothing was replaced",
                    ))
                }
                _ => check_in_the_way(&target)?,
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

    /// A pid that is not running: a child that has exited and was reaped.
    #[cfg(unix)]
    fn dead_pid() -> u32 {
        let mut c = std::process::Command::new("true").spawn().unwrap();
        let pid = c.id();
        c.wait().unwrap();
        pid
    }

    #[cfg(unix)]
    fn mkfifo(p: &Path) {
        let ok = std::process::Command::new("mkfifo")
            .arg(p)
            .status()
            .unwrap();
        assert!(ok.success());
    }

    #[test]
    fn an_output_that_is_an_input_is_refused_by_identity_not_spelling() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("out");
        fs::create_dir(&out).unwrap();
        fs::write(out.join("summary.json"), b"the input").unwrap();
        // the input spelled another way: through a parent hop
        let spelled = d.path().join("out/../out/summary.json");
        let e = OutputDir::new(&out)
            .owns(&["summary.json"])
            .inputs([&spelled])
            .open()
            .unwrap_err();
        assert!(
            e.is_bad_input() && e.to_string().contains("is the input"),
            "{e}"
        );
        assert_eq!(fs::read(out.join("summary.json")).unwrap(), b"the input");
        // the directory itself is an input (merge a b --out a)
        let e = OutputDir::new(&out)
            .inputs([d.path().join("./out")])
            .open()
            .unwrap_err();
        assert!(e.to_string().contains("is the input"), "{e}");
        // an input in the directory under a name the command does not write is no conflict
        OutputDir::new(&out)
            .owns(&["report.html"])
            .inputs([&spelled])
            .open()
            .unwrap()
            .finish()
            .unwrap();
        // a single file (tuner --scenario s.toml --out s.toml), also through a hard link
        let s = d.path().join("s.toml");
        fs::write(&s, b"[plant]\n").unwrap();
        let e = claim_file(&d.path().join("./s.toml"), &[&s]).unwrap_err();
        assert!(
            e.is_bad_input() && e.to_string().contains("is the input"),
            "{e}"
        );
        #[cfg(unix)]
        {
            let hard = d.path().join("hard.toml");
            fs::hard_link(&s, &hard).unwrap();
            assert!(claim_file(&hard, &[&s]).is_err());
        }
        assert_eq!(fs::read(&s).unwrap(), b"[plant]\n");
        // a new file, or one that is not an input, is fine
        claim_file(&d.path().join("t.html"), &[&s]).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_target_that_is_not_a_regular_file_is_refused_and_left_as_it_is() {
        use std::os::unix::fs::FileTypeExt;
        let d = tempfile::tempdir().unwrap();
        let fifo = d.path().join("fifo");
        mkfifo(&fifo);
        for (target, what) in [
            (fifo.as_path(), "a FIFO"),
            (Path::new("/dev/null"), "a character device"),
            (d.path(), "a directory"),
        ] {
            let e = claim_file(target, &[]).unwrap_err();
            assert!(e.is_bad_input() && e.to_string().contains(what), "{e}");
        }
        assert!(fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
        // --out DIR that is a FIFO or a file
        let e = OutputDir::new(&fifo).open().unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains("a FIFO"), "{e}");
        let file = d.path().join("file");
        fs::write(&file, b"x").unwrap();
        let e = OutputDir::new(&file).open().unwrap_err();
        assert!(
            e.to_string().contains("a regular file, not a directory"),
            "{e}"
        );
        // a FIFO in an output directory where a file goes: refused before anything is
        // written, by every writer (single files and staged sets)
        let e = write_atomic(&fifo, b"x").unwrap_err();
        assert!(!e.is_bad_input() && e.to_string().contains("a FIFO"), "{e}");
        let mut st = Staged::new(d.path()).unwrap();
        st.write("ok.txt", b"x").unwrap();
        st.write("fifo", b"x").unwrap();
        let e = st.commit().unwrap_err();
        assert!(e.to_string().contains("a FIFO"), "{e}");
        assert!(!d.path().join("ok.txt").exists(), "nothing was replaced");
        assert!(fs::metadata(&fifo).unwrap().file_type().is_fifo());
        let left: Vec<String> = fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect();
        assert!(left.is_empty(), "temporaries left: {left:?}");
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_lock_link_hard_link_or_fifo_is_not_followed() {
        let d = tempfile::tempdir().unwrap();
        let victim = d.path().join("victim");
        fs::write(&victim, b"precious").unwrap();
        for plant in ["symlink", "hard link", "fifo", "dangling symlink"] {
            let out = d.path().join(plant.replace(' ', "-"));
            fs::create_dir(&out).unwrap();
            let lock = out.join(".lock");
            match plant {
                "symlink" => std::os::unix::fs::symlink(&victim, &lock).unwrap(),
                "hard link" => fs::hard_link(&victim, &lock).unwrap(),
                "fifo" => mkfifo(&lock),
                _ => std::os::unix::fs::symlink(d.path().join("absent"), &lock).unwrap(),
            }
            let e = lock_dir(&out).unwrap_err();
            assert!(e.is_bad_input(), "{plant}: {e}");
            assert!(e.to_string().contains(".lock"), "{plant}: {e}");
            let e = OutputDir::new(&out).holder_lock().open().unwrap_err();
            assert!(e.to_string().contains(".lock"), "{plant}: {e}");
            assert_eq!(fs::read(&victim).unwrap(), b"precious", "{plant}");
            assert!(
                !d.path().join("absent").exists(),
                "{plant}: created through the link"
            );
        }
        // the lock itself still works, and excludes a second holder
        let out = d.path().join("fine");
        let held = OutputDir::new(&out).holder_lock().open().unwrap();
        let e = lock_dir(&out).unwrap_err();
        assert!(
            e.to_string().contains("in use by another smcbench (pid"),
            "{e}"
        );
        drop(held);
        let held = OutputDir::new(&out).open().unwrap();
        let e = OutputDir::new(&out).open().unwrap_err();
        assert!(e.to_string().contains("in use by another smcbench"), "{e}");
        drop(held);
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_temporary_link_is_not_followed() {
        let d = tempfile::tempdir().unwrap();
        let victim = d.path().join("victim");
        fs::write(&victim, b"precious").unwrap();
        let temp = d.path().join(format!(".a.txt.tmp.{}", std::process::id()));
        std::os::unix::fs::symlink(&victim, &temp).unwrap();
        write_atomic(&d.path().join("a.txt"), b"new").unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
        assert_eq!(fs::read(d.path().join("a.txt")).unwrap(), b"new");
        assert!(fs::symlink_metadata(&temp).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn temporaries_of_dead_processes_go_on_open_and_those_of_live_ones_stay() {
        let d = tempfile::tempdir().unwrap();
        let dead = dead_pid();
        let names = [
            format!(".manifest.json.tmp.{dead}"),
            format!(".results.csv.tmp.{dead}"),
            format!(".summary.json.tmp.{dead}"),
        ];
        for n in &names {
            fs::write(d.path().join(n), b"partial").unwrap();
        }
        fs::create_dir(d.path().join(format!(".staging-{dead}"))).unwrap();
        fs::write(d.path().join(format!(".staging-{dead}/x.svg")), b"<").unwrap();
        // pid 1 is alive; our own pid is alive; not our pattern; a user's hidden file
        let live = [
            ".results.csv.tmp.1".to_string(),
            format!(".a.tmp.{}", std::process::id()),
            format!(".a.tmp.{dead}x"),
            ".notes".to_string(),
        ];
        for n in &live {
            fs::write(d.path().join(n), b"keep").unwrap();
        }
        let out = OutputDir::new(d.path()).open().unwrap();
        for n in names.iter().chain([&format!(".staging-{dead}")]) {
            assert!(fs::symlink_metadata(d.path().join(n)).is_err(), "{n} left");
        }
        for n in &live {
            assert!(d.path().join(n).exists(), "{n} removed");
        }
        drop(out);
        // the single-file output removes only its own name's temporaries
        fs::write(d.path().join(format!(".t.html.tmp.{dead}")), b"p").unwrap();
        fs::write(d.path().join(format!(".u.html.tmp.{dead}")), b"p").unwrap();
        claim_file(&d.path().join("t.html"), &[]).unwrap();
        assert!(!d.path().join(format!(".t.html.tmp.{dead}")).exists());
        assert!(d.path().join(format!(".u.html.tmp.{dead}")).exists());
    }

    #[test]
    fn the_files_of_an_earlier_set_that_this_one_did_not_write_are_removed() {
        const OWNS: &[&str] = &["summary.json", "trace-*.csv", "fit*-position.svg"];
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        for n in [
            "summary.json",
            "trace-tsm.csv",
            "trace-es-sosmc.csv",
            "trace-pd.csv",
            "fit1-position.svg",
            "fit2-position.svg",
            "notes.txt",
            "trace.csv.bak",
        ] {
            fs::write(dir.join(n), b"earlier").unwrap();
        }
        let out = OutputDir::new(dir).owns(OWNS).open().unwrap();
        for n in ["summary.json", "trace-tsm.csv", "trace-es-sosmc.csv"] {
            write_atomic(&out.join(n), b"new").unwrap();
        }
        let mut st = Staged::new(out.path()).unwrap();
        st.write("fit1-position.svg", b"new").unwrap();
        st.commit().unwrap();
        assert!(
            dir.join("trace-pd.csv").exists(),
            "nothing goes before the set is complete"
        );
        let removed = out.finish().unwrap();
        assert_eq!(removed, ["fit2-position.svg", "trace-pd.csv"]);
        let mut left: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            [
                "fit1-position.svg",
                "notes.txt",
                "summary.json",
                "trace-es-sosmc.csv",
                "trace-tsm.csv",
                "trace.csv.bak"
            ]
        );
        // a file kept in place (appended to) is part of the set
        let mut out = OutputDir::new(dir).owns(OWNS).open().unwrap();
        out.keep("summary.json");
        assert_eq!(
            out.finish().unwrap().len(),
            3,
            "the unwritten traces and fit go"
        );
        assert!(dir.join("summary.json").exists());
    }

    #[test]
    fn patterns_and_temporary_names() {
        assert!(matches("trace-*.csv", "trace-pd.csv"));
        assert!(!matches("trace-*.csv", "trace.csv"));
        assert!(matches("summary.json", "summary.json"));
        assert!(!matches("fit*-position.svg", "fit-residual-spectrum.svg"));
        assert_eq!(temporary_pid(".results.csv.tmp.123"), Some(123));
        assert_eq!(temporary_pid(".staging-77"), Some(77));
        assert_eq!(temporary_pid(".a.tmp."), None);
        assert_eq!(temporary_pid("a.tmp.1"), None);
        assert_eq!(temporary_pid(".a.tmp.1x"), None);
    }
}
