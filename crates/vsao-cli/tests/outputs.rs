//! What an output path can be, and that nothing already there is destroyed: FIFOs, symbolic links,
//! standard output, the command's own inputs, two outputs on one path, a full filesystem and a
//! device that fails on write. Every case runs in a temporary folder, never on /dev. The device
//! and the full filesystem need root (as in CI) and fail, naming what is missing, without it.

#![cfg(unix)]

use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::{Command, Output};

const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

fn vsao(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vsao")).args(args).output().unwrap()
}

fn render_to(out: &str) -> Output {
    vsao(&["render", "plane", "--size", "32x24", "--samples", "2", "-o", out])
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// One line of error on stderr and a non-zero exit.
fn assert_refused(o: &Output, needle: &str) {
    assert!(!o.status.success(), "expected a refusal, got success");
    let err = stderr(o);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("vsao: error:")).collect();
    assert_eq!(lines.len(), 1, "one error line expected: {err}");
    assert!(lines[0].contains(needle), "{:?} lacks {needle:?}", lines[0]);
}

fn is_png(bytes: &[u8]) -> bool {
    bytes.starts_with(PNG_SIGNATURE) && vsao::image_io::read_png_bytes(bytes).is_ok()
}

#[test]
fn a_fifo_gets_the_bytes_and_stays_a_fifo() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("ao.png");
    make(Command::new("mkfifo").arg(&fifo), "mkfifo (coreutils) to make a FIFO");
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    let o = render_to(fifo.to_str().unwrap());
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = reader.join().unwrap();
    assert!(is_png(&bytes), "the reader got {} bytes, not a PNG", bytes.len());
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "the FIFO was replaced");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "nothing else may be left in the folder");
}

#[test]
fn a_symlink_stays_and_its_target_holds_the_image() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("elsewhere")).unwrap();
    let target = dir.path().join("elsewhere/real.png");
    std::fs::write(&target, b"old").unwrap();
    let link = dir.path().join("link.png");
    std::os::unix::fs::symlink("elsewhere/real.png", &link).unwrap();
    let o = render_to(link.to_str().unwrap());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced");
    assert_eq!(std::fs::read_link(&link).unwrap(), Path::new("elsewhere/real.png"));
    assert!(is_png(&std::fs::read(&target).unwrap()), "the target does not hold the image");
    // A dangling link is created through, as cp does.
    let dangling = dir.path().join("dangling.png");
    std::os::unix::fs::symlink("elsewhere/new.png", &dangling).unwrap();
    let o = render_to(dangling.to_str().unwrap());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(&dangling).unwrap().file_type().is_symlink());
    assert!(is_png(&std::fs::read(dir.path().join("elsewhere/new.png")).unwrap()));
}

