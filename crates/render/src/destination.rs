//! Where an output goes, and how it gets there (issue 14 item 6): the
//! destination half of [`crate::output`], apart from the encoders so that
//! the rules below live, and are tested, in one place whatever is written.
//! [`check_writable`] says what a path leads to, and [`write_with`], which
//! every writer of [`crate::output`] goes through, honours it:
//!
//! - `-` is standard output;
//! - a regular file, new or existing, is written to a temporary file in
//!   its own folder and renamed over it, so that a failed run never leaves
//!   a half-written file; a symlink is followed to the file it names (which
//!   is replaced, the link kept);
//! - an existing file that is not a regular file (a FIFO, a character
//!   device such as `/dev/null`, an open descriptor such as `/dev/stdout`)
//!   is opened and written in place, never replaced;
//! - a folder, or a file in a folder that does not exist or cannot be
//!   written, is refused with a message naming the path, so that a caller
//!   can refuse it before any work.
//!
//! [`prepare_folder`] does the same for an output folder. [`OutputError`]
//! is here, encoder failures included, so that this module needs nothing
//! of [`crate::output`] (which re-exports all of it).

use std::fs;
use std::io::{BufWriter, Cursor, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Creating, writing or renaming the file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The target file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The path is a folder (or a symlink to one), not a file.
    #[error("{}: is a folder", path.display())]
    IsFolder {
        /// The path given.
        path: PathBuf,
    },
    /// The path names no file: it ends in `/` or in `..`.
    #[error("{}: names no file (it ends in a folder separator or `..`)", path.display())]
    NoFileName {
        /// The path given.
        path: PathBuf,
    },
    /// The folder the file would go in does not exist.
    #[error("{}: folder {} does not exist", path.display(), folder.display())]
    FolderMissing {
        /// The path given.
        path: PathBuf,
        /// Its folder (where a symlink chain leads, if it is one).
        folder: PathBuf,
    },
    /// What should be the file's folder is something else (a file).
    #[error("{}: {} is not a folder", path.display(), folder.display())]
    NotAFolder {
        /// The path given.
        path: PathBuf,
        /// The part of it that is not a folder.
        folder: PathBuf,
    },
    /// No file can be created in the folder (permissions, a read-only file
    /// system).
    #[error("{}: folder {} is not writable: {source}", path.display(), folder.display())]
    FolderNotWritable {
        /// The path given.
        path: PathBuf,
        /// Its folder.
        folder: PathBuf,
        /// Why creating a file there failed.
        source: std::io::Error,
    },
    /// An output folder exists and is not a folder.
    #[error("{}: exists and is not a folder", path.display())]
    FileInTheWay {
        /// The folder given.
        path: PathBuf,
    },
    /// The path is a chain of more symlinks than the OS follows.
    #[error("{}: more than {MAX_LINKS} levels of symbolic links", path.display())]
    SymlinkLoop {
        /// The path given.
        path: PathBuf,
    },
    /// The encoder failed.
    #[error("{}: cannot encode: {message}", path.display())]
    Encode {
        /// The target file.
        path: PathBuf,
        /// What the encoder said.
        message: String,
    },
    /// The buffer does not match the stated size.
    #[error("{}: image buffer holds {len} values, {width}x{height} needs {expected}", path.display())]
    Size {
        /// The target file.
        path: PathBuf,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Values given.
        len: usize,
        /// Values needed.
        expected: usize,
    },
}

/// The most symlinks followed in one path (Linux's limit).
const MAX_LINKS: usize = 40;

/// Where an output path leads, as [`check_writable`] found it; how
/// [`write_with`] writes it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum OutputTarget {
    /// `-`, or a name of this process's descriptor 1 (`/dev/stdout`,
    /// `/proc/self/fd/1`): written to standard output.
    Stdout,
    /// A regular file, new or existing: written to a temporary file in
    /// `final_path`'s folder, then renamed over it.
    Regular {
        /// Where the file is: the path given, or where its symlink chain
        /// ends (in its canonical folder), so that a link stays a link.
        final_path: PathBuf,
    },
    /// An existing file that is not a regular file (a FIFO, a device, an
    /// open descriptor under `/proc/PID/fd`): opened for appending and
    /// written in place, never replaced.
    Special {
        /// The file to open (where a symlink chain ends, or the
        /// descriptor's entry).
        path: PathBuf,
    },
}

