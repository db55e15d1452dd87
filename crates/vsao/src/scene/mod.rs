//! Scenes: a triangle mesh in world space and, when the file has one, a camera.
//!
//! Loaders for OBJ, PLY (ASCII and binary, faces and triangle strips) and glTF 2.0, the built-in
//! procedural scenes, and the floor slab.

mod builtin;
#[cfg(feature = "loaders")]
mod gltf;
mod mesh;
#[cfg(feature = "loaders")]
mod obj;
#[cfg(feature = "loaders")]
mod ply;

use std::path::Path;

use glam::Vec3;

pub use builtin::{builtin, shapes, BUILTIN_SCENES, CLOSED_SCENES};
pub use mesh::{Bounds, Component, ComponentCounts, ComponentKind, Mesh, DEFAULT_CREASE_ANGLE_DEG, NEARLY_CLOSED_FRACTION};

use crate::camera::Camera;
use crate::error::{Error, Result};

/// Largest file a loader reads. Meshes far larger than the test models (igea is 3 MB) still fit;
/// the cap keeps a hostile path (a device file, say) from being read forever.
pub const MAX_FILE_BYTES: u64 = 2 << 30;
/// Largest vertex or triangle count a loader accepts, checked before anything is allocated.
pub const MAX_ELEMENTS: u64 = 1 << 28;

/// What the camera looks at.
#[derive(Clone, Debug)]
pub struct Scene {
    /// A short name for logs and stats: the file name or the built-in scene name.
    pub name: String,
    pub mesh: Mesh,
    /// The file's own camera (glTF's first camera), if it has one.
    pub camera: Option<Camera>,
    /// Edges used by one triangle only; see [`Mesh::boundary_edge_count`].
    pub boundary_edges: usize,
    /// What was wrong with the file beside its geometry (a missing material library, say), one
    /// line each: the geometry loaded anyway.
    pub warnings: Vec<String>,
}

impl Scene {
    /// Wraps a mesh, computing what the loaders report about it.
    pub fn from_mesh(name: impl Into<String>, mut mesh: Mesh) -> Result<Scene> {
        mesh.validate()?;
        mesh.orient_to_normals();
        let boundary_edges = mesh.boundary_edge_count();
        Ok(Scene { name: name.into(), mesh, camera: None, boundary_edges, warnings: Vec::new() })
    }

    /// Loads a built-in scene by name, or a file by extension: `.obj`, `.ply`, `.gltf`, `.glb`.
    pub fn load(spec: &str) -> Result<Scene> {
        if let Some(scene) = builtin(spec) {
            return Ok(scene);
        }
        Scene::load_file(Path::new(spec))
    }

