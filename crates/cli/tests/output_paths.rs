//! Outputs go where the user points them (issue 14 item 6), on the real
//! binary: `--report` through a symlink (the link stays, its target gets
//! the JSON), into a FIFO (its reader gets the JSON, it stays a FIFO), to
//! `-` and `/dev/stdout` (standard output holds the JSON alone), to a
//! null device (still a device; as root one made in the test's folder, not
//! the machine's `/dev/null`); and every output that cannot be written
//! (a folder, a missing folder, a file in the way, two outputs on one
//! file) refused before any work, with the path in the message.

use std::fs;
use std::os::unix::fs::{symlink, FileTypeExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::mpsc;
use std::time::Duration;

fn rayorder() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rayorder"))
}

/// A 16 x 16, 1 spp CPU render of the corner scene with `extra` flags.
fn render(extra: &[&str]) -> Output {
    rayorder()
        .args(["render", "--scene", "builtin:corner", "--width", "16", "--height", "16", "--spp", "1"])
        .args(["--backend", "cpu"])
        .args(extra)
        .output()
        .unwrap()
}

fn ok(out: &Output) {
    assert!(out.status.success(), "exit {:?}: {}", out.status.code(), String::from_utf8_lossy(&out.stderr));
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `bytes` as a frame report: JSON with the 16 x 16 frame's keys.
fn assert_report(bytes: &[u8], what: &str) {
    let json: serde_json::Value =
        serde_json::from_slice(bytes).unwrap_or_else(|e| panic!("{what}: not JSON ({e}): {bytes:?}"));
    assert_eq!(json["width"], 16, "{what}");
    assert!(json["ao_checksum"].is_string(), "{what}");
}

fn is_symlink(p: &Path) -> bool {
    fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink())
}

#[test]
fn a_report_through_a_symlink_lands_in_its_target_and_the_link_stays() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::create_dir(d.join("real")).unwrap();
    fs::write(d.join("real/old.json"), "old").unwrap();
    symlink("real/old.json", d.join("old-link")).unwrap();
    let absolute = d.join("real/absolute.json");
    // (link, what it points to, where the JSON must land): an existing
    // target, a chain of two links, a dangling link (its target is
    // created), an absolute dangling link.
    let cases: [(&str, &Path, &str); 4] = [
        ("link", Path::new("real/old.json"), "real/old.json"),
        ("chain", Path::new("old-link"), "real/old.json"),
        ("dangling", Path::new("real/new.json"), "real/new.json"),
        ("absolute", &absolute, "real/absolute.json"),
    ];
    for (link, points_to, target) in cases {
        symlink(points_to, d.join(link)).unwrap();
        ok(&render(&["--report", path(&d.join(link))]));
        assert!(is_symlink(&d.join(link)), "{link} was replaced by a file");
        assert_report(&fs::read(d.join(target)).unwrap(), link);
    }
    assert!(is_symlink(&d.join("old-link")));
    // Nothing but the targets in their folder: no temporary file is left.
    let mut names: Vec<String> =
        fs::read_dir(d.join("real")).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    assert_eq!(names, ["absolute.json", "new.json", "old.json"]);
}

#[test]
fn a_report_into_a_fifo_reaches_its_reader_and_the_fifo_stays() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("report.fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success(), "mkfifo");
    let (tx, rx) = mpsc::channel();
    {
        let fifo = fifo.clone();
        // Blocks until the writer opens the pipe, then reads to its end.
        std::thread::spawn(move || tx.send(fs::read(fifo)));
    }
    ok(&render(&["--report", path(&fifo)]));
    let bytes = rx.recv_timeout(Duration::from_secs(60)).expect("the reader got nothing").unwrap();
    assert_report(&bytes, "the FIFO's reader");
    assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "the FIFO was replaced");
}

#[test]
fn a_report_to_standard_output_is_all_it_holds() {
    let mut names = vec!["-"];
    // Another name of descriptor 1 (here a pipe): written through, not replaced.
    if Path::new("/dev/stdout").exists() {
        names.push("/dev/stdout");
    }
    for name in names {
        let out = render(&["--report", name]);
        ok(&out);
        assert_report(&out.stdout, name);
        // The run's messages are on stderr.
        assert!(String::from_utf8_lossy(&out.stderr).contains("AO Mrays/s"), "{name}");
    }
}

/// Whether this process runs as root (effective uid 0), from
/// `/proc/self/status`, else `id -u`.
fn is_root() -> bool {
    if let Ok(status) = fs::read_to_string("/proc/self/status") {
        if let Some(uids) = status.lines().find_map(|l| l.strip_prefix("Uid:")) {
            return uids.split_whitespace().nth(1) == Some("0");
        }
    }
    Command::new("id").arg("-u").output().is_ok_and(|out| String::from_utf8_lossy(&out.stdout).trim() == "0")
}

/// A character device for the outputs, such that a regression that
/// replaced it (renamed a file over it) cannot damage the machine: as root,
/// a node `null` made in `dir` with `mknod PATH c 1 3` (the numbers of
/// `/dev/null`), for root could rename over `/dev/null` itself; otherwise
/// `/dev/null`, which a non-root process cannot replace (such a regression
/// fails instead). `None` as root where no usable node can be made (no
/// `CAP_MKNOD`, a `nodev` mount): the test skips the run rather than risk
/// the real one.
fn null_device(dir: &Path) -> Option<PathBuf> {
    if !is_root() {
        return Some(PathBuf::from("/dev/null"));
    }
    let node = dir.join("null");
    let made = Command::new("mknod").arg(&node).args(["c", "1", "3"]).status().is_ok_and(|s| s.success());
    if made && fs::OpenOptions::new().append(true).open(&node).is_ok() {
        Some(node)
    } else {
        eprintln!("no null device can be made in {}: skipping the run", dir.display());
        None
    }
}

