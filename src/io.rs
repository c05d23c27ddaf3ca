//! Every file skyhaul writes goes through `write_atomic`: a temporary file in the same
//! folder, renamed over the target when complete, so that a reader (or a run killed
//! half-way) never sees a half-written table, CSV or figure.
//!
//! What an output may be, checked by the commands before any work (`check_output_file`,
//! `check_output_dir`) and again by `write_atomic` itself before it renames:
//! - a file output is a new path or an existing regular file. A symlink is written through:
//!   the regular file it points to is replaced (its temporary file made in that file's
//!   folder), the link itself stays. Anything else — a directory, a device, a FIFO, a socket,
//!   a symlink to one of them or to nothing — is refused, never replaced;
//! - a folder output is a new path or an existing folder (or a symlink to one), never a file.
//!
//! A command that writes several files builds them in a `Staging` folder next to its output
//! folder and moves them in only when all are made, so an interrupted or failed run leaves
//! the output folder as it was; files in it that skyhaul does not write are never touched.

use std::fs::FileType;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::interrupt::{self, Tracked};

/// Writes `contents` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(
    path: &Path,
    contents: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    write_atomic_with(path, |w| {
        contents(w).map_err(|e| Error::io(format!("writing {}", path.display()), e))
    })
}

/// `write_atomic` with a writer that may fail with any library error (a bad input row met
/// while streaming) and returns a value. On an error nothing is renamed and the temporary
/// file is deleted.
pub fn write_atomic_with<T>(
    path: &Path,
    contents: impl FnOnce(&mut dyn Write) -> Result<T>,
) -> Result<T> {
    let target = resolve_file(path, "output")?;
    let dir = folder_of(&target);
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
    let what = || format!("writing {}", path.display());
    let mut tmp = Temp::new_in(dir).map_err(|e| Error::io(what(), e))?;
    let value = {
        let mut w = std::io::BufWriter::new(Checked(tmp.file.as_file_mut()));
        contents(&mut w).and_then(|v| w.flush().map(|()| v).map_err(|e| Error::io(what(), e)))
    };
    // A write cut short by an interrupt fails with a plain I/O error; say what it was.
    interrupt::check()?;
    let value = value?;
    set_readable(tmp.file.as_file()).map_err(|e| Error::io(what(), e))?;
    tmp.persist(&target, &what())?;
    Ok(value)
}

/// Writes a CSV file (header, then rows) atomically.
pub fn write_csv(path: &Path, header: &[&str], rows: Vec<Vec<String>>) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(header)?;
        for r in rows {
            c.write_record(r)?;
        }
        c.flush()
    })
}

/// Gives a finished temporary file the usual rw-r--r-- mode (temporary files start as 0600,
/// which would make outputs unreadable to other users after the rename).
pub fn set_readable(f: &std::fs::File) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        f.set_permissions(std::fs::Permissions::from_mode(0o644))?;
    }
    #[cfg(not(unix))]
    let _ = f;
    Ok(())
}

/// Refuses a file output (`what`: the option that named it, e.g. "--out") that is neither a
/// new path nor a regular file (nor a symlink to one), or whose folder cannot be a folder.
pub fn check_output_file(path: &Path, what: &str) -> Result<()> {
    resolve_file(path, what).map(drop)
}

/// Refuses a folder output that exists and is not a folder (nor a symlink to one), and any
/// of `files` (paths relative to `dir`, the files the command will write there) that
/// `check_output_file` refuses.
pub fn check_output_dir(dir: &Path, what: &str, files: &[PathBuf]) -> Result<()> {
    resolve_dir(dir, what)?;
    for f in files {
        resolve_file(&dir.join(f), what)?;
    }
    Ok(())
}