#[test]
fn dash_is_standard_output() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_vsao"))
        .args(["render", "plane", "--size", "32x24", "--samples", "2", "-o", "-"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(is_png(&o.stdout), "stdout holds {} bytes, not a PNG", o.stdout.len());
    assert!(stderr(&o).contains("mean visibility"), "the human-readable line goes to stderr");
    assert!(!dir.path().join("-").exists(), "a file named - was created");
    // JSON to standard output: the metrics, nothing else, on stdout.
    let a = dir.path().join("a.png");
    assert!(render_to(a.to_str().unwrap()).status.success());
    let o = vsao(&["compare", a.to_str().unwrap(), a.to_str().unwrap(), "--json", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is one JSON document");
    assert_eq!(j["mae"], 0.0);
    // Two outputs cannot both be standard output.
    let o = vsao(&["render", "plane", "--size", "32x24", "-o", "-", "--stats", "-"]);
    assert_refused(&o, "standard output");
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("tri.obj");
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(&mesh, text).unwrap();
    let o = vsao(&["render", mesh.to_str().unwrap(), "--size", "16x16", "-o", mesh.to_str().unwrap()]);
    assert_refused(&o, "is an input of this command");
    assert_eq!(std::fs::read_to_string(&mesh).unwrap(), text);
    // Through a link to it, too.
    let link = dir.path().join("out.png");
    std::os::unix::fs::symlink(&mesh, &link).unwrap();
    let o = vsao(&["render", mesh.to_str().unwrap(), "--size", "16x16", "-o", link.to_str().unwrap()]);
    assert_refused(&o, "is an input of this command");
    assert_eq!(std::fs::read_to_string(&mesh).unwrap(), text);
    // compare's images and its depth are inputs.
    let a = dir.path().join("a.png");
    assert!(render_to(a.to_str().unwrap()).status.success());
    let before = std::fs::read(&a).unwrap();
    let o = vsao(&["compare", a.to_str().unwrap(), a.to_str().unwrap(), "--heatmap", a.to_str().unwrap()]);
    assert_refused(&o, "is an input of this command");
    assert_eq!(std::fs::read(&a).unwrap(), before);
}

#[test]
fn two_outputs_on_one_path_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("x.png");
    let other = dir.path().join("./x.png");
    let o = vsao(&["render", "plane", "--size", "16x16", "-o", p.to_str().unwrap(), "--shaded", other.to_str().unwrap()]);
    assert_refused(&o, "are the same file");
    assert!(!p.exists(), "nothing may be written");
}

/// A device that fails every write, made in the temporary folder (the same device as /dev/full):
/// the error is reported and the node stays a device. Linux's numbers for that device; making a
/// node needs root (CAP_MKNOD) and a temporary folder on a filesystem that allows devices.
#[test]
#[cfg_attr(not(target_os = "linux"), ignore = "1, 7 is /dev/full's device number on Linux only")]
fn a_device_that_fails_on_write_reports_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full");
    make(Command::new("mknod").arg(&full).args(["c", "1", "7"]), "root (CAP_MKNOD) and mknod (coreutils) to make a device node");
    // The node must be the device, not a file a nodev mount lets through or refuses to open.
    let probe = std::fs::OpenOptions::new().write(true).open(&full).and_then(|mut f| std::io::Write::write_all(&mut f, b"x"));
    assert!(
        probe.as_ref().is_err_and(|e| e.kind() == std::io::ErrorKind::StorageFull),
        "the node in {} does not behave as /dev/full (write: {probe:?}); the temporary folder needs a filesystem that \
         allows devices (not mounted nodev): set TMPDIR to one",
        dir.path().display()
    );
    let o = render_to(full.to_str().unwrap());
    assert_refused(&o, "No space left on device");
    assert!(std::fs::symlink_metadata(&full).unwrap().file_type().is_char_device(), "the device node was replaced");
}

/// A filesystem too small for the image: an error, and no file left behind. Mounting needs root
/// (CAP_SYS_ADMIN) and Linux's tmpfs.
#[test]
#[cfg_attr(not(target_os = "linux"), ignore = "mounts a Linux tmpfs")]
fn a_full_filesystem_gives_an_error_and_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    make(
        Command::new("mount").args(["-t", "tmpfs", "-o", "size=4k"]).arg("tmpfs").arg(dir.path()),
        "root (CAP_SYS_ADMIN) and mount (util-linux) to mount a 4 KiB tmpfs",
    );
    let mounted = Unmount(dir.path());
    let out = dir.path().join("big.png");
    // 512² of 16-bit grey + alpha: far over 4 KiB even compressed, for a scene with AO.
    let o = vsao(&["render", "default", "--size", "512x512", "--samples", "2", "-o", out.to_str().unwrap()]);
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    drop(mounted);
    assert_refused(&o, "big.png");
    assert!(left.is_empty(), "files left behind: {left:?}");
}

/// Runs a command that sets up a test's environment; a failure names what the test `needs`.
#[track_caller]
fn make(cmd: &mut Command, needs: &str) {
    let result = cmd.output();
    let why = match &result {
        Ok(o) if o.status.success() => return,
        Ok(o) => format!("{}: {}", o.status, stderr(o).trim()),
        Err(e) => e.to_string(),
    };
    panic!("this test needs {needs}: {cmd:?} failed ({why})");
}

/// Unmounts a folder when dropped, so that a failing test leaves no mount behind.
struct Unmount<'a>(&'a Path);

impl Drop for Unmount<'_> {
    fn drop(&mut self) {
        let done = Command::new("umount").arg(self.0).status();
        if !done.as_ref().is_ok_and(|s| s.success()) && !std::thread::panicking() {
            panic!("umount {} failed: {done:?}", self.0.display());
        }
    }
}
