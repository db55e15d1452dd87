//! `vsao._vsao`: the Python module behind the `vsao` package (`python/vsao/`).
//!
//! Scenes, cameras and a renderer as Python classes, images as NumPy arrays: AO and depth as
//! float32 `(H, W)`, normals as `(H, W, 3)`, NaN where no geometry covers the pixel. Each call that
//! renders, traces or reads a file releases the GIL. The library's errors become `ValueError`
//! (bad input: a file, an array, a setting), `RuntimeError` (no adapter, a GPU error) or `OSError`
//! (an image that cannot be written or read), with the library's one-line message; a setting's
//! name in a message is its keyword here.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use vsao::error::Param;
use vsao::glam::Vec3;
use vsao::image_io::AoImage;
use vsao::reference::RayScene;
use vsao::scene::{Bounds, Mesh};
use vsao::settings::Preset;

mod settings;
use settings::{int_setting, setting_keywords, setting_table, settings_of};
use vsao::{Error, GpuContext, Method, SceneGeometry, View};

/// The largest image side a call accepts before asking the adapter (which may allow less).
const MAX_SIDE: i64 = 16384;
/// Scenes whose GPU geometry a renderer keeps between calls (with its world grid).
const CACHED_SCENES: usize = 4;
/// Rays a pixel of `reference` when not given.
const DEFAULT_SPP: u32 = 64;
/// What `render(outputs=…)` can return.
const OUTPUTS: [&str; 3] = ["ao", "depth", "normals"];

/// A setting's keyword here: the library's name for it, but the field of view, which is `fov`.
fn keyword(param: Param) -> &'static str {
    match param {
        Param::Fov => "fov",
        p => p.name(),
    }
}

/// The Python exception for a library error: its one line, a setting named by its keyword.
fn py_err(e: Error) -> PyErr {
    let line = e.line(|p| format!("`{}`", keyword(p)));
    match e {
        Error::Adapter(_) | Error::Unsupported { .. } | Error::Gpu(_) | Error::NoFrame => PyRuntimeError::new_err(line),
        Error::Io { .. } => PyOSError::new_err(line),
        Error::Load { .. } | Error::Scene(_) | Error::Invalid { .. } | Error::Setting(_) => PyValueError::new_err(line),
    }
}

fn value_error(line: impl Into<String>) -> PyErr {
    PyValueError::new_err(line.into())
}

/// Runs `f` with the GIL released. A panic in the library (a bug) becomes a `RuntimeError`
/// naming it instead of crossing into Python.
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> vsao::Result<T> + Send) -> PyResult<T> {
    match py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))) {
        Ok(result) => result.map_err(py_err),
        Err(panic) => {
            let what =
                panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned()).unwrap_or_default();
            Err(PyRuntimeError::new_err(format!("vsao: internal error (a bug): {what}")))
        }
    }
}

/// Numbers each scene, so that a renderer can keep its GPU copy between calls.
static NEXT_SCENE_ID: AtomicU64 = AtomicU64::new(1);

/// A triangle mesh in world space, with what `vsao render` frames it by.
#[pyclass(frozen, module = "vsao", name = "Scene")]
struct PyScene {
    scene: Arc<vsao::Scene>,
    id: u64,
    /// The bounds of the object before a floor was added: the default camera frames these.
    object_bounds: Bounds,
    /// 8% of the object's diagonal, as the CLI's default radius.
    default_radius: f32,
    floor: bool,
    /// The ray tracer's BVH, built on the first `reference` call.
    rays: Mutex<Option<Arc<RayScene>>>,
}

impl PyScene {
    fn new(py: Python<'_>, mut scene: vsao::Scene, floor: bool) -> PyResult<PyScene> {
        for w in &scene.warnings {
            let line = std::ffi::CString::new(format!("{}: {w}", scene.name).replace('\0', " ")).unwrap_or_default();
            PyErr::warn(py, &py.get_type::<PyUserWarning>(), &line, 1)?;
        }
        let object_bounds = scene.mesh.bounds();
        let default_radius = scene.default_radius();
        if floor {
            scene.add_floor();
        }
        Ok(PyScene {
            scene: Arc::new(scene),
            id: NEXT_SCENE_ID.fetch_add(1, Ordering::Relaxed),
            object_bounds,
            default_radius,
            floor,
            rays: Mutex::new(None),
        })
    }