/// Opens `path` for reading when it is a regular file (or a symlink to one): a folder, FIFO,
/// socket or device is refused by name before anything is opened, since opening a FIFO
/// blocks until a writer comes and a device may never end. The open itself does not block
/// and the opened file is checked again, so a file swapped for a FIFO in between cannot hang
/// the read either. `what` names the file's role ("scenario", "shard rows", an option).
pub fn open_regular(path: &Path, what: &str) -> Result<std::fs::File> {
    let io_err = |e| Error::io(format!("reading {what} {}", path.display()), e);
    // An I/O error (Python's OSError), as for any file that cannot be read.
    let not_regular = |t: FileType| {
        let problem = format!("is {}; only a regular file is read here", kind(t));
        io_err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            problem,
        ))
    };
    let m = std::fs::metadata(path).map_err(io_err)?;
    if !m.is_file() {
        return Err(not_regular(m.file_type()));
    }
    let mut o = std::fs::OpenOptions::new();
    o.read(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::custom_flags(&mut o, libc::O_NONBLOCK);
    let f = o.open(path).map_err(io_err)?;
    let t = f.metadata().map_err(io_err)?.file_type();
    if !t.is_file() {
        return Err(not_regular(t));
    }
    Ok(f)
}

/// The text of regular file `path` (`open_regular`).
pub fn read_regular_to_string(path: &Path, what: &str) -> Result<String> {
    let mut text = String::new();
    std::io::Read::read_to_string(&mut open_regular(path, what)?, &mut text)
        .map_err(|e| Error::io(format!("reading {what} {}", path.display()), e))?;
    Ok(text)
}

/// Opens input file `path` (`what`: the option that named it) for reading, refusing what
/// cannot be a file of rows: a folder, a device (`/dev/zero` would be read forever), a
/// socket. A FIFO is accepted (`--input <(…)`). Lines longer than `max_line` bytes fail the
/// read, so that a file without line breaks is never buffered whole.
pub fn open_input(path: &Path, what: &str, max_line: usize) -> Result<impl std::io::Read> {
    let m =
        std::fs::metadata(path).map_err(|e| Error::io(format!("{what} {}", path.display()), e))?;
    let t = m.file_type();
    #[cfg(unix)]
    let fifo = std::os::unix::fs::FileTypeExt::is_fifo(&t);
    #[cfg(not(unix))]
    let fifo = false;
    if !t.is_file() && !fifo {
        return Err(refused(
            what,
            path,
            format!("is {}; an input must be a regular file or a pipe", kind(t)),
        ));
    }
    let f = std::fs::File::open(path)
        .map_err(|e| Error::io(format!("{what} {}", path.display()), e))?;
    Ok(LineCap {
        inner: std::io::BufReader::new(f),
        max: max_line,
        run: 0,
    })
}

/// A reader that fails on a line longer than `max` bytes.
struct LineCap<R> {
    inner: R,
    max: usize,
    /// Bytes since the last line break.
    run: usize,
}

impl<R: std::io::Read> std::io::Read for LineCap<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        // The first piece continues the line before; the last one runs on into the next read.
        let mut pieces = buf[..n].split(|&b| b == b'\n');
        let mut run = self.run + pieces.next().map_or(0, <[u8]>::len);
        let mut longest = run;
        for p in pieces {
            run = p.len();
            longest = longest.max(run);
        }
        self.run = run;
        if longest > self.max {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("a line is longer than {} bytes", self.max),
            ));
        }
        Ok(n)
    }
}

/// The folder a file is written in ("." for a bare name).
fn folder_of(path: &Path) -> &Path {
    path.parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// What a file type is, for the messages.
fn kind(t: FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a folder"
    } else if t.is_file() {
        "a regular file"
    } else if t.is_symlink() {
        "a symlink"
    } else {
        "not a regular file"
    }
}

fn refused(what: &str, path: &Path, problem: String) -> Error {
    Error::Output {
        what: what.to_string(),
        path: path.to_path_buf(),
        problem,
    }
}

const FILE_RULE: &str = "skyhaul writes a new file or replaces a regular file (through a \
                         symlink, the regular file it points to), nothing else";
const DIR_RULE: &str = "an output folder must be a new path or a folder (or a symlink to one)";

/// Whether an error means "not there" (also when a path component is a file).
fn absent(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
    )
}