/// What `path` leads to as an output, checked without writing it: a
/// folder, a missing or unwritable folder, or a symlink loop is an error
/// naming `path`. A regular file's folder is checked by creating and
/// removing an empty file in it; a special file is not opened (opening a
/// FIFO waits for its reader), so a write to it may still fail.
pub fn check_writable(path: &Path) -> Result<OutputTarget, OutputError> {
    if path.as_os_str() == "-" {
        return Ok(OutputTarget::Stdout);
    }
    if path.as_os_str().to_string_lossy().ends_with(std::path::is_separator) {
        return Err(if path.is_dir() {
            OutputError::IsFolder { path: path.to_path_buf() }
        } else {
            OutputError::NoFileName { path: path.to_path_buf() }
        });
    }
    let io = |source| OutputError::Io { path: path.to_path_buf(), source };
    let mut current = path.to_path_buf();
    for links in 0..=MAX_LINKS {
        let meta = match fs::symlink_metadata(&current) {
            Ok(meta) => meta,
            // A new file (or a dangling symlink's target): its folder decides.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return regular(path, &current, links > 0),
            Err(source) => {
                // A part of the path that is a file (ENOTDIR) is better
                // told as such than as the OS error.
                check_folder(path, &current, false)?;
                return Err(io(source));
            }
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            if let Some(target) = descriptor(&current) {
                return Ok(target);
            }
            let link = fs::read_link(&current).map_err(io)?;
            // A relative link is relative to the folder holding it.
            current = match current.parent() {
                Some(folder) if link.is_relative() => folder.join(link),
                _ => link,
            };
        } else if kind.is_dir() {
            return Err(OutputError::IsFolder { path: path.to_path_buf() });
        } else if kind.is_file() {
            return regular(path, &current, links > 0);
        } else {
            return Ok(OutputTarget::Special { path: current });
        }
    }
    Err(OutputError::SymlinkLoop { path: path.to_path_buf() })
}

/// The regular file `file` (where `path` leads, through symlinks when
/// `linked`): its folder must exist and be writable.
fn regular(path: &Path, file: &Path, linked: bool) -> Result<OutputTarget, OutputError> {
    let name = file.file_name().ok_or_else(|| OutputError::NoFileName { path: path.to_path_buf() })?;
    let folder = check_folder(path, file, true)?;
    let final_path = if linked {
        // Where the chain ends, in its real folder: the temporary file and
        // the rename happen there, not beside the link.
        let real = fs::canonicalize(&folder).map_err(|source| OutputError::Io { path: path.to_path_buf(), source })?;
        real.join(name)
    } else {
        file.to_path_buf()
    };
    Ok(OutputTarget::Regular { final_path })
}