    /// The camera `vsao render` takes for this scene at `aspect` ([`vsao::Scene::framing_camera`]).
    fn default_camera(&self, aspect: f32) -> vsao::Camera {
        self.scene.framing_camera(&self.object_bounds, self.floor, aspect)
    }

    fn rays(&self) -> vsao::Result<Arc<RayScene>> {
        let mut slot = self.rays.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(r) = slot.as_ref() {
            return Ok(r.clone());
        }
        let built = Arc::new(RayScene::new(&self.scene.mesh)?);
        *slot = Some(built.clone());
        Ok(built)
    }
}

/// `(N, 3)` rows of an array-like of `kind` (`'f'`: float32 or float64, `'i'`: any integer
/// type), in float64 or int64.
fn rows<'py, T: numpy::Element + Copy>(obj: &Bound<'py, PyAny>, what: &str, kind: char) -> PyResult<Vec<[T; 3]>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let array = np.call_method1("asarray", (obj,)).map_err(|e| value_error(format!("{what}: not an array ({e})")))?;
    let dtype = array.getattr("dtype")?;
    let dtype_kind: String = dtype.getattr("kind")?.extract()?;
    let dtype_name: String = dtype.getattr("name")?.extract()?;
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != 3 {
        return Err(value_error(format!("{what}: expected an array of shape (N, 3), got shape {shape:?}")));
    }
    let (target, accepted) = match kind {
        'f' if dtype_name == "float32" || dtype_name == "float64" => ("float64", true),
        'f' => ("float64", false),
        _ => ("int64", dtype_kind == "i" || dtype_kind == "u"),
    };
    if !accepted {
        let expected = if kind == 'f' { "float32 or float64" } else { "an integer type (int32, int64, …)" };
        return Err(value_error(format!("{what}: expected {expected}, got {dtype_name}")));
    }
    let converted = array.call_method1("astype", (target,))?;
    let typed: PyReadonlyArray2<'py, T> = converted.extract().map_err(|e| value_error(format!("{what}: {e}")))?;
    Ok(typed.as_array().rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

fn vec3s(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vec3>> {
    Ok(rows::<f64>(obj, what, 'f')?.into_iter().map(|[x, y, z]| Vec3::new(x as f32, y as f32, z as f32)).collect())
}

#[pymethods]
impl PyScene {
    /// A scene from arrays: `vertices` (N, 3) float32 or float64, `faces` (M, 3) integer vertex
    /// indices, and optionally `normals` (N, 3); without them normals are averaged across smooth
    /// edges only (split at 30°).
    #[staticmethod]
    #[pyo3(signature = (vertices, faces, normals=None, name="arrays", floor=false))]
    fn from_arrays(
        py: Python<'_>,
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
        normals: Option<&Bound<'_, PyAny>>,
        name: &str,
        floor: bool,
    ) -> PyResult<PyScene> {
        let positions = vec3s(vertices, "vertices")?;
        let mut indices = Vec::new();
        for (t, face) in rows::<i64>(faces, "faces", 'i')?.into_iter().enumerate() {
            for i in face {
                let i = u32::try_from(i).map_err(|_| value_error(format!("faces: index {i} of face {t} is not a vertex index")))?;
                indices.push(i);
            }
        }
        let given = normals.map(|n| vec3s(n, "normals")).transpose()?;
        if let Some(n) = &given {
            if n.len() != positions.len() {
                return Err(value_error(format!("normals: {} rows for {} vertices", n.len(), positions.len())));
            }
            if let Some(i) = n.iter().position(|v| !v.is_finite()) {
                return Err(value_error(format!("normals: row {i} is not finite")));
            }
        }
        let name = name.to_owned();
        let scene = detached(py, move || match given {
            // Unit normals, as the loaders make them.
            Some(n) => {
                vsao::Scene::from_mesh(name, Mesh { normals: n.iter().map(|v| v.normalize_or_zero()).collect(), positions, indices })
            }
            None => vsao::Scene::from_mesh_computing_normals(name, Mesh { normals: Vec::new(), positions, indices }),
        })?;
        PyScene::new(py, scene, floor)
    }

    /// A scene from a trimesh-like object: anything with `.vertices` and `.faces` arrays
    /// (trimesh is not imported).
    #[staticmethod]
    #[pyo3(signature = (mesh, name="trimesh", floor=false))]
    fn from_trimesh(py: Python<'_>, mesh: &Bound<'_, PyAny>, name: &str, floor: bool) -> PyResult<PyScene> {
        let field = |f: &str| mesh.getattr(f).map_err(|_| value_error(format!("from_trimesh: the object has no `.{f}`")));
        PyScene::from_arrays(py, &field("vertices")?, &field("faces")?, None, name, floor)
    }

    /// The file name, the built-in scene's name, or the name given.
    #[getter]
    fn name(&self) -> String {
        self.scene.name.clone()
    }
    #[getter]
    fn triangles(&self) -> usize {
        self.scene.mesh.triangle_count()
    }
    /// The vertex positions, (N, 3) float32 (a copy): where normals were computed, split at
    /// creases.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec3_array(py, &self.scene.mesh.positions)
    }
    /// The per-vertex normals, (N, 3) float32 (a copy).
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec3_array(py, &self.scene.mesh.normals)
    }
    /// The triangles, (M, 3) int64 vertex indices (a copy).
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let idx: Vec<i64> = self.scene.mesh.indices.iter().map(|&i| i as i64).collect();
        let rows = idx.len() / 3;
        Array2::from_shape_vec((rows, 3), idx).map_or_else(|_| py.None().into_bound(py), |a| a.into_pyarray(py).into_any())
    }
    /// The axis-aligned bounds, `((min x, y, z), (max x, y, z))`, floor included.
    #[getter]
    fn bounds(&self) -> ((f32, f32, f32), (f32, f32, f32)) {
        let b = self.scene.mesh.bounds();
        (b.min.into(), b.max.into())
    }
    /// The radius when none is given: 8% of the object's bounding-box diagonal (floor left out).
    #[getter]
    fn default_radius(&self) -> f32 {
        self.default_radius
    }
    /// Whether a floor slab was added under the object.
    #[getter]
    fn floor(&self) -> bool {
        self.floor
    }
    /// Edges used by one triangle only: 0 for a closed mesh.
    #[getter]
    fn boundary_edges(&self) -> usize {
        self.scene.boundary_edges
    }
    /// What was wrong in the file beside its geometry (also raised as warnings on load).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.scene.warnings.clone()
    }
    /// The file's own camera (glTF's first), or None.
    #[getter]
    fn camera(&self) -> Option<PyCamera> {
        self.scene.camera.map(PyCamera::from_library)
    }
    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, {} triangles{}, default radius {:.4})",
            self.scene.name,
            self.scene.mesh.triangle_count(),
            if self.floor { ", floor" } else { "" },
            self.default_radius
        )
    }
}