#[test]
fn dev_null_takes_the_outputs_and_stays_a_device() {
    let dir = tempfile::tempdir().unwrap();
    if let Some(null) = null_device(dir.path()) {
        let n = path(&null);
        let out = render(&["--report", n, "--out-ao", n, "--out-png", n]);
        ok(&out);
        assert!(out.stdout.is_empty());
        assert!(fs::symlink_metadata(&null).unwrap().file_type().is_char_device(), "{n} was replaced");
    }
    assert!(fs::symlink_metadata("/dev/null").unwrap().file_type().is_char_device());
}

#[test]
fn merge_tiles_writes_the_exr_to_standard_output() {
    let dir = tempfile::tempdir().unwrap();
    let tile = dir.path().join("tile.exr");
    ok(&render(&["--out-ao", path(&tile)]));
    let out = rayorder().args(["merge-tiles", "--out", "-", path(&tile)]).output().unwrap();
    ok(&out);
    // The EXR magic number, and the summary on stderr instead.
    assert_eq!(&out.stdout[..4], &[0x76, 0x2f, 0x31, 0x01]);
    assert_eq!(out.stdout, fs::read(&tile).unwrap());
    assert!(String::from_utf8_lossy(&out.stderr).contains("merged 1 tiles"));
}

#[test]
fn outputs_that_cannot_be_written_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::create_dir(d.join("folder")).unwrap();
    fs::write(d.join("file"), "keep").unwrap();
    let p = |name: &str| d.join(name).to_str().unwrap().to_string();
    let render_args = |extra: &[String]| -> Vec<String> {
        let mut args: Vec<String> = ["render", "--scene", "builtin:corner", "--width", "16", "--height", "16"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        args.extend(["--spp", "1", "--backend", "cpu", "--out-png"].map(String::from));
        // A second output that must not appear: nothing was rendered.
        args.push(p("side.png"));
        args.extend(extra.iter().cloned());
        args
    };
    // (what, arguments, text the message must hold).
    let cases: Vec<(&str, Vec<String>, Vec<String>)> = vec![
        (
            "--report a folder",
            render_args(&["--report".into(), p("folder")]),
            vec![format!("--report: {}: is a folder", p("folder"))],
        ),
        (
            "--report in a missing folder",
            render_args(&["--report".into(), p("missing/r.json")]),
            vec![format!("--report: {}: folder {} does not exist", p("missing/r.json"), p("missing"))],
        ),
        (
            "--out-ao under a file",
            render_args(&["--out-ao".into(), p("file/ao.exr")]),
            vec![format!("--out-ao: {}: {} is not a folder", p("file/ao.exr"), p("file"))],
        ),
        (
            "--report a symlink to a folder",
            {
                symlink("folder", d.join("to-folder")).unwrap();
                render_args(&["--report".into(), p("to-folder")])
            },
            vec![format!("{}: is a folder", p("to-folder"))],
        ),
        (
            "two outputs on one file",
            render_args(&["--out-ao".into(), p("same"), "--report".into(), p("same")]),
            vec!["--out-ao and --report both write".into(), p("same")],
        ),
        (
            "two outputs on standard output",
            render_args(&["--out-ao".into(), "-".into(), "--report".into(), "-".into()]),
            vec!["--out-ao and --report both write standard output".into()],
        ),
        (
            "merge-tiles --out a folder",
            vec!["merge-tiles".into(), "--out".into(), p("folder"), p("no-such-tile.exr")],
            vec![format!("--out: {}: is a folder", p("folder"))],
        ),
        (
            "scenes --export into a missing folder",
            vec!["scenes".into(), "--export".into(), "corner".into(), p("missing/c.obj")],
            vec![format!("{}: folder {} does not exist", p("missing/c.obj"), p("missing"))],
        ),
        (
            "bench --out an existing file",
            vec!["bench".into(), "--quick".into(), "--backend".into(), "cpu".into(), "--out".into(), p("file")],
            vec![format!("--out: {}: exists and is not a folder", p("file"))],
        ),
        (
            "bench --out in a missing folder",
            vec!["bench".into(), "--quick".into(), "--backend".into(), "cpu".into(), "--out".into(), p("a/b")],
            vec![format!("--out: {}: folder {} does not exist", p("a/b"), p("a"))],
        ),
    ];
    for (what, args, needles) in cases {
        let out = rayorder().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{what}: {stderr}");
        for needle in &needles {
            assert!(stderr.contains(needle.as_str()), "{what}: {stderr:?} lacks {needle:?}");
        }
        // Refused before the scene was loaded or a frame planned.
        for later in ["tiles:", "adapter:", "AO Mrays/s"] {
            assert!(!stderr.contains(later), "{what}: work started: {stderr}");
        }
        assert!(out.stdout.is_empty(), "{what}");
    }
    // Nothing was written or created, and the file in the way is intact.
    let mut names: Vec<String> =
        fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    assert_eq!(names, ["file", "folder", "to-folder"]);
    assert_eq!(fs::read_to_string(d.join("file")).unwrap(), "keep");
    assert_eq!(fs::read_dir(d.join("folder")).unwrap().count(), 0);
}
