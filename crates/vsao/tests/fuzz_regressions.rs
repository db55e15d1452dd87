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

#[test]
fn fuzz_findings_are_refused_or_loaded_without_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    for (dir, format) in FORMATS {
        for path in files(&root.join(dir)) {
            let bytes = std::fs::read(&path).unwrap();
            // Either outcome is fine; a panic fails the test, a hang times it out.
            match Scene::from_bytes(format, &bytes, "regression") {
                Ok(s) => eprintln!("{}: loaded, {} triangles", path.display(), s.mesh.triangle_count()),
                Err(e) => eprintln!("{}: refused: {e}", path.display()),
            }
        }
    }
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