fn vec3_array<'py>(py: Python<'py>, v: &[Vec3]) -> Bound<'py, PyAny> {
    let flat: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
    Array2::from_shape_vec((v.len(), 3), flat).map_or_else(|_| py.None().into_bound(py), |a| a.into_pyarray(py).into_any())
}

/// Loads a built-in scene by name (`vsao.SCENES`) or a `.obj`, `.ply`, `.gltf` or `.glb` file;
/// `floor` adds a floor slab under it, as `vsao render --floor`.
#[pyfunction]
#[pyo3(signature = (path, floor=false))]
fn load(py: Python<'_>, path: &Bound<'_, PyAny>, floor: bool) -> PyResult<PyScene> {
    let (spec, file): (String, PathBuf) = if let Ok(s) = path.cast::<PyString>() {
        let spec: String = s.extract()?;
        (spec.clone(), PathBuf::from(spec))
    } else {
        let p: PathBuf = path.extract().map_err(|_| value_error("load: expected a path or a built-in scene's name"))?;
        (p.to_string_lossy().into_owned(), p)
    };
    let builtin = vsao::scene::BUILTIN_SCENES.contains(&spec.as_str());
    if !builtin && file.extension().is_some() && !file.exists() {
        return Err(PyFileNotFoundError::new_err(format!("{}: no such file", file.display())));
    }
    let scene = detached(py, move || if builtin { vsao::Scene::load(&spec) } else { vsao::Scene::load_file(&file) })?;
    PyScene::new(py, scene, floor)
}