/// The folder of `file` (`.` for a bare name).
fn folder_of(file: &Path) -> PathBuf {
    match file.parent() {
        Some(folder) if !folder.as_os_str().is_empty() => folder.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Checks that `file`'s folder exists and is a folder (and, when `probe`,
/// that a file can be created in it); returns the folder. Errors name
/// `path`, the path the user gave.
fn check_folder(path: &Path, file: &Path, probe: bool) -> Result<PathBuf, OutputError> {
    let folder = folder_of(file);
    // The nearest ancestor that exists tells a missing folder from a file
    // in the way.
    let mut missing = folder.as_path();
    loop {
        match fs::metadata(missing) {
            Ok(meta) if meta.is_dir() => break,
            Ok(_) => return Err(OutputError::NotAFolder { path: path.to_path_buf(), folder: missing.to_path_buf() }),
            Err(_) => match missing.parent() {
                Some(up) if !up.as_os_str().is_empty() => missing = up,
                _ => break,
            },
        }
    }
    if !folder.is_dir() {
        return Err(OutputError::FolderMissing { path: path.to_path_buf(), folder });
    }
    if probe {
        let not_writable =
            |source| OutputError::FolderNotWritable { path: path.to_path_buf(), folder: folder.clone(), source };
        let (probe_path, probe_file) = create_temp(&folder, "rayorder-probe").map_err(not_writable)?;
        drop(probe_file);
        fs::remove_file(&probe_path).map_err(not_writable)?;
    }
    Ok(folder)
}

/// A symlink that is an entry of a `/proc/PID/fd` folder (where
/// `/dev/stdout` and `/dev/fd/N` lead) is an open descriptor, not a link
/// to follow: its target may be no path at all (`pipe:[N]`), or a file the
/// shell opened for appending, which a rename would cut loose. This
/// process's descriptor 1 is standard output; any other is written in
/// place.
fn descriptor(link: &Path) -> Option<OutputTarget> {
    let folder = fs::canonicalize(folder_of(link)).ok()?;
    if !folder.starts_with("/proc") || folder.file_name()? != "fd" {
        return None;
    }
    let own = folder.starts_with(format!("/proc/{}", std::process::id()));
    if own && link.file_name()? == "1" {
        return Some(OutputTarget::Stdout);
    }
    Some(OutputTarget::Special { path: link.to_path_buf() })
}

/// Distinguishes the temporary files of one process.
static TEMP_COUNTER: AtomicU32 = AtomicU32::new(0);

/// Creates a new, empty file `.NAME.tmp-PID-N` in `folder` (never an
/// existing one: `create_new`).
fn create_temp(folder: &Path, name: &str) -> std::io::Result<(PathBuf, fs::File)> {
    loop {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = folder.join(format!(".{name}.tmp-{}-{n}", std::process::id()));
        match fs::OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => return Ok((tmp, file)),
            // Left by an earlier process with the same id: take the next.
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < u32::MAX => continue,
            Err(e) => return Err(e),
        }
    }
}

/// Checks that `path` can be an output folder, creating it (not its
/// parents: a mistyped parent is refused, not created) when it is missing.
/// A path that exists and is not a folder, or whose parent is missing or
/// not writable, is an error naming it.
pub fn prepare_folder(path: &Path) -> Result<(), OutputError> {
    match fs::metadata(path) {
        Ok(meta) if meta.is_dir() => {}
        Ok(_) => return Err(OutputError::FileInTheWay { path: path.to_path_buf() }),
        Err(_) => {
            check_folder(path, path, true)?;
            fs::create_dir(path).map_err(|source| OutputError::Io { path: path.to_path_buf(), source })?;
        }
    }
    // The files go in it: a file must be creatable there.
    check_folder(path, &path.join("probe"), true).map(|_| ())
}

/// Something an encoder writes into: a file, or a buffer in memory (the
/// EXR encoder seeks, so a plain `Write` does not do).
pub trait WriteSeek: Write + Seek {}
impl<T: Write + Seek + ?Sized> WriteSeek for T {}

/// Writes what `encode` produces to `path`, as [`check_writable`] finds
/// it: a regular file through a temporary file in its folder renamed over
/// it (removed if `encode` or the write fails), standard output or a
/// special file in place after `encode` has produced all of it in memory
/// (they cannot seek, and a failed encoder leaves nothing in them).
pub fn write_with(
    path: &Path,
    encode: impl FnOnce(&mut dyn WriteSeek) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let io = |source| OutputError::Io { path: path.to_path_buf(), source };
    let in_place = match check_writable(path)? {
        OutputTarget::Regular { final_path } => return replace(path, &final_path, encode),
        OutputTarget::Stdout => None,
        OutputTarget::Special { path } => Some(path),
    };
    let mut buffer = Cursor::new(Vec::new());
    encode(&mut buffer)?;
    let bytes = buffer.into_inner();
    match in_place {
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(&bytes).and_then(|()| out.flush()).map_err(io)
        }
        // Append, not truncate: a FIFO or device ignores both, and a
        // descriptor the shell opened on a file (`2>>log`) keeps what it
        // holds.
        Some(special) => {
            let mut file = fs::OpenOptions::new().append(true).open(&special).map_err(io)?;
            file.write_all(&bytes).and_then(|()| file.flush()).map_err(io)
        }
    }
}