    /// Loads a mesh file; see [`Scene::load`].
    pub fn load_file(path: &Path) -> Result<Scene> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let ext = match ext.as_deref() {
            Some(e @ ("obj" | "ply" | "gltf" | "glb")) => e.to_string(),
            _ => {
                return Err(Error::load(
                    path,
                    format!("unknown scene: not a built-in scene ({}) and not a .obj, .ply, .gltf or .glb file", BUILTIN_SCENES.join(", ")),
                ))
            }
        };
        let meta = std::fs::metadata(path).map_err(|e| Error::load(path, e))?;
        if !meta.is_file() {
            return Err(Error::load(path, "not a regular file"));
        }
        if meta.len() > MAX_FILE_BYTES {
            return Err(Error::load(path, format!("file is {} bytes, over the {MAX_FILE_BYTES}-byte limit", meta.len())));
        }
        let (parsed, warnings) = parse_file(path, &ext)?;
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let mut scene = Scene::from_parsed(name, parsed).map_err(|e| match e {
            Error::Scene(reason) => Error::load(path, reason),
            other => other,
        })?;
        scene.warnings = warnings;
        Ok(scene)
    }

    /// Parses a mesh file held in memory, as [`Scene::load_file`] does a file on disk. A `.gltf`'s
    /// external buffers cannot be found from memory (embedded and `.glb` buffers can).
    #[cfg(feature = "loaders")]
    pub fn from_bytes(format: Format, bytes: &[u8], name: &str) -> Result<Scene> {
        let (parsed, warnings) = match format {
            Format::Obj => obj::parse(bytes).map(|p| (p, obj::warnings(bytes, None))),
            Format::Ply => ply::parse(bytes).map(|p| (p, Vec::new())),
            Format::Gltf => gltf::parse(bytes, None),
        }
        .map_err(Error::Scene)?;
        let mut scene = Scene::from_parsed(name.to_string(), parsed)?;
        scene.warnings = warnings;
        Ok(scene)
    }

    /// Normals where the file has none, then the checks of [`Scene::from_mesh`].
    fn from_parsed(name: String, (mesh, camera, has_normals): (Mesh, Option<Camera>, bool)) -> Result<Scene> {
        let mut scene = if has_normals { Scene::from_mesh(name, mesh) } else { Scene::from_mesh_computing_normals(name, mesh) }?;
        // The file's planes, narrowed to the scene where they reach past it (Camera::clip_to).
        scene.camera = camera.map(|mut c| {
            c.clip_to(&scene.mesh.bounds());
            c
        });
        Ok(scene)
    }

    /// A scene of `mesh`'s positions and triangles, its normals (whatever it holds) computed as
    /// for a file without them: averaged across smooth edges only ([`DEFAULT_CREASE_ANGLE_DEG`]).
    /// The triangles are checked before the normals are computed from them.
    pub fn from_mesh_computing_normals(name: impl Into<String>, mut mesh: Mesh) -> Result<Scene> {
        mesh.normals = vec![Vec3::ZERO; mesh.positions.len()];
        mesh.validate()?;
        mesh.compute_normals(DEFAULT_CREASE_ANGLE_DEG);
        Scene::from_mesh(name, mesh)
    }

    /// The AO radius when none is given: [`DEFAULT_RADIUS_FRACTION`] of the diagonal of the
    /// scene's bounds.
    pub fn default_radius(&self) -> f32 {
        DEFAULT_RADIUS_FRACTION * self.mesh.bounds().extent().length()
    }

    /// The scene as `vsao render` sees it: the default camera and radius taken from the object
    /// itself, then, with `floor`, a floor added and near/far fitted around both.
    pub fn framed(mut self, floor: bool, aspect: f32) -> Framed {
        let default_radius = self.default_radius();
        let object = self.mesh.bounds();
        if floor {
            self.add_floor();
        }
        let camera = self.framing_camera(&object, floor, aspect);
        Framed { scene: self, camera, default_radius }
    }

    /// The camera [`Scene::framed`] takes for a scene whose object, before a floor was added
    /// (`floor`), had the bounds `object`: the file's own, else one framing the object for
    /// `aspect`; with a floor, near and far fitted around both.
    pub fn framing_camera(&self, object: &Bounds, floor: bool, aspect: f32) -> Camera {
        let mut camera = self.camera.unwrap_or_else(|| Camera::frame(object, aspect));
        if floor {
            camera.fit_near_far(&self.mesh.bounds());
        }
        camera
    }

    /// The camera to render with: the file's own, else one framing the scene for `aspect`.
    pub fn default_camera(&self, aspect: f32) -> Camera {
        self.camera.unwrap_or_else(|| Camera::frame(&self.mesh.bounds(), aspect))
    }

    /// Adds a closed slab just under the scene's bounding box, wider than the scene, so that
    /// scanned objects have something to cast contact occlusion on. It is left a small gap below
    /// the scene: touching closed solids would cancel in the parity voxelization.
    pub fn add_floor(&mut self) {
        let b = self.mesh.bounds();
        let size = b.extent().max_element().max(1e-3);
        let gap = FLOOR_GAP * size;
        let margin = Vec3::new(FLOOR_MARGIN * size, 0.0, FLOOR_MARGIN * size);
        let top = b.min.y - gap;
        let slab = shapes::cuboid(
            Vec3::new(b.min.x - margin.x, top - FLOOR_THICKNESS * size, b.min.z - margin.z),
            Vec3::new(b.max.x + margin.x, top, b.max.z + margin.z),
        );
        self.mesh.append(&slab);
    }

    /// One line for the user when the scene is not watertight, else `None`: its open parts are
    /// voxelized robustly (see `voxelize`), which is close to, but not, a solid's truth.
    pub fn watertight_warning(&self) -> Option<String> {
        (self.boundary_edges > 0).then(|| {
            let c = ComponentCounts::of(&self.mesh.components());
            format!(
                "note: {} has {} boundary edges (holes): of its {} components, {} are closed, {} nearly closed (voxelized \
                 by parity with the tails behind holes clipped) and {} open sheets (voxelized as thin shells)",
                self.name,
                self.boundary_edges,
                c.closed + c.open,
                c.closed,
                c.nearly_closed,
                c.sheets()
            )
        })
    }
}

/// What a loader parses from a file: the mesh, the file's camera, and whether the file had
/// normals for every vertex.
pub(crate) type Parsed = (Mesh, Option<Camera>, bool);

/// A mesh file of a known extension, parsed, with the loader's warnings.
#[cfg(feature = "loaders")]
fn parse_file(path: &Path, ext: &str) -> Result<(Parsed, Vec<String>)> {
    Ok(match ext {
        "obj" => obj::load(path)?,
        "ply" => (ply::load(path)?, Vec::new()),
        _ => gltf::load(path)?,
    })
}

/// Without the `loaders` feature no file is read.
#[cfg(not(feature = "loaders"))]
fn parse_file(path: &Path, ext: &str) -> Result<(Parsed, Vec<String>)> {
    Err(Error::load(path, format!("this build of vsao reads no .{ext} files (the `loaders` feature is off)")))
}

/// The mesh file formats vsao reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Obj,
    Ply,
    /// glTF 2.0 JSON or binary (GLB).
    Gltf,
}

/// A scene with the camera and AO radius it renders with by default (see [`Scene::framed`]).
pub struct Framed {
    pub scene: Scene,
    pub camera: Camera,
    pub default_radius: f32,
}

/// The default AO radius as a fraction of the scene's bounding-box diagonal.
pub const DEFAULT_RADIUS_FRACTION: f32 = 0.08;

/// Gap between a scene and its floor, as a fraction of the scene's largest extent.
const FLOOR_GAP: f32 = 0.002;
/// How far the floor reaches beyond the scene on each side, as a fraction of its largest extent.
const FLOOR_MARGIN: f32 = 0.6;
/// Floor thickness, as a fraction of the scene's largest extent.
const FLOOR_THICKNESS: f32 = 0.05;

/// Reads a whole file, mapping the I/O error onto the path.
#[cfg(feature = "loaders")]
fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::load(path, e))
}