/// A pinhole camera: `fov` is the vertical field of view in degrees; `near` and `far` left out
/// are fitted to the scene at each render.
#[pyclass(frozen, module = "vsao", name = "Camera")]
#[derive(Clone, Copy)]
struct PyCamera {
    eye: [f32; 3],
    target: [f32; 3],
    up: [f32; 3],
    fov: f32,
    near: Option<f32>,
    far: Option<f32>,
}

impl PyCamera {
    fn from_library(c: vsao::Camera) -> PyCamera {
        PyCamera {
            eye: c.eye.to_array(),
            target: c.target.to_array(),
            up: c.up.to_array(),
            fov: c.fov_y_deg,
            near: Some(c.near),
            far: Some(c.far),
        }
    }

    /// The library's camera for `scene`: near and far fitted to it where not given.
    fn for_scene(&self, scene: &vsao::Scene) -> vsao::Result<vsao::Camera> {
        let mut c = vsao::Camera {
            eye: self.eye.into(),
            target: self.target.into(),
            up: self.up.into(),
            fov_y_deg: self.fov,
            near: 0.01,
            far: 100.0,
        };
        c.validate()?;
        c.fit_near_far(&scene.mesh.bounds());
        c.near = self.near.unwrap_or(c.near);
        c.far = self.far.unwrap_or(c.far);
        c.validate()?;
        Ok(c)
    }
}

#[pymethods]
impl PyCamera {
    #[new]
    #[pyo3(signature = (eye, target, up=[0.0, 1.0, 0.0], fov=45.0, near=None, far=None))]
    fn new(eye: [f32; 3], target: [f32; 3], up: [f32; 3], fov: f32, near: Option<f32>, far: Option<f32>) -> PyResult<PyCamera> {
        let camera = PyCamera { eye, target, up, fov, near, far };
        // What can be checked without a scene: the direction, up and the field of view.
        let mut probe = vsao::Camera { eye: eye.into(), target: target.into(), up: up.into(), fov_y_deg: fov, near: 1.0, far: 2.0 };
        if let (Some(n), Some(f)) = (near, far) {
            (probe.near, probe.far) = (n, f);
        } else if let Some(n) = near.or(far) {
            if !(n.is_finite() && n > 0.0) {
                return Err(value_error(format!("invalid setting: near/far {n} must be a finite number > 0")));
            }
        }
        probe.validate().map_err(py_err)?;
        Ok(camera)
    }

    /// The camera `vsao render` takes for `scene` at the image's `aspect` (width / height): the
    /// file's own, else one that frames the object.
    #[staticmethod]
    #[pyo3(signature = (scene, aspect=1.0))]
    fn frame(scene: PyRef<'_, PyScene>, aspect: f32) -> PyResult<PyCamera> {
        if !(aspect.is_finite() && aspect > 0.0) {
            return Err(value_error(format!("Camera.frame: aspect {aspect} must be a finite number > 0")));
        }
        let camera = scene.default_camera(aspect);
        camera.validate().map_err(py_err)?;
        Ok(PyCamera::from_library(camera))
    }

    #[getter]
    fn eye(&self) -> (f32, f32, f32) {
        self.eye.into()
    }
    #[getter]
    fn target(&self) -> (f32, f32, f32) {
        self.target.into()
    }
    #[getter]
    fn up(&self) -> (f32, f32, f32) {
        self.up.into()
    }
    #[getter]
    fn fov(&self) -> f32 {
        self.fov
    }
    #[getter]
    fn near(&self) -> Option<f32> {
        self.near
    }
    #[getter]
    fn far(&self) -> Option<f32> {
        self.far
    }
    fn __repr__(&self) -> String {
        let opt = |v: Option<f32>| v.map_or("None".to_string(), |v| format!("{v}"));
        format!(
            "Camera(eye={:?}, target={:?}, up={:?}, fov={}, near={}, far={})",
            self.eye,
            self.target,
            self.up,
            self.fov,
            opt(self.near),
            opt(self.far)
        )
    }
}

