//! Loader inputs from fuzzing (`scripts/fuzz.sh`): every file in `tests/fuzz-regressions/FORMAT/`
//! once crashed, hung or exhausted memory, and must now load or be refused with an error. The
//! fuzzers' valid seeds (`fuzz/seeds/FORMAT/valid-*`) must load.

use std::path::{Path, PathBuf};

use vsao::scene::{Format, Scene};

const FORMATS: [(&str, Format); 3] = [("obj", Format::Obj), ("ply", Format::Ply), ("gltf", Format::Gltf)];

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> =
        std::fs::read_dir(dir).map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file()).collect()).unwrap_or_default();
    v.sort();
    v
}

/// What loading a finding gives.
#[derive(Debug, PartialEq)]
enum Outcome {
    Refused,
    Loaded { triangles: usize },
}

/// Every finding, by format folder and file name, with its outcome. The folders must hold these
/// files and no others: a finding added to a folder is added here, and a folder that went missing
/// or empty fails rather than passing with nothing tested. No PLY input has been found yet.
const FINDINGS: [(&str, &str, Outcome); 4] = [
    ("obj", "tobj-normal-index-overflow.obj", Outcome::Refused),
    ("gltf", "gltf-glb-length-under-header.glb", Outcome::Refused),
    ("gltf", "gltf-json-position-accessor-out-of-range.gltf", Outcome::Refused),
    ("gltf", "gltf-position-accessor-vec2.gltf", Outcome::Refused),
];

#[test]
fn fuzz_findings_are_refused_or_loaded_without_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    assert!(root.is_dir(), "the findings' folder {} is missing", root.display());
    let mut tested = 0;
    for (dir, format) in FORMATS {
        let expected: Vec<&(&str, &str, Outcome)> = FINDINGS.iter().filter(|(d, _, _)| *d == dir).collect();
        let folder = root.join(dir);
        if !expected.is_empty() {
            assert!(folder.is_dir(), "{} is missing: it holds {} findings", folder.display(), expected.len());
        }
        let found = files(&folder);
        let names: Vec<String> = found.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
        let mut listed: Vec<&str> = expected.iter().map(|(_, n, _)| *n).collect();
        listed.sort();
        assert_eq!(names, listed, "{}: the files on disk against FINDINGS", folder.display());
        for (path, name) in found.iter().zip(&names) {
            let (_, _, outcome) = expected.iter().find(|(_, n, _)| *n == name.as_str()).expect("listed, as checked above");
            let bytes = std::fs::read(path).unwrap();
            // A panic fails the test, a hang times it out; the outcome is the one recorded.
            let got = match Scene::from_bytes(format, &bytes, "regression") {
                Ok(s) => Outcome::Loaded { triangles: s.mesh.triangle_count() },
                Err(e) => {
                    eprintln!("{}: refused: {e}", path.display());
                    Outcome::Refused
                }
            };
            assert_eq!(&got, outcome, "{name}");
            tested += 1;
        }
    }
    assert_eq!(tested, FINDINGS.len(), "every finding");
    eprintln!("{tested} findings replayed");
}

/// Triangles in each seed: the unit cube's 12, one more in a second OBJ group, and two strips
/// of two triangles in the binary PLY.
const SEED_TRIANGLES: [(&str, usize); 6] = [
    ("valid-cube.obj", 12),
    ("valid-groups.obj", 13),
    ("valid-cube-ascii.ply", 12),
    ("valid-strips-binary.ply", 4),
    ("valid-embedded.gltf", 12),
    ("valid-cube.glb", 12),
];

#[test]
fn fuzz_seeds_load() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds");
    let mut loaded = 0;
    for (dir, format) in FORMATS {
        for path in files(&root.join(dir)) {
            let bytes = std::fs::read(&path).unwrap();
            let s = Scene::from_bytes(format, &bytes, "seed").unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let expected = SEED_TRIANGLES.iter().find(|(n, _)| *n == name).unwrap_or_else(|| panic!("{name}: no expected count")).1;
            assert_eq!(s.mesh.triangle_count(), expected, "{name}");
            loaded += 1;
        }
    }
    assert_eq!(loaded, SEED_TRIANGLES.len(), "every valid seed");
}
