//! Every file the coordinator writes goes through here: the run report
//! (`--report`), a plan or trials or study report as JSON (`--json`), the
//! trajectory recording (`--record`, streamed: [`Stream`]), figures
//! (`--figure`), the study's drawings and answers, the poses saved for a
//! restarted sim.
//!
//! What a path means:
//!
//! - `-` (and `/dev/stdout`, `/dev/fd/1`): standard output; `/dev/stderr`
//!   (`/dev/fd/2`): standard error. Written to the open descriptor, never
//!   opened or renamed.
//! - a symbolic link: what it points at (followed to the end, even when that
//!   does not exist yet); the link itself stays.
//! - a regular file, or a name not taken yet: replaced atomically. The bytes
//!   go to a temporary file created exclusively (`O_EXCL`) with an
//!   unpredictable name in the same directory, which is flushed to disk and
//!   then renamed over the final name. A failure at any point (a full disk)
//!   removes the temporary file and leaves whatever was under the final name
//!   untouched. A replaced file keeps its permissions.
//! - anything else (a device such as `/dev/null`, a FIFO): written in place,
//!   as `cat > PATH` would; a FIFO nobody reads is refused instead of
//!   waiting for a reader.
//! - a directory: refused.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

/// Why an output file could not be written: names the file, says what the
/// system said and what to do about it.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {what} {path}: {error}; {}", hint(error))]
pub struct WriteError {
    /// What the file is ("the run report").
    pub what: &'static str,
    /// The path as the user gave it.
    pub path: String,
    /// What the system said (not a `source`: the message already says it).
    pub error: io::Error,
}

impl WriteError {
    fn new(what: &'static str, path: &Path, error: io::Error) -> Self {
        let shown = if path == Path::new("-") {
            "(standard output)".to_string()
        } else {
            path.display().to_string()
        };
        Self {
            what,
            path: shown,
            error: plain(error),
        }
    }

    /// Whether the disk (or the quota) was full.
    pub fn is_disk_full(&self) -> bool {
        is_full(&self.error)
    }
}

/// The system's own error for `e`: tempfile wraps it with the temporary
/// file's name, which means nothing to the user (and keeps only its kind).
fn plain(e: io::Error) -> io::Error {
    use io::ErrorKind as K;
    if e.raw_os_error().is_some() || e.get_ref().is_none() {
        return e;
    }
    let code = match e.kind() {
        K::NotFound => libc::ENOENT,
        K::PermissionDenied => libc::EACCES,
        K::StorageFull => libc::ENOSPC,
        K::ReadOnlyFilesystem => libc::EROFS,
        K::IsADirectory => libc::EISDIR,
        K::NotADirectory => libc::ENOTDIR,
        K::AlreadyExists => libc::EEXIST,
        _ => return e,
    };
    io::Error::from_raw_os_error(code)
}

fn is_full(e: &io::Error) -> bool {
    e.kind() == io::ErrorKind::StorageFull
        || e.raw_os_error() == Some(libc::ENOSPC)
        || e.raw_os_error() == Some(libc::EDQUOT)
        || e.raw_os_error() == Some(libc::EFBIG)
}

/// What to do about `e`, in a few words.
fn hint(e: &io::Error) -> &'static str {
    if is_full(e) {
        return "the disk is full: free some space or give a path on another disk";
    }
    match e.raw_os_error() {
        Some(libc::ENOENT) => "check the directory exists: create it first or give another path",
        Some(libc::EACCES | libc::EPERM) => "you may not write there: give a path you can write to",
        Some(libc::EROFS) => "the file system is read-only: give a path on a writable disk",
        Some(libc::EISDIR) => "it is a directory: give the name of a file",
        Some(libc::ENOTDIR) => "a part of the path is not a directory: check the path",
        Some(libc::ENXIO) => "nothing reads that FIFO (or it is a socket): start its reader first",
        Some(libc::EPIPE) => "the program reading it stopped reading",
        Some(libc::ELOOP) => "it is a loop of symbolic links: give the path of a file",
        _ => "check the directory exists and the disk is not full",
    }
}

/// Where the bytes for a path go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Dest {
    Stdout,
    Stderr,
    /// Not a regular file (a device, a FIFO): opened and written in place.
    InPlace(PathBuf),
    /// A regular file or a free name (links already followed): replaced
    /// through a temporary file.
    Replace(PathBuf),
}