/// `size` as `(width, height)`, each in [1, MAX_SIDE]; 512 × 512 when not given.
fn image_size(size: Option<&Bound<'_, PyAny>>) -> PyResult<(u32, u32)> {
    let Some(size) = size.filter(|s| !s.is_none()) else { return Ok((512, 512)) };
    let sides: Vec<i64> = size.extract().unwrap_or_default();
    let [w, h] = sides[..] else {
        return Err(value_error("invalid setting: `size` expected (width, height), two integers"));
    };
    if !(1..=MAX_SIDE).contains(&w) || !(1..=MAX_SIDE).contains(&h) {
        return Err(value_error(format!("invalid setting: `size` {w}x{h}: width and height must be in [1, {MAX_SIDE}]")));
    }
    Ok((w as u32, h as u32))
}

/// The view of `scene` through `camera` (or its default camera) at `size`.
fn view_of(scene: &PyScene, camera: Option<&PyCamera>, size: Option<&Bound<'_, PyAny>>) -> PyResult<View> {
    let (w, h) = image_size(size)?;
    let camera = match camera {
        Some(c) => c.for_scene(&scene.scene).map_err(py_err)?,
        None => {
            let camera = scene.default_camera(w as f32 / h as f32);
            // A file's own camera may be unusable (a zero-scale node, a field of view of 180°).
            camera.validate().map_err(py_err)?;
            camera
        }
    };
    Ok(View::new(camera, w, h))
}

/// The radius given, else the scene's default; finite and > 0.
fn radius_of(scene: &PyScene, radius: Option<f64>) -> PyResult<f32> {
    let r = radius.map_or(scene.default_radius, |r| r as f32);
    if !(r.is_finite() && r > 0.0) {
        return Err(value_error(format!("invalid setting: `radius` {r} must be a finite number > 0")));
    }
    Ok(r)
}

/// An AO or depth image as float32 `(H, W)`, NaN where nothing covers the pixel.
fn image_array<'py>(py: Python<'py>, img: &AoImage) -> PyResult<Bound<'py, PyAny>> {
    let v: Vec<f32> = img.value.iter().zip(&img.covered).map(|(&v, &c)| if c { v } else { f32::NAN }).collect();
    let a = Array2::from_shape_vec((img.height as usize, img.width as usize), v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

/// `(H, W)` float array → an image, covered where finite.
fn array_image(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<AoImage> {
    let np = obj.py().import("numpy")?;
    let array = np.call_method1("asarray", (obj, "float32")).map_err(|e| value_error(format!("{what}: not a float array ({e})")))?;
    let typed: PyReadonlyArray2<'_, f32> = array.extract().map_err(|_| {
        let shape: Vec<usize> = array.getattr("shape").and_then(|s| s.extract()).unwrap_or_default();
        value_error(format!("{what}: expected an image of shape (H, W), got shape {shape:?}"))
    })?;
    let shape = typed.shape();
    let (h, w) = (shape[0], shape[1]);
    if h == 0 || w == 0 {
        return Err(value_error(format!("{what}: the image is empty ({h}×{w})")));
    }
    if w > MAX_SIDE as usize || h > MAX_SIDE as usize {
        return Err(value_error(format!("{what}: {h}×{w} is over the {MAX_SIDE}-pixel side an image may have")));
    }
    let view = typed.as_array();
    let value: Vec<f32> = view.iter().map(|&v| if v.is_finite() { v } else { 0.0 }).collect();
    let covered = view.iter().map(|v| v.is_finite()).collect();
    Ok(AoImage { width: w as u32, height: h as u32, value, covered })
}

/// What a render returns before it becomes arrays.
struct Rendered {
    ao: AoImage,
    depth: Option<AoImage>,
    normals: Option<Vec<Vec3>>,
}

struct RendererState {
    renderer: vsao::Renderer,
    /// The GPU copies of the scenes rendered last, newest last.
    geometry: Vec<(u64, SceneGeometry)>,
}

