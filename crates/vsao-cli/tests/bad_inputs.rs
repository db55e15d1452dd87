//! Runs the `tests/bad-inputs/` corpus: each case must exit with its recorded status, print one
//! line on stderr containing its recorded substring, and leave no output file behind.

use std::path::Path;
use std::process::Command;

#[test]
fn bad_input_corpus() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-inputs");
    let cases = std::fs::read_to_string(dir.join("cases.tsv")).unwrap();
    let mut failures = Vec::new();
    let mut count = 0;
    for line in cases.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let cols: Vec<&str> = line.split('\t').collect();
        assert_eq!(cols.len(), 5, "malformed case line: {line}");
        let (name, status, needle, env, args) = (cols[0], cols[1].parse::<i32>().unwrap(), cols[2], cols[3], cols[4]);
        let out = tempfile::tempdir().unwrap();
        let args: Vec<String> =
            args.split(' ').map(|a| a.replace("{dir}", dir.to_str().unwrap()).replace("{out}", out.path().to_str().unwrap())).collect();
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_vsao"));
        cmd.args(&args);
        if env != "-" {
            for kv in env.split(' ') {
                let (k, v) = kv.split_once('=').unwrap();
                cmd.env(k, v);
            }
        }
        let result = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&result.stderr);
        // The Vulkan loader and Mesa may print their own lines; ours start with "vsao:" or come
        // from clap ("error:"), and there must be exactly one.
        let ours: Vec<&str> = stderr
            .lines()
            .filter(|l| l.starts_with("vsao: error") || l.starts_with("error: "))
            .filter(|l| !l.contains("XDG_RUNTIME_DIR"))
            .collect();
        let left: Vec<_> = std::fs::read_dir(out.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        let code = result.status.code();
        if code != Some(status) || ours.len() != 1 || !ours[0].contains(needle) || !left.is_empty() {
            failures.push(format!(
                "{name}: exit {code:?} (want {status}), messages {ours:?} (want one containing {needle:?}), files left {left:?}"
            ));
        }
        count += 1;
    }
    assert!(count >= 30, "only {count} cases");
    assert!(failures.is_empty(), "{} of {count} cases failed:\n{}", failures.len(), failures.join("\n"));
}