/// The file to write for file output `path`: `path` itself when new or a regular file, the
/// regular file a symlink points to; refused otherwise.
fn resolve_file(path: &Path, what: &str) -> Result<PathBuf> {
    let io = |e| Error::io(format!("checking {}", path.display()), e);
    match std::fs::symlink_metadata(path) {
        Err(e) if absent(&e) => {
            check_ancestors(path, what)?;
            Ok(path.to_path_buf())
        }
        Err(e) => Err(io(e)),
        Ok(m) if m.file_type().is_file() => Ok(path.to_path_buf()),
        Ok(m) if m.file_type().is_symlink() => match std::fs::canonicalize(path) {
            Ok(real) => match std::fs::metadata(&real) {
                Ok(t) if t.is_file() => Ok(real),
                Ok(t) => Err(refused(
                    what,
                    path,
                    format!(
                        "is a symlink to {} ({}); {FILE_RULE}",
                        kind(t.file_type()),
                        real.display()
                    ),
                )),
                Err(e) => Err(io(e)),
            },
            Err(e) if absent(&e) => Err(refused(
                what,
                path,
                format!("is a symlink to nothing; {FILE_RULE}"),
            )),
            Err(e) => Err(io(e)),
        },
        Ok(m) => Err(refused(
            what,
            path,
            format!(
                "is {}, not a regular file; {FILE_RULE}",
                kind(m.file_type())
            ),
        )),
    }
}

/// Refuses a folder output that exists and is not a folder.
fn resolve_dir(dir: &Path, what: &str) -> Result<()> {
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(m) => Err(refused(
            what,
            dir,
            format!("is {}, not a folder; {DIR_RULE}", kind(m.file_type())),
        )),
        Err(e) if absent(&e) => {
            if std::fs::symlink_metadata(dir).is_ok_and(|m| m.file_type().is_symlink()) {
                return Err(refused(
                    what,
                    dir,
                    format!("is a symlink to nothing; {DIR_RULE}"),
                ));
            }
            check_ancestors(dir, what)
        }
        Err(e) => Err(Error::io(format!("checking {}", dir.display()), e)),
    }
}

/// For a path that does not exist yet: the nearest existing ancestor must be a folder, or
/// the folders to create cannot be made.
fn check_ancestors(path: &Path, what: &str) -> Result<()> {
    let mut up = path.parent();
    while let Some(d) = up {
        let d = if d.as_os_str().is_empty() {
            Path::new(".")
        } else {
            d
        };
        match std::fs::metadata(d) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(m) => {
                return Err(refused(
                    what,
                    path,
                    format!(
                        "cannot be made: {} is {}, not a folder",
                        d.display(),
                        kind(m.file_type())
                    ),
                ))
            }
            Err(e) if absent(&e) => up = d.parent(),
            Err(e) => return Err(Error::io(format!("checking {}", d.display()), e)),
        }
    }
    Ok(())
}

/// A temporary file and its place on the interrupt list; the fields drop in this order, so
/// the file is deleted before it leaves the list.
struct Temp {
    file: tempfile::NamedTempFile,
    _tracked: Tracked,
}

impl Temp {
    fn new_in(dir: &Path) -> std::io::Result<Temp> {
        let mut live = interrupt::live();
        let file = tempfile::Builder::new()
            .prefix(".skyhaul-")
            .suffix(".tmp")
            .tempfile_in(dir)?;
        let tracked = live.track(file.path());
        drop(live);
        Ok(Temp {
            file,
            _tracked: tracked,
        })
    }

    /// Renames the file over `target` unless an interrupt arrived or `target` became
    /// something other than a regular file; under the interrupt list's lock, so a second
    /// signal's clean-up runs wholly before or after.
    fn persist(self, target: &Path, what: &str) -> Result<()> {
        let Temp { file, _tracked } = self;
        let live = interrupt::live();
        let res = interrupt::check()
            .and_then(|()| regular_or_absent(target))
            .and_then(|()| {
                file.persist(target)
                    .map(drop)
                    .map_err(|e| Error::io(what, e.error))
            });
        drop(live);
        drop(_tracked);
        res
    }
}

/// Refuses to rename over anything but a regular file.
fn regular_or_absent(target: &Path) -> Result<()> {
    match std::fs::symlink_metadata(target) {
        Ok(m) if !m.file_type().is_file() => Err(refused(
            "output",
            target,
            format!(
                "is {}, not a regular file; {FILE_RULE}",
                kind(m.file_type())
            ),
        )),
        _ => Ok(()),
    }
}

/// A writer that fails once an interrupt arrived, so a long write stops at the next block.
struct Checked<W>(W);

impl<W: Write> Write for Checked<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if interrupt::requested() {
            return Err(std::io::Error::other("interrupted"));
        }
        self.0.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