impl RendererState {
    /// Where the GPU copy of `scene` is in the cache (the newest place), uploaded on its first
    /// render.
    fn cached(&mut self, scene: &PyScene) -> vsao::Result<usize> {
        match self.geometry.iter().position(|(id, _)| *id == scene.id) {
            Some(i) => {
                let entry = self.geometry.remove(i);
                self.geometry.push(entry);
            }
            None => {
                let g = SceneGeometry::upload(self.renderer.context(), &scene.scene.mesh)?;
                if self.geometry.len() == CACHED_SCENES {
                    self.geometry.remove(0);
                }
                self.geometry.push((scene.id, g));
            }
        }
        Ok(self.geometry.len() - 1)
    }
}

/// A GPU renderer: it picks an adapter once and keeps its pipelines, and the GPU copies of the
/// last scenes it rendered, across calls.
#[pyclass(frozen, module = "vsao", name = "Renderer")]
struct PyRenderer {
    state: Mutex<RendererState>,
    adapter: String,
    backend: String,
}

#[pymethods]
impl PyRenderer {
    #[new]
    fn new(py: Python<'_>) -> PyResult<PyRenderer> {
        let renderer = detached(py, || GpuContext::new_headless().and_then(vsao::Renderer::new))?;
        let info = &renderer.context().adapter_info;
        let (adapter, backend) = (info.name.clone(), format!("{:?}", info.backend).to_lowercase());
        Ok(PyRenderer { state: Mutex::new(RendererState { renderer, geometry: Vec::new() }), adapter, backend })
    }

    /// The adapter's name, as `vsao info` gives it.
    #[getter]
    fn adapter(&self) -> String {
        self.adapter.clone()
    }
    /// The graphics API it runs on: vulkan, metal or dx12.
    #[getter]
    fn backend(&self) -> String {
        self.backend.clone()
    }

    /// The AO of `scene` seen through `camera` (default: `Camera.frame(scene, w / h)`) at `size`
    /// = (width, height), as float32 (H, W) visibility, NaN on background. `method` is one of
    /// `vsao.METHODS`; `radius` defaults to `scene.default_radius`. Every other keyword is a
    /// setting named as the CLI's flag (`--guard-band` is `guard_band`; `vsao.SETTINGS` lists
    /// them), applied over `preset`'s settings. With `outputs` (some of "ao", "depth",
    /// "normals"), a dict of those arrays: view depth (H, W), view-space normals (H, W, 3).
    /// With `temporal=N`, frames 0 … N−1 of a sequence, each blended into the history of the
    /// ones before it (the `temporal` preset unless `preset` is given), the camera turned
    /// `orbit` degrees in all about its up axis through the target, as `vsao render --temporal N
    /// --orbit DEG` does; the arrays are the last frame's.
    #[pyo3(
        signature = (scene, camera=None, size=None, method="vsao", radius=None, outputs=None, temporal=None, orbit=0.0, **settings),
        text_signature = "(self, scene, camera=None, size=(512, 512), method='vsao', radius=None, outputs=None, temporal=None, orbit=0.0, **settings)"
    )]
    // The arguments are Python's signature, one Rust parameter each, as pyo3 binds them.
    #[allow(clippy::too_many_arguments)]
    fn render<'py>(
        &self,
        py: Python<'py>,
        scene: PyRef<'py, PyScene>,
        camera: Option<PyRef<'py, PyCamera>>,
        size: Option<&Bound<'py, PyAny>>,
        method: &str,
        radius: Option<f64>,
        outputs: Option<&Bound<'py, PyAny>>,
        temporal: Option<&Bound<'py, PyAny>>,
        orbit: f64,
        settings: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let view = view_of(&scene, camera.as_deref(), size)?;
        let method = Method::parse(method).map_err(py_err)?;
        let max = vsao::settings::MAX_SEQUENCE_FRAMES;
        let frames = match temporal {
            None => None,
            Some(n) => match n.extract::<u32>() {
                Ok(n) if (1..=max).contains(&n) => Some(n),
                _ => return Err(value_error(format!("invalid setting: `temporal` {n}: expected a frame count in [1, {max}]"))),
            },
        };
        if !orbit.is_finite() {
            return Err(value_error(format!("invalid setting: `orbit` {orbit} must be a finite number of degrees")));
        }
        let preset = if frames.is_some() { vsao::Preset::Temporal } else { vsao::Preset::High };
        let settings = settings_of(settings, radius_of(&scene, radius)?, preset)?;
        let wanted: Option<Vec<String>> = outputs.map(output_names).transpose()?;
        let want = |name: &str| wanted.as_ref().is_some_and(|w| w.iter().any(|n| n == name));
        let (depth, normals) = (want("depth"), want("normals"));
        let scene: &PyScene = &scene;
        let rendered = detached(py, || -> vsao::Result<Rendered> {
            let mut state = self.state.lock().unwrap_or_else(|p| p.into_inner());
            let at = state.cached(scene)?;
            let RendererState { renderer: r, geometry } = &mut *state;
            let n = frames.unwrap_or(1);
            for i in 0..n {
                let view = vsao::View::new(view.camera.orbit_frame(orbit as f32, i, n), view.width, view.height);
                let frame = vsao::FrameInput::new(&geometry[at].1, &view, &settings, method).with_frame_index(i);
                // A sequence starts from nothing, whatever the renderer's view kept from the last call.
                r.render(&if i == 0 { frame.with_camera_cut() } else { frame })?;
            }
            let frame = r.last_frame();
            Ok(Rendered {
                ao: frame.read_ao()?,
                depth: if depth { Some(frame.read_depth()?) } else { None },
                normals: if normals { Some(frame.read_normals()?) } else { None },
            })
        })?;
        let ao = image_array(py, &rendered.ao)?;
        let Some(wanted) = wanted else { return Ok(ao) };
        let out = PyDict::new(py);
        for name in wanted {
            let value = match name.as_str() {
                "ao" => ao.clone(),
                "depth" => image_array(py, rendered.depth.as_ref().expect("read when asked"))?,
                _ => normals_array(py, rendered.normals.as_deref().unwrap_or_default(), &rendered.ao)?,
            };
            out.set_item(name, value)?;
        }
        Ok(out.into_any())
    }

    fn __repr__(&self) -> String {
        format!("Renderer(adapter={:?}, backend={:?})", self.adapter, self.backend)
    }
}