/// [`write_with`]'s regular file: a temporary file in `final_path`'s
/// folder, synced and renamed over it.
fn replace(
    path: &Path,
    final_path: &Path,
    encode: impl FnOnce(&mut dyn WriteSeek) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let io = |source| OutputError::Io { path: path.to_path_buf(), source };
    let name = final_path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let (tmp, file) = create_temp(&folder_of(final_path), &name).map_err(io)?;
    let result = (|| -> Result<(), OutputError> {
        let mut writer = BufWriter::new(file);
        encode(&mut writer)?;
        let file = writer.into_inner().map_err(|e| io(e.into_error()))?;
        if let Ok(meta) = fs::metadata(final_path) {
            // An existing file keeps its mode (the temporary file has the
            // umask's); best effort, as a file system without modes has
            // nothing to keep.
            let _ = file.set_permissions(meta.permissions());
        }
        file.sync_all().map_err(io)?;
        fs::rename(&tmp, final_path).map_err(io)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::test_support::{mkfifo, null_device, TestDir};
    use super::*;
    use std::os::unix::fs::{symlink, FileTypeExt, PermissionsExt};

    /// Writes `bytes` to `path` through [`write_with`].
    fn write(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        write_with(path, |w| w.write_all(bytes).map_err(|source| OutputError::Io { path: path.to_path_buf(), source }))
    }

    /// A classification in a few words, for the table's comparisons.
    fn describe(result: Result<OutputTarget, OutputError>, dir: &Path) -> String {
        let rel = |p: &Path| p.strip_prefix(dir).unwrap_or(p).display().to_string();
        match result {
            Ok(OutputTarget::Stdout) => "stdout".into(),
            Ok(OutputTarget::Regular { final_path }) => format!("regular {}", rel(&final_path)),
            Ok(OutputTarget::Special { path }) => format!("special {}", rel(&path)),
            Err(OutputError::IsFolder { .. }) => "is a folder".into(),
            Err(OutputError::NoFileName { .. }) => "no file name".into(),
            Err(OutputError::FolderMissing { folder, .. }) => format!("missing {}", rel(&folder)),
            Err(OutputError::NotAFolder { folder, .. }) => format!("not a folder {}", rel(&folder)),
            Err(OutputError::SymlinkLoop { .. }) => "loop".into(),
            Err(e) => format!("error {e}"),
        }
    }

    #[test]
    fn every_kind_of_path_is_classified_as_the_table_says() {
        let dir = TestDir::new("classify");
        fs::write(dir.join("file"), "old").unwrap();
        fs::create_dir(dir.join("folder")).unwrap();
        fs::create_dir(dir.join("sub")).unwrap();
        fs::write(dir.join("sub/inner"), "old").unwrap();
        symlink("file", dir.join("link")).unwrap();
        symlink("link", dir.join("chain")).unwrap();
        symlink("sub/inner", dir.join("into-sub")).unwrap();
        symlink(dir.join("file"), dir.join("absolute")).unwrap();
        symlink("new.json", dir.join("dangling")).unwrap();
        symlink("missing/new.json", dir.join("dangling-nowhere")).unwrap();
        symlink("folder", dir.join("to-folder")).unwrap();
        symlink("loop-b", dir.join("loop-a")).unwrap();
        symlink("loop-a", dir.join("loop-b")).unwrap();
        let fifo = mkfifo(&dir.join("fifo"));
        let d = |name: &str| dir.join(name).display().to_string();
        let mut table: Vec<(String, &str)> = vec![
            ("-".into(), "stdout"),
            (d("new.json"), "regular new.json"),
            (d("file"), "regular file"),
            (d("sub/inner"), "regular sub/inner"),
            (d("link"), "regular file"),
            (d("chain"), "regular file"),
            (d("into-sub"), "regular sub/inner"),
            (d("absolute"), "regular file"),
            (d("dangling"), "regular new.json"),
            (d("dangling-nowhere"), "missing missing"),
            (d("folder"), "is a folder"),
            (d("to-folder"), "is a folder"),
            (format!("{}/", d("folder")), "is a folder"),
            (format!("{}/", d("new")), "no file name"),
            (d("nope/r.json"), "missing nope"),
            (d("nope/deeper/r.json"), "missing nope/deeper"),
            (d("file/r.json"), "not a folder file"),
            (d("loop-a"), "loop"),
            ("/dev/null".into(), "special /dev/null"),
        ];
        if fifo {
            table.push((d("fifo"), "special fifo"));
        }
        if cfg!(target_os = "linux") && Path::new("/proc/self/fd/1").exists() {
            table.push(("/dev/stdout".into(), "stdout"));
            table.push(("/proc/self/fd/1".into(), "stdout"));
        }
        for (path, expected) in &table {
            assert_eq!(describe(check_writable(Path::new(path)), &dir.0), *expected, "{path}");
        }
        // The checks leave nothing behind.
        let expected_names = [
            "absolute",
            "chain",
            "dangling",
            "dangling-nowhere",
            "file",
            "folder",
            "into-sub",
            "link",
            "loop-a",
            "loop-b",
            "sub",
            "to-folder",
        ];
        let mut names = dir.names();
        names.retain(|n| n != "fifo");
        assert_eq!(names, expected_names);
    }

    #[test]
    fn errors_name_the_path_given_and_the_folder() {
        let dir = TestDir::new("messages");
        let path = dir.join("nope/r.json");
        let message = check_writable(&path).unwrap_err().to_string();
        assert_eq!(message, format!("{}: folder {} does not exist", path.display(), dir.join("nope").display()));
        let message = check_writable(&dir.0).unwrap_err().to_string();
        assert_eq!(message, format!("{}: is a folder", dir.0.display()));
    }

    #[test]
    fn a_symlink_is_written_through_and_stays_a_link() {
        let dir = TestDir::new("through");
        fs::create_dir(dir.join("real")).unwrap();
        fs::write(dir.join("real/r.json"), "old").unwrap();
        symlink("real/r.json", dir.join("link")).unwrap();
        symlink("real/new.json", dir.join("dangling")).unwrap();
        write(&dir.join("link"), b"{}").unwrap();
        write(&dir.join("dangling"), b"[]").unwrap();
        for (link, target, bytes) in [("link", "real/r.json", "{}"), ("dangling", "real/new.json", "[]")] {
            assert!(fs::symlink_metadata(dir.join(link)).unwrap().file_type().is_symlink(), "{link}");
            assert_eq!(fs::read_to_string(dir.join(target)).unwrap(), bytes, "{target}");
        }
        // No temporary file is left, beside the link or the target.
        assert_eq!(dir.names(), ["dangling", "link", "real"]);
        let mut real: Vec<String> =
            fs::read_dir(dir.join("real")).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
        real.sort();
        assert_eq!(real, ["new.json", "r.json"]);
    }

    #[test]
    fn a_failed_encoder_leaves_the_old_file_and_no_temporary_file() {
        let dir = TestDir::new("failed");
        let path = dir.join("r.json");
        fs::write(&path, "old").unwrap();
        let result = write_with(&path, |w| {
            w.write_all(b"half").map_err(|source| OutputError::Io { path: path.clone(), source })?;
            Err(OutputError::Encode { path: path.clone(), message: "refused".into() })
        });
        assert!(matches!(result, Err(OutputError::Encode { .. })));
        assert_eq!(fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(dir.names(), ["r.json"]);
    }

    #[test]
    fn a_replaced_file_keeps_its_mode() {
        let dir = TestDir::new("mode");
        let path = dir.join("r.json");
        fs::write(&path, "old").unwrap();
        fs::set_permissions(&path, fs::Permissions::from_mode(0o640)).unwrap();
        write(&path, b"new").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o640);
    }

    #[test]
    fn special_files_are_written_in_place() {
        // A character device (a null device of the test's own as root, see
        // `null_device`): accepted, written, and still a device.
        let dir = TestDir::new("special");
        if let Some(null) = null_device(&dir.0) {
            assert_eq!(check_writable(&null).unwrap(), OutputTarget::Special { path: null.clone() });
            write(&null, b"{}").unwrap();
            write(&null, b"again").unwrap();
            assert!(fs::symlink_metadata(&null).unwrap().file_type().is_char_device(), "{}", null.display());
        }
        assert!(fs::symlink_metadata("/dev/null").unwrap().file_type().is_char_device());
        // A FIFO: its reader gets the bytes, and it stays a FIFO.
        let fifo = dir.join("pipe");
        if !mkfifo(&fifo) {
            return;
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || fs::read(fifo).unwrap())
        };
        write(&fifo, b"through the pipe").unwrap();
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    }

    #[test]
    fn an_output_folder_is_created_once_its_parent_exists() {
        let dir = TestDir::new("folder");
        fs::write(dir.join("file"), "").unwrap();
        prepare_folder(&dir.join("out")).unwrap();
        assert!(dir.join("out").is_dir());
        prepare_folder(&dir.join("out")).unwrap();
        let cases = [
            ("file", OutputError::FileInTheWay { path: dir.join("file") }.to_string()),
            ("a/b", OutputError::FolderMissing { path: dir.join("a/b"), folder: dir.join("a") }.to_string()),
        ];
        for (name, expected) in cases {
            assert_eq!(prepare_folder(&dir.join(name)).unwrap_err().to_string(), expected, "{name}");
        }
        assert!(!dir.join("a").exists());
        assert_eq!(dir.names(), ["file", "out"]);
    }
}

/// What the tests of this module and of [`crate::output`] share: a
/// temporary folder, FIFOs, and a character device safe to write as a path.
#[cfg(test)]
pub(crate) mod test_support {
    use super::{Ordering, TEMP_COUNTER};
    use std::fs;
    use std::path::{Path, PathBuf};

    /// A fresh folder under the system's temporary folder, removed on drop
    /// (this crate has no `tempfile` dependency).
    pub(crate) struct TestDir(pub(crate) PathBuf);

    impl TestDir {
        pub(crate) fn new(tag: &str) -> TestDir {
            let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
            let dir = std::env::temp_dir().join(format!("rayorder-output-{tag}-{}-{n}", std::process::id()));
            let _ = fs::remove_dir_all(&dir);
            fs::create_dir_all(&dir).unwrap();
            TestDir(fs::canonicalize(&dir).unwrap())
        }

        pub(crate) fn join(&self, name: &str) -> PathBuf {
            self.0.join(name)
        }

        /// The names in the folder, sorted (to see stray temporary files).
        pub(crate) fn names(&self) -> Vec<String> {
            let mut names: Vec<String> =
                fs::read_dir(&self.0).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
            names.sort();
            names
        }
    }

    impl Drop for TestDir {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    /// `mkfifo PATH`; false where the tool is missing.
    pub(crate) fn mkfifo(path: &Path) -> bool {
        std::process::Command::new("mkfifo").arg(path).status().is_ok_and(|s| s.success())
    }

    /// Whether this process runs as root (effective uid 0), from
    /// `/proc/self/status`, else `id -u`.
    fn is_root() -> bool {
        if let Ok(status) = fs::read_to_string("/proc/self/status") {
            if let Some(uids) = status.lines().find_map(|l| l.strip_prefix("Uid:")) {
                return uids.split_whitespace().nth(1) == Some("0");
            }
        }
        std::process::Command::new("id")
            .arg("-u")
            .output()
            .is_ok_and(|out| String::from_utf8_lossy(&out.stdout).trim() == "0")
    }

    /// A character device to write as a path, such that a regression that
    /// replaced it (renamed a file over it) cannot damage the machine: as
    /// root, a node `null` made in `dir` with `mknod PATH c 1 3` (the
    /// numbers of `/dev/null`), for root could rename over `/dev/null`
    /// itself; otherwise `/dev/null`, which a non-root process cannot
    /// replace (such a regression fails instead). `None` as root where no
    /// usable node can be made (no `CAP_MKNOD`, a `nodev` mount): the
    /// caller skips the writes rather than risk the real one.
    pub(crate) fn null_device(dir: &Path) -> Option<PathBuf> {
        if !is_root() {
            return Some(PathBuf::from("/dev/null"));
        }
        let node = dir.join("null");
        let made =
            std::process::Command::new("mknod").arg(&node).args(["c", "1", "3"]).status().is_ok_and(|s| s.success());
        if made && fs::OpenOptions::new().append(true).open(&node).is_ok() {
            Some(node)
        } else {
            eprintln!("no null device can be made in {}: skipping the writes to one", dir.display());
            None
        }
    }
}