/// A staging folder for the files of one output folder: made next to it (on the same file
/// system, so that the files move in by rename), deleted with whatever is left in it when
/// dropped — after `commit`, or when the run fails or is interrupted.
pub struct Staging {
    dir: tempfile::TempDir,
    _tracked: Tracked,
    out: PathBuf,
    what: String,
}

impl Staging {
    /// A staging folder for output folder `out` (`what`: the option that named it), after
    /// `check_output_dir`'s check of `out` itself.
    pub fn new(out: &Path, what: &str) -> Result<Staging> {
        resolve_dir(out, what)?;
        let base = staging_base(out);
        let make = |d: &Path| {
            tempfile::Builder::new()
                .prefix(".skyhaul-staging-")
                .tempdir_in(d)
        };
        let mut live = interrupt::live();
        // Next to `out`; inside it when its parent is not writable.
        let dir = make(&base)
            .or_else(|e| if out.is_dir() { make(out) } else { Err(e) })
            .map_err(|e| {
                Error::io(
                    format!("creating a staging folder in {}", base.display()),
                    e,
                )
            })?;
        let tracked = live.track(dir.path());
        drop(live);
        Ok(Staging {
            dir,
            _tracked: tracked,
            out: out.to_path_buf(),
            what: what.to_string(),
        })
    }

    /// Where the command writes its files (the output folder's layout below it).
    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Where staged file `staged` (a path below `path()`) goes in the output folder.
    pub fn final_path(&self, staged: &Path) -> PathBuf {
        match staged.strip_prefix(self.dir.path()) {
            Ok(rel) => self.out.join(rel),
            Err(_) => staged.to_path_buf(),
        }
    }

    /// Moves `files` (below `path()`) into the output folder, in this order, and returns
    /// their final paths. Every destination is checked before the first move; the moves run
    /// under the interrupt list's lock, so once begun they finish even if a signal arrives.
    pub fn commit(self, files: &[PathBuf]) -> Result<Vec<PathBuf>> {
        let mut moves = Vec::with_capacity(files.len());
        for f in files {
            if f.strip_prefix(self.dir.path()).is_err() {
                return Err(Error::Invalid(format!(
                    "{} is not in the staging folder {}",
                    f.display(),
                    self.dir.path().display()
                )));
            }
            let dest = self.final_path(f);
            let target = resolve_file(&dest, &self.what)?;
            moves.push((f, target, dest));
        }
        let live = interrupt::live();
        let res = interrupt::check().and_then(|()| {
            moves
                .iter()
                .try_for_each(|(src, target, _)| move_file(src, target))
        });
        drop(live);
        res?;
        Ok(moves.into_iter().map(|(_, _, dest)| dest).collect())
    }
}

/// Where a staging folder for `out` goes: the real folder holding `out` when `out` exists,
/// else the nearest folder that exists above it.
fn staging_base(out: &Path) -> PathBuf {
    if let Ok(real) = std::fs::canonicalize(out) {
        return real.parent().map_or(real.clone(), Path::to_path_buf);
    }
    let mut up = out.parent();
    while let Some(d) = up {
        let d = if d.as_os_str().is_empty() {
            Path::new(".")
        } else {
            d
        };
        if let Ok(real) = std::fs::canonicalize(d) {
            return real;
        }
        up = d.parent();
    }
    PathBuf::from(".")
}