/// The names in `outputs`: a sequence of `OUTPUTS`, each once.
fn output_names(outputs: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let names: Vec<String> = if let Ok(s) = outputs.extract::<String>() {
        vec![s]
    } else {
        outputs.extract().map_err(|_| value_error(format!("outputs: expected a sequence of {}", OUTPUTS.join(", "))))?
    };
    for (i, n) in names.iter().enumerate() {
        if !OUTPUTS.contains(&n.as_str()) {
            return Err(value_error(format!("outputs: unknown output {n:?}; expected {}", OUTPUTS.join(", "))));
        }
        if names[..i].contains(n) {
            return Err(value_error(format!("outputs: {n:?} is given twice")));
        }
    }
    if names.is_empty() {
        return Err(value_error(format!("outputs: empty; expected some of {}", OUTPUTS.join(", "))));
    }
    Ok(names)
}

/// View-space normals as float32 `(H, W, 3)`, NaN where nothing covers the pixel.
fn normals_array<'py>(py: Python<'py>, normals: &[Vec3], ao: &AoImage) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f32> = normals.iter().zip(&ao.covered).flat_map(|(n, &c)| if c { n.to_array() } else { [f32::NAN; 3] }).collect();
    let a = Array3::from_shape_vec((ao.height as usize, ao.width as usize, 3), flat).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