/// Whether `path` names standard output (`-`, `/dev/stdout`, ...).
pub fn is_stdout(path: &Path) -> bool {
    matches!(
        path.to_str(),
        Some("-" | "/dev/stdout" | "/dev/fd/1" | "/proc/self/fd/1")
    )
}

/// Refuses a command line that sends two outputs to standard output.
pub fn one_stdout(paths: &[Option<&Path>]) -> Result<(), OneStdout> {
    if paths.iter().flatten().filter(|p| is_stdout(p)).count() > 1 {
        return Err(OneStdout);
    }
    Ok(())
}

/// Two outputs were given as `-`.
#[derive(Debug, thiserror::Error)]
#[error("only one output can go to standard output (`-`): give a file name for the others")]
pub struct OneStdout;

/// Whether any of `paths` is standard output (then the program's own
/// messages go to standard error).
pub fn any_stdout(paths: &[Option<&Path>]) -> bool {
    paths.iter().flatten().any(|p| is_stdout(p))
}

/// Follows `path` while it is a symbolic link (relative links from their
/// own directory), up to 40 links.
fn follow_links(path: &Path) -> io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = fs::read_link(&p)?;
                p = match p.parent() {
                    Some(dir) if to.is_relative() => dir.join(to),
                    _ => to,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(io::Error::from_raw_os_error(libc::ELOOP))
}