/// Renames `src` over `target`, or copies it there through a temporary file when they are
/// on different file systems (an output subfolder that is a symlink to another disk). Runs
/// under the interrupt list's lock, so its temporary file needs no place on the list.
fn move_file(src: &Path, target: &Path) -> Result<()> {
    let what = || format!("moving {} to {}", src.display(), target.display());
    let dir = folder_of(target);
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
    regular_or_absent(target)?;
    match std::fs::rename(src, target) {
        Err(e) if e.kind() == std::io::ErrorKind::CrossesDevices => {
            let mut tmp = tempfile::Builder::new()
                .prefix(".skyhaul-")
                .suffix(".tmp")
                .tempfile_in(dir)
                .map_err(|e| Error::io(what(), e))?;
            let mut from = std::fs::File::open(src).map_err(|e| Error::io(what(), e))?;
            std::io::copy(&mut from, tmp.as_file_mut()).map_err(|e| Error::io(what(), e))?;
            set_readable(tmp.as_file()).map_err(|e| Error::io(what(), e))?;
            tmp.persist(target)
                .map(drop)
                .map_err(|e| Error::io(what(), e.error))
        }
        r => r.map_err(|e| Error::io(what(), e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_symlink_is_written_through_and_stays_a_symlink() {
        let t = tempfile::tempdir().unwrap();
        let real = t.path().join("real.txt");
        std::fs::write(&real, "old").unwrap();
        let link = t.path().join("link.txt");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, |w| w.write_all(b"new")).unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
    }

    #[test]
    fn a_folder_is_never_replaced_by_a_file() {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().join("d");
        std::fs::create_dir(&d).unwrap();
        let e = write_atomic(&d, |w| w.write_all(b"x")).unwrap_err();
        assert!(
            e.to_string().contains("is a folder, not a regular file"),
            "{e}"
        );
        assert!(d.is_dir());
        // Nothing but the folder is left: the temporary file was never made.
        assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_file_cannot_be_a_folder_of_an_output() {
        let t = tempfile::tempdir().unwrap();
        let f = t.path().join("f");
        std::fs::write(&f, "x").unwrap();
        let e = check_output_dir(&f, "--out", &[]).unwrap_err();
        assert!(
            e.to_string().contains("is a regular file, not a folder"),
            "{e}"
        );
        let e = check_output_file(&f.join("a.csv"), "--out").unwrap_err();
        assert!(
            e.to_string().contains("is a regular file, not a folder"),
            "{e}"
        );
    }

    #[test]
    fn a_failed_writer_leaves_no_file() {
        let t = tempfile::tempdir().unwrap();
        let p = t.path().join("a.csv");
        let e = write_atomic_with(&p, |w| -> Result<()> {
            w.write_all(b"half").unwrap();
            Err(Error::Invalid("bad row".into()))
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "bad row");
        assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 0);
    }

    #[test]
    fn an_input_line_longer_than_the_cap_fails_the_read() {
        use std::io::Read;
        let t = tempfile::tempdir().unwrap();
        let p = t.path().join("in.csv");
        let mut text = "a,b\n".repeat(100);
        std::fs::write(&p, &text).unwrap();
        let mut s = String::new();
        open_input(&p, "--input", 3)
            .unwrap()
            .read_to_string(&mut s)
            .unwrap();
        assert_eq!(s, text);
        text.push_str("abcd");
        std::fs::write(&p, &text).unwrap();
        let e = open_input(&p, "--input", 3)
            .unwrap()
            .read_to_string(&mut s)
            .unwrap_err();
        assert!(e.to_string().contains("longer than 3 bytes"), "{e}");
        let e = open_input(t.path(), "--input", 3).err().unwrap();
        assert!(e.to_string().contains("is a folder"), "{e}");
    }

    #[test]
    fn staging_moves_files_in_and_leaves_others_alone() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("README.md"), "mine").unwrap();
        std::fs::write(out.join("a.csv"), "old").unwrap();
        let s = Staging::new(&out, "--out").unwrap();
        let staging = s.path().to_path_buf();
        assert_eq!(staging.parent().unwrap(), t.path().canonicalize().unwrap());
        let a = s.path().join("a.csv");
        let b = s.path().join("sub/b.csv");
        write_atomic(&a, |w| w.write_all(b"new a")).unwrap();
        write_atomic(&b, |w| w.write_all(b"new b")).unwrap();
        let done = s.commit(&[a, b]).unwrap();
        assert_eq!(done, [out.join("a.csv"), out.join("sub/b.csv")]);
        assert_eq!(std::fs::read_to_string(out.join("a.csv")).unwrap(), "new a");
        assert_eq!(
            std::fs::read_to_string(out.join("sub/b.csv")).unwrap(),
            "new b"
        );
        assert_eq!(
            std::fs::read_to_string(out.join("README.md")).unwrap(),
            "mine"
        );
        assert!(!staging.exists());
        assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_dropped_staging_changes_nothing() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("out");
        let s = Staging::new(&out, "--out").unwrap();
        write_atomic(&s.path().join("a.csv"), |w| w.write_all(b"a")).unwrap();
        drop(s);
        assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 0);
    }
}