/// The ray-traced reference: `spp` cosine-weighted rays a pixel, to `radius`, on the CPU's
/// threads; the same kind of array as `Renderer.render`.
#[pyfunction]
#[pyo3(
    signature = (scene, camera=None, size=None, radius=None, spp=None, seed=None),
    text_signature = "(scene, camera=None, size=(512, 512), radius=None, spp=64, seed=0)"
)]
fn reference<'py>(
    py: Python<'py>,
    scene: PyRef<'py, PyScene>,
    camera: Option<PyRef<'py, PyCamera>>,
    size: Option<&Bound<'py, PyAny>>,
    radius: Option<f64>,
    spp: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let view = view_of(&scene, camera.as_deref(), size)?;
    let radius = radius_of(&scene, radius)?;
    let spp = spp.map_or(Ok(DEFAULT_SPP), |v| int_setting("spp", v))?;
    if !(1..=vsao::reference::MAX_SPP).contains(&spp) {
        return Err(value_error(format!("invalid setting: `spp` {spp} is outside [1, {}]", vsao::reference::MAX_SPP)));
    }
    let seed = seed.map_or(Ok(0), |v| int_setting("seed", v))?;
    let scene: &PyScene = &scene;
    let out = detached(py, || scene.rays()?.render(&view, spp, radius, seed, &|_| {}))?;
    image_array(py, &out.ao)
}

/// Error metrics of `a` against `b` (two `(H, W)` images, NaN on background): MAE, RMSE, PSNR,
/// bias (mean a − b), SSIM, FLIP, outliers (the share off by more than 0.25), p99 (the 99th
/// percentile of |a − b|) and lowfreq (the mean |a − b| blurred by a Gaussian of σ = H/64: the
/// blotches and the darkening, the grain blurred away), over the pixels both cover.
#[pyfunction]
fn compare<'py>(py: Python<'py>, a: &Bound<'py, PyAny>, b: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let (ia, ib) = (array_image(a, "a")?, array_image(b, "b")?);
    let m = detached(py, || vsao::compare::compare(&ia, &ib, None))?;
    let d = PyDict::new(py);
    d.set_item("pixels", m.pixels)?;
    d.set_item("mae", m.mae)?;
    d.set_item("rmse", m.rmse)?;
    d.set_item("psnr", m.psnr.is_finite().then_some(m.psnr))?;
    d.set_item("bias", m.bias)?;
    d.set_item("ssim", m.ssim)?;
    d.set_item("flip", m.flip)?;
    d.set_item("outliers", m.outliers)?;
    d.set_item("p99", m.p99)?;
    d.set_item("lowfreq", m.lowfreq)?;
    Ok(d)
}

/// Writes `ao` as the project's AO PNG: 16-bit grey visibility, alpha 0 where `ao` is NaN.
#[pyfunction]
fn save_png(py: Python<'_>, path: PathBuf, ao: &Bound<'_, PyAny>) -> PyResult<()> {
    if vsao::image_io::is_stdout(&path) {
        return Err(value_error("save_png: `-` (standard output) is not taken here; give a file's path"));
    }
    let img = array_image(ao, "ao")?;
    detached(py, || vsao::image_io::write_ao_png(&path, &img))
}

/// Reads an AO PNG (as `vsao render` writes it) into float32 `(H, W)`, NaN on background.
#[pyfunction]
fn read_png<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    if !path.exists() {
        return Err(PyFileNotFoundError::new_err(format!("{}: no such file", path.display())));
    }
    let img = detached(py, || vsao::image_io::read_png(&path))?;
    image_array(py, &img)
}

#[pymodule]
fn _vsao(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The Vulkan loader's window-system probe connects to Wayland, whose library prints "error:
    // XDG_RUNTIME_DIR is invalid or not set" where there is no session. A runtime directory with no
    // display socket makes the probe fail quietly, as `vsao` does; set on import, where it is
    // unset, before any of this module's threads run.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    m.add_class::<PyScene>()?;
    m.add_class::<PyCamera>()?;
    m.add_class::<PyRenderer>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(reference, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(save_png, m)?)?;
    m.add_function(wrap_pyfunction!(read_png, m)?)?;
    m.add("METHODS", PyTuple::new(m.py(), Method::ALL.iter().map(|x| x.name()))?)?;
    m.add("PRESETS", PyTuple::new(m.py(), Preset::ALL.iter().map(|x| x.name()))?)?;
    m.add("SCENES", PyTuple::new(m.py(), vsao::scene::BUILTIN_SCENES)?)?;
    m.add("SETTINGS", PyTuple::new(m.py(), setting_keywords())?)?;
    m.add("SETTING_TABLE", setting_table(m.py())?)?;
    m.add("OUTPUTS", PyTuple::new(m.py(), OUTPUTS)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