/// Where the bytes for `path` go (see the module's documentation).
pub fn dest(path: &Path) -> io::Result<Dest> {
    if is_stdout(path) {
        return Ok(Dest::Stdout);
    }
    if matches!(
        path.to_str(),
        Some("/dev/stderr" | "/dev/fd/2" | "/proc/self/fd/2")
    ) {
        return Ok(Dest::Stderr);
    }
    let target = follow_links(path)?;
    match fs::symlink_metadata(&target) {
        Ok(m) if m.is_file() => Ok(Dest::Replace(target)),
        Ok(m) if m.is_dir() => Err(io::Error::from_raw_os_error(libc::EISDIR)),
        Ok(_) => Ok(Dest::InPlace(target)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(Dest::Replace(target)),
        Err(e) => Err(e),
    }
}

/// The directory a file `target` lives in (`.` for a bare name).
fn dir_of(target: &Path) -> &Path {
    match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// A temporary file next to `target`: `.NAME.XXXXXX.tmp`, created with
/// `O_EXCL` and a random name; mode 0666 less the umask, or the mode of the
/// file it will replace.
fn temp_next_to(target: &Path) -> io::Result<tempfile::NamedTempFile> {
    let name = target
        .file_name()
        .ok_or_else(|| io::Error::from_raw_os_error(libc::EISDIR))?;
    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(name);
    prefix.push(".");
    let tmp = tempfile::Builder::new()
        .prefix(&prefix)
        .suffix(".tmp")
        .permissions(fs::Permissions::from_mode(0o666))
        .tempfile_in(dir_of(target))?;
    if let Ok(old) = fs::metadata(target) {
        let _ = tmp
            .as_file()
            .set_permissions(fs::Permissions::from_mode(old.mode() & 0o7777));
        let me = tmp.as_file().metadata()?;
        if (me.uid(), me.gid()) != (old.uid(), old.gid()) {
            // Root replacing someone's file gives it back to them.
            let _ = std::os::unix::fs::fchown(tmp.as_file(), Some(old.uid()), Some(old.gid()));
        }
    }
    Ok(tmp)
}

/// Writes `bytes` to `path` (see the module's documentation); `what` names
/// the file in errors ("the run report").
pub fn write(path: &Path, what: &'static str, bytes: &[u8]) -> Result<(), WriteError> {
    write_with(path, what, |out| out.write_all(bytes))
}

/// Writes what `fill` writes to `path` (see the module's documentation);
/// `what` names the file in errors.
pub fn write_with(
    path: &Path,
    what: &'static str,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), WriteError> {
    let err = |e| WriteError::new(what, path, e);
    match dest(path).map_err(err)? {
        Dest::Stdout => to_stream(&mut io::stdout().lock(), fill).map_err(err),
        Dest::Stderr => to_stream(&mut io::stderr().lock(), fill).map_err(err),
        Dest::InPlace(target) => {
            let mut f = open_in_place(&target).map_err(err)?;
            to_stream(&mut f, fill).map_err(err)
        }
        Dest::Replace(target) => replace(&target, fill).map_err(err),
    }
}

/// Writes a file the program itself names (such as the poses a restarted
/// sim starts from, in the temporary directory): always a fresh regular
/// file renamed over `path`, never following a link planted there.
pub fn write_private(path: &Path, what: &'static str, bytes: &[u8]) -> Result<(), WriteError> {
    replace(path, |out| out.write_all(bytes)).map_err(|e| WriteError::new(what, path, e))
}

/// Checks, before a long run, that `path` can be written: its directory
/// exists and takes a new file (one is created and removed). Devices, FIFOs
/// and standard output are not touched.
pub fn check(path: &Path, what: &'static str) -> Result<(), WriteError> {
    let err = |e| WriteError::new(what, path, e);
    if let Dest::Replace(target) = dest(path).map_err(err)? {
        temp_next_to(&target).map_err(err)?;
    }
    Ok(())
}

fn to_stream(
    out: &mut dyn Write,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let mut buf = BufWriter::new(out);
    fill(&mut buf)?;
    buf.flush()
}

/// Opens a device or FIFO for writing without creating or truncating it; a
/// FIFO without a reader is refused (`ENXIO`) instead of blocking.
fn open_in_place(target: &Path) -> io::Result<File> {
    let f = OpenOptions::new()
        .write(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
        .open(target)?;
    set_blocking(&f);
    Ok(f)
}

/// Clears `O_NONBLOCK` (set only so that opening a FIFO cannot hang).
fn set_blocking(f: &File) {
    use std::os::fd::AsRawFd;
    let fd = f.as_raw_fd();
    // SAFETY: fcntl(2) on a descriptor we own; no memory is passed.
    unsafe {
        let flags = libc::fcntl(fd, libc::F_GETFL);
        if flags >= 0 {
            libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK);
        }
    }
}

/// The atomic replace: temporary file, flush, fsync, rename, fsync of the
/// directory. On failure the temporary file is removed (by its drop).
fn replace(target: &Path, fill: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> io::Result<()> {
    let mut tmp = temp_next_to(target)?;
    {
        let mut buf = BufWriter::new(tmp.as_file_mut());
        fill(&mut buf)?;
        buf.flush()?;
    }
    tmp.as_file().sync_all()?;
    tmp.persist(target).map_err(|e| e.error)?;
    if let Ok(d) = File::open(dir_of(target)) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// An output written as a program runs (the trajectory recording): opened
/// once, appended to, never renamed, so whatever was written is there
/// under its name even if the program is killed. A regular file is
/// created or truncated (through links); devices, FIFOs and `-` are
/// written in place.
pub struct Stream {
    sink: Sink,
    what: &'static str,
    path: PathBuf,
    /// Bytes written so far.
    written: u64,
}

enum Sink {
    Stdout(io::Stdout),
    Stderr(io::Stderr),
    /// The file and whether it is a regular file (so it can be cut back).
    File(File, bool),
}

impl Stream {
    /// Opens `path` for streaming; `what` names it in errors.
    pub fn create(path: &Path, what: &'static str) -> Result<Self, WriteError> {
        let err = |e| WriteError::new(what, path, e);
        let sink = match dest(path).map_err(err)? {
            Dest::Stdout => Sink::Stdout(io::stdout()),
            Dest::Stderr => Sink::Stderr(io::stderr()),
            Dest::InPlace(target) => Sink::File(open_in_place(&target).map_err(err)?, false),
            Dest::Replace(target) => Sink::File(
                OpenOptions::new()
                    .write(true)
                    .create(true)
                    .truncate(true)
                    .custom_flags(libc::O_NOFOLLOW)
                    .open(&target)
                    .map_err(err)?,
                true,
            ),
        };
        Ok(Self {
            sink,
            what,
            path: path.to_path_buf(),
            written: 0,
        })
    }

    /// The error for `source` on this stream.
    pub fn error(&self, source: io::Error) -> WriteError {
        WriteError::new(self.what, &self.path, source)
    }

    /// Bytes written so far (all of them reached the kernel).
    pub fn written(&self) -> u64 {
        self.written
    }

    /// Writes all of `bytes` (one system call at a time, so nothing waits in
    /// a user-space buffer afterwards).
    pub fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        match &mut self.sink {
            Sink::Stdout(s) => {
                let mut s = s.lock();
                s.write_all(bytes)?;
                s.flush()?;
            }
            Sink::Stderr(s) => s.write_all(bytes)?,
            Sink::File(f, _) => f.write_all(bytes)?,
        }
        self.written += bytes.len() as u64;
        Ok(())
    }

    /// Cuts a regular file back to its first `len` bytes (after a failed
    /// write left part of a record); other sinks are left as they are.
    pub fn truncate(&mut self, len: u64) -> io::Result<()> {
        if let Sink::File(f, true) = &mut self.sink {
            f.set_len(len)?;
            use std::io::Seek;
            f.seek(io::SeekFrom::Start(len))?;
            self.written = len;
        }
        Ok(())
    }

    /// Flushes what the system holds to the disk (regular files only).
    pub fn sync(&mut self) -> io::Result<()> {
        match &mut self.sink {
            Sink::File(f, true) => f.sync_all(),
            Sink::Stdout(s) => s.flush(),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::FileTypeExt;

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("sketchswarm-output-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    fn mkfifo(path: &Path) {
        let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo(3) on a path in our own scratch directory.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    }

    #[test]
    fn a_regular_file_is_replaced_and_keeps_its_mode_with_no_temporary_left() {
        let d = scratch("replace");
        let p = d.join("r.json");
        fs::write(&p, b"old").unwrap();
        fs::set_permissions(&p, fs::Permissions::from_mode(0o640)).unwrap();
        write(&p, "the run report", b"new").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"new");
        assert_eq!(fs::metadata(&p).unwrap().mode() & 0o777, 0o640);
        assert_eq!(entries(&d), ["r.json"]);
        write(&d.join("fresh.json"), "the run report", b"x").unwrap();
        assert_eq!(entries(&d), ["fresh.json", "r.json"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn planted_partial_files_are_neither_followed_nor_removed() {
        // The old writer wrote `X.partial` through whatever was there.
        let d = scratch("planted");
        let victim = d.join("victim");
        fs::write(&victim, b"precious").unwrap();
        let p = d.join("r.json");
        std::os::unix::fs::symlink(&victim, d.join("r.partial")).unwrap();
        fs::write(d.join("r.json.partial"), b"someone's").unwrap();
        write(&p, "the run report", b"report").unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
        assert_eq!(fs::read(d.join("r.json.partial")).unwrap(), b"someone's");
        assert!(
            fs::symlink_metadata(d.join("r.partial"))
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read(&p).unwrap(), b"report");
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_symlink_is_written_through_and_stays_a_link() {
        let d = scratch("symlink");
        fs::create_dir(d.join("real")).unwrap();
        let real = d.join("real/out.json");
        fs::write(&real, b"old").unwrap();
        std::os::unix::fs::symlink("real/out.json", d.join("link.json")).unwrap();
        write(&d.join("link.json"), "the plan", b"new").unwrap();
        assert_eq!(fs::read(&real).unwrap(), b"new");
        assert!(
            fs::symlink_metadata(d.join("link.json"))
                .unwrap()
                .file_type()
                .is_symlink()
        );
        // A dangling link: its target is created.
        std::os::unix::fs::symlink("real/later.json", d.join("dangling.json")).unwrap();
        write(&d.join("dangling.json"), "the plan", b"later").unwrap();
        assert_eq!(fs::read(d.join("real/later.json")).unwrap(), b"later");
        assert_eq!(entries(&d.join("real")), ["later.json", "out.json"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn devices_and_fifos_are_written_in_place() {
        write(Path::new("/dev/null"), "the plan", b"into the void").unwrap();
        assert!(
            fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device()
        );
        let e = write(Path::new("/dev/full"), "the plan", b"x").unwrap_err();
        assert!(e.is_disk_full(), "{e}");
        assert!(e.to_string().contains("/dev/full"), "{e}");
        assert!(e.to_string().contains("the disk is full"), "{e}");
        assert!(
            fs::metadata("/dev/full")
                .unwrap()
                .file_type()
                .is_char_device()
        );
        let d = scratch("fifo");
        let fifo = d.join("pipe");
        mkfifo(&fifo);
        // No reader: refused at once, not a hang, and the FIFO stays.
        let e = write(&fifo, "the plan", b"x").unwrap_err();
        assert!(e.to_string().contains("nothing reads"), "{e}");
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || fs::read(fifo).unwrap())
        };
        // Wait until the reader has opened its end.
        let mut tries = 0;
        loop {
            match write(&fifo, "the plan", b"through the pipe") {
                Ok(()) => break,
                Err(_) if tries < 200 => {
                    tries += 1;
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
                Err(e) => panic!("{e}"),
            }
        }
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        assert!(fs::metadata(&fifo).unwrap().file_type().is_fifo());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn standard_streams_are_recognised_and_directories_refused() {
        assert_eq!(dest(Path::new("-")).unwrap(), Dest::Stdout);
        assert_eq!(dest(Path::new("/dev/stdout")).unwrap(), Dest::Stdout);
        assert_eq!(dest(Path::new("/dev/stderr")).unwrap(), Dest::Stderr);
        let d = scratch("dir");
        let e = write(&d, "the plan", b"x").unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        let e = write(&d.join("no/such/dir.json"), "the plan", b"x").unwrap_err();
        assert!(e.to_string().contains("check the directory exists"), "{e}");
        assert!(check(&d.join("ok.json"), "the plan").is_ok());
        assert!(check(&d.join("no/x.json"), "the plan").is_err());
        assert_eq!(entries(&d), Vec::<String>::new());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn write_private_replaces_a_planted_link_instead_of_following_it() {
        let d = scratch("private");
        let victim = d.join("victim");
        fs::write(&victim, b"precious").unwrap();
        let p = d.join("poses.csv");
        std::os::unix::fs::symlink(&victim, &p).unwrap();
        write_private(&p, "the poses", b"x,y,theta\n").unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
        assert!(fs::symlink_metadata(&p).unwrap().is_file());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_full_disk_leaves_the_old_file_and_no_temporary() {
        let disk = full_disk::FullDisk::mount("output");
        let p = disk.path().join("r.json");
        write(&p, "the run report", b"old").unwrap();
        disk.fill();
        let big = vec![b'x'; 256 << 10];
        let e = write(&p, "the run report", &big).unwrap_err();
        assert!(e.is_disk_full(), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("the run report") && text.contains(&p.display().to_string()),
            "{text}"
        );
        assert!(text.contains("the disk is full"), "{text}");
        assert_eq!(fs::read(&p).unwrap(), b"old");
        let fresh = disk.path().join("fresh.json");
        assert!(write(&fresh, "the run report", &big).is_err());
        assert!(!fresh.exists());
        assert_eq!(entries(disk.path()), ["filler", "r.json"]);
    }

    #[test]
    fn a_stream_appends_and_cuts_back() {
        let d = scratch("stream");
        let p = d.join("rec.csv");
        fs::write(&p, b"an older, longer recording").unwrap();
        let mut s = Stream::create(&p, "the recording").unwrap();
        s.write_all(b"head\n").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"head\n");
        s.write_all(b"row 1\n").unwrap();
        s.truncate(5).unwrap();
        s.write_all(b"row 2\n").unwrap();
        s.sync().unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"head\nrow 2\n");
        assert_eq!(s.written(), 11);
        fs::remove_dir_all(&d).unwrap();
    }
}

/// A small tmpfs for tests of a full disk (the tests run as root; one that
/// cannot mount fails, it does not skip).
#[cfg(test)]
pub(crate) mod full_disk {
    use std::path::{Path, PathBuf};
    use std::process::Command;

    /// A 64 KiB tmpfs mounted on a fresh directory, unmounted on drop.
    pub(crate) struct FullDisk(PathBuf);

    impl FullDisk {
        pub(crate) fn mount(name: &str) -> Self {
            let dir = std::env::temp_dir()
                .join(format!("sketchswarm-full-{}-{name}", std::process::id()));
            let _ = std::fs::create_dir_all(&dir);
            let out = Command::new("mount")
                .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
                .arg(&dir)
                .output()
                .expect("mount(8) runs");
            assert!(
                out.status.success(),
                "cannot mount a 64 KiB tmpfs on {} for the full-disk test (run the tests as root): {}",
                dir.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            Self(dir)
        }

        pub(crate) fn path(&self) -> &Path {
            &self.0
        }

        /// Fills the file system up with one file, `filler`.
        pub(crate) fn fill(&self) {
            use std::io::Write;
            let mut f = std::fs::File::create(self.0.join("filler")).unwrap();
            let chunk = [0u8; 4096];
            while f.write_all(&chunk).is_ok() {}
        }
    }

    impl Drop for FullDisk {
        fn drop(&mut self) {
            let _ = Command::new("umount").arg(&self.0).status();
            let _ = std::fs::remove_dir(&self.0);
        }
    }
}

/// SHA-256 of `bytes`, lowercase hex: how reports and recordings name the
/// sketch file they came from (`sketch_sha256`).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
