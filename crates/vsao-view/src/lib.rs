//! `vsao view`: VSAO in a window, as an engine runs it, with its settings as live knobs.
//!
//! The viewer is an engine of its own on vsao's API: it creates the device and the window's
//! surface, and every frame records vsao's frame ([`vsao::Renderer::encode`]) into its own
//! command encoder, then its own passes over vsao's AO texture ([`vsao::Renderer::ao_output`]):
//! a running mean over frames while the view is still (`present`), and the display of the mean,
//! shaded or as it is. egui draws the knobs in the same encoder; one submission a frame. Per-stage
//! GPU times come from vsao's timestamp ring, a few frames late, never waited for.
//!
//! Two sides can render at once, with a wipe between them: one `Renderer`, its own view for the
//! left side and a second [`vsao::ViewTargets`] for the right (their own targets, the pipelines
//! shared), on one device and geometry. The right side may instead be the
//! ray-traced reference of the current view ([`vsao::reference`]), traced on demand on a thread
//! of its own with a progress bar, and shown as a still until the view changes.

mod error;
mod navigate;
mod panel;
mod present;
mod redraw;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use vsao::{wgpu, Camera, Error, GpuContext, Method, Renderer, Scene, SceneGeometry, Settings, View};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

pub use crate::error::ViewError;
use crate::navigate::Mode;
pub use crate::panel::{controls as setting_controls, Showing, Technique, Wipe};
use crate::panel::{Knobs, Rects, ReferenceState};
use crate::present::Present;
pub use crate::present::Shown;

/// What `vsao view` starts with: the scene as `vsao render` frames it, and the flags.
pub struct Options {
    /// The scene, with its floor when `floor` (as [`Scene::framed`] returns it).
    pub scene: Scene,
    pub camera: Camera,
    /// The image's size in pixels: the AO is rendered at this size, and shown scaled to the window.
    pub size: (u32, u32),
    pub settings: Settings,
    pub preset: vsao::settings::Preset,
    pub method: Method,
    /// The default radius of the scene ([`vsao::scene::Framed::default_radius`]).
    pub default_radius: f32,
    /// Add a floor to files dropped on the window too.
    pub floor: bool,
    /// Frames averaged while the view is still.
    pub accumulate: u32,
    /// Start with a split view against this.
    pub wipe: Option<Wipe>,
    /// Rays a pixel of the reference (`None`: the viewer's default).
    pub reference_spp: Option<u32>,
    /// What the image shows first.
    pub showing: Showing,
    /// Where Ctrl+S saves the AO; with `exit_after_screenshot`, saved there as soon as the
    /// average is complete, after which the viewer closes.
    pub screenshot: Option<PathBuf>,
    pub exit_after_screenshot: bool,
    /// Each frame, write the screen rectangles of the named knobs and the viewer's state to this
    /// file (for tests that drive the window).
    pub widget_map: Option<PathBuf>,
}

/// Width of the side panel, in points.
const PANEL_WIDTH: f32 = 300.0;
/// Least height of the window, in points: the panel's knobs fit.
const MIN_HEIGHT: f64 = 720.0;
/// Fly speed: this fraction of the scene's diagonal a second.
const FLY_SPEED: f32 = 0.25;

/// Opens the window and runs until it is closed. Errors that end the viewer (no adapter, no
/// window system) come back as one line; errors while it runs are shown in the window.
pub fn run(options: Options) -> Result<(), ViewError> {
    let event_loop =
        EventLoop::new().map_err(|e| ViewError::Window(format!("cannot open a window: {e} (is a display available? set DISPLAY)")))?;
    event_loop.set_control_flow(ControlFlow::Wait);
    let mut app = App::new(options);
    event_loop.run_app(&mut app).map_err(|e| ViewError::Window(format!("the window's event loop failed: {e}")))?;
    match app.fatal {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// The loaded scene and what the knobs' ranges derive from.
struct Loaded {
    name: String,
    scene: Scene,
    /// The object's diagonal (without the floor): the radius slider's scale.
    diagonal: f32,
    home: Camera,
}

/// The flags that matter after the start.
struct Outputs {
    floor: bool,
    screenshot: Option<PathBuf>,
    exit_after_screenshot: bool,
    widget_map: Option<PathBuf>,
}

struct App {
    outputs: Outputs,
    loaded: Loaded,
    knobs: Knobs,
    camera: Camera,
    egui: egui::Context,
    gpu: Option<Gpu>,
    /// Frames averaged into the shown image so far.
    accumulated: u32,
    /// Frames of AO rendered since the start.
    rendered: u64,
    message: Option<(String, bool)>,
    frame_ms: Option<f64>,
    last_frame: Option<Instant>,
    stages: Option<std::collections::BTreeMap<vsao::timing::Stage, f64>>,
    /// The stage image shown, and whether it is of the last frame.
    stage_texture: Option<egui::TextureHandle>,
    stage_stale: bool,
    saved_to: Option<String>,
    screenshot_done: bool,
    fatal: Option<ViewError>,
    /// The reference still: being traced, or traced, for the view in its key.
    reference: Option<ReferenceJob>,
    /// Counts the scenes opened, so that a reference knows its scene.
    scene_generation: u64,
}

/// What a reference is of: a view, at a size, radius, seed and ray count, of a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ReferenceKey {
    camera: Camera,
    size: (u32, u32),
    radius: f32,
    seed: u32,
    spp: u32,
    scene: u64,
}

/// A traced reference's visibility a pixel, or why there is none.
type Traced = Result<Vec<f32>, String>;

/// A reference traced on a thread: rows done so far, then the visibility a pixel (or why not).
struct ReferenceJob {
    key: ReferenceKey,
    rows_done: Arc<AtomicUsize>,
    result: Arc<Mutex<Option<Traced>>>,
    /// Loaded into the right side's mean for display.
    loaded: bool,
}

/// What a reference of the current view would be of.
fn reference_key(knobs: &Knobs, camera: &Camera, scene: u64) -> ReferenceKey {
    let s = &knobs.settings;
    ReferenceKey { camera: *camera, size: knobs.size, radius: s.radius, seed: s.seed, spp: knobs.reference_spp, scene }
}

/// Where `job` stands for the view of `key`.
fn reference_state(job: &Option<ReferenceJob>, key: &ReferenceKey) -> ReferenceState {
    match job {
        Some(job) => job.state(key),
        None => ReferenceState::Idle,
    }
}

impl ReferenceJob {
    /// Starts tracing `mesh` for `key` on a thread of its own; `window` is asked to redraw as rows
    /// finish, so that the progress shows.
    fn start(mesh: vsao::Mesh, key: ReferenceKey, window: Arc<Window>) -> ReferenceJob {
        let rows_done = Arc::new(AtomicUsize::new(0));
        let result = Arc::new(Mutex::new(None));
        let (done, out) = (rows_done.clone(), result.clone());
        std::thread::spawn(move || {
            let view = View::new(key.camera, key.size.0, key.size.1);
            let rows = key.size.1 as usize;
            let traced = vsao::reference::RayScene::new(&mesh).and_then(|rs| {
                rs.render(&view, key.spp, key.radius, key.seed, &|n| {
                    done.store(n, Ordering::Relaxed);
                    // About a hundred redraws over the whole image.
                    if n % (rows / 100).max(1) == 0 {
                        window.request_redraw();
                    }
                })
            });
            *out.lock().unwrap_or_else(|p| p.into_inner()) = Some(traced.map(|r| r.ao.value).map_err(|e| e.to_string()));
            window.request_redraw();
        });
        ReferenceJob { key, rows_done, result, loaded: false }
    }

    fn state(&self, current: &ReferenceKey) -> ReferenceState {
        match self.result.lock().unwrap_or_else(|p| p.into_inner()).as_ref() {
            None => ReferenceState::Running(self.rows_done.load(Ordering::Relaxed) as f32 / self.key.size.1.max(1) as f32),
            Some(Err(e)) => ReferenceState::Failed(e.clone()),
            Some(Ok(_)) if self.key != *current => ReferenceState::Stale,
            Some(Ok(_)) => ReferenceState::Ready,
        }
    }
}

/// The window's GPU side: surface, device, vsao's renderer and the right side's view, the viewer's
/// passes and egui's.
struct Gpu {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    ctx: GpuContext,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    present: Present,
    shown_id: Option<egui::TextureId>,
    /// Renders the left side into its own view, and the right side into `right`.
    renderer: Renderer,
    right: vsao::ViewTargets,
    geometry: SceneGeometry,
    /// GPU errors outside vsao's own calls (the device is the viewer's: it owns the handlers).
    uncaptured: Arc<Mutex<Option<String>>>,
}

impl App {
    fn new(options: Options) -> App {
        let diagonal = options.default_radius / vsao::scene::DEFAULT_RADIUS_FRACTION;
        let mut knobs =
            panel::knobs(options.method, options.preset, options.settings, options.size, options.accumulate, options.wipe, options.showing);
        if let Some(spp) = options.reference_spp {
            knobs.reference_spp = spp;
        }
        let Options { scene, camera, floor, screenshot, exit_after_screenshot, widget_map, .. } = options;
        let loaded = Loaded { name: scene.name.clone(), scene, diagonal, home: camera };
        let outputs = Outputs { floor, screenshot, exit_after_screenshot, widget_map };
        App {
            camera,
            outputs,
            loaded,
            knobs,
            egui: egui::Context::default(),
            gpu: None,
            accumulated: 0,
            rendered: 0,
            message: None,
            frame_ms: None,
            last_frame: None,
            stages: None,
            stage_texture: None,
            stage_stale: true,
            saved_to: None,
            screenshot_done: false,
            fatal: None,
            reference: None,
            scene_generation: 0,
        }
    }

    /// Loads a dropped file in place of the scene; on failure the scene stays and the error shows.
    fn open(&mut self, path: &Path) {
        let gpu = self.gpu.as_mut().expect("files arrive through the window");
        let result = Scene::load_file(path).and_then(|scene| {
            let warnings = scene.warnings.clone();
            let aspect = self.knobs.size.0 as f32 / self.knobs.size.1 as f32;
            let framed = scene.framed(self.outputs.floor, aspect);
            let geometry = SceneGeometry::upload(&gpu.ctx, &framed.scene.mesh)?;
            Ok((framed, geometry, warnings))
        });
        match result {
            Ok((framed, geometry, warnings)) => {
                gpu.geometry = geometry;
                self.knobs.settings.radius = framed.default_radius;
                self.loaded = Loaded {
                    name: path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned()),
                    diagonal: framed.default_radius / vsao::scene::DEFAULT_RADIUS_FRACTION,
                    home: framed.camera,
                    scene: framed.scene,
                };
                self.camera = framed.camera;
                self.scene_generation += 1;
                self.message = warnings.first().map(|w| (format!("warning: {w}"), false));
                self.accumulated = 0;
            }
            Err(e) => self.message = Some((format!("{}: {e}", path.display()), true)),
        }
    }

    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<Gpu, ViewError> {
        let window_error = |what: &str, e: &dyn std::fmt::Display| ViewError::Window(format!("{what}: {e}"));
        let (w, h) = self.knobs.size;
        let attributes = Window::default_attributes()
            .with_title(format!("vsao view — {}", self.loaded.name))
            .with_inner_size(winit::dpi::LogicalSize::new(w as f64 + PANEL_WIDTH as f64, (h as f64).max(MIN_HEIGHT)));
        let window = Arc::new(event_loop.create_window(attributes).map_err(|e| window_error("cannot open a window", &e))?);
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        // As the headless context: GL lacks the fragment-stage storage atomics vsao needs.
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        let instance = wgpu::Instance::new(desc);
        let surface = instance.create_surface(window.clone()).map_err(|e| window_error("cannot draw into the window", &e))?;
        let adapter = pollster::block_on(
            instance.request_adapter(&wgpu::RequestAdapterOptions { compatible_surface: Some(&surface), ..Default::default() }),
        )
        .map_err(|e| Error::Adapter(format!("none can draw into the window: {e}")))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("vsao_view"),
            required_features: adapter.features() & vsao::OPTIONAL_FEATURES,
            // The adapter's own limits, as `vsao render` takes them: the largest grids.
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| Error::Adapter(format!("{}: {e}", info.name)))?;
        let uncaptured = Arc::new(Mutex::new(None));
        let sink = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert_with(|| e.to_string());
        }));
        let size = window.inner_size();
        let caps = surface.get_capabilities(&adapter);
        // egui draws in gamma space into a non-sRGB target.
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or(caps.formats.first().copied())
            .ok_or_else(|| ViewError::Window("the window's surface offers no format".into()))?;
        let mut config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| ViewError::Window("the adapter cannot draw into this window".into()))?;
        config.format = format;
        surface.configure(&device, &config);
        let ctx = GpuContext::from_device(device.clone(), queue, info);
        let renderer = Renderer::new(ctx.clone())?;
        let geometry = SceneGeometry::upload(&ctx, &self.loaded.scene.mesh)?;
        let max_side = device.limits().max_texture_dimension_2d as usize;
        let egui_state = egui_winit::State::new(
            self.egui.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            window.theme(),
            Some(max_side),
        );
        let egui_renderer = egui_wgpu::Renderer::new(
            &device,
            format,
            // No dithering: the window shows the AO as it is, to the level (a test compares it
            // with `vsao render --shaded`).
            egui_wgpu::RendererOptions { dithering: false, ..Default::default() },
        );
        let present = Present::new(&device);
        let mut renderer = renderer;
        renderer.set_frame_timing(true);
        let right = vsao::ViewTargets::new();
        Ok(Gpu { window, surface, config, ctx, egui_state, egui_renderer, present, shown_id: None, renderer, right, geometry, uncaptured })
    }
}

/// Records vsao's frame for each shown side and folds it into that side's mean: frame `frame`
/// of the still view's average, and `index` of the viewer's sequence, which moves every
/// pixel's sample pattern on and, with a history (`Settings::history`), blends the frames of a
/// moving camera.
fn render_sides(
    gpu: &mut Gpu,
    encoder: &mut wgpu::CommandEncoder,
    knobs: &Knobs,
    camera: &Camera,
    frame: u32,
    index: u32,
) -> Result<(), String> {
    // With the reference on the right, only the left side renders.
    let sides = if knobs.wipe && !knobs.reference { 2 } else { 1 };
    let view = View::new(*camera, knobs.size.0, knobs.size.1);
    gpu.present.set_frames(&gpu.ctx.queue, frame);
    // The HUD's stage times are the left side's: the renderer times its own view only.
    for side in 0..sides {
        // Settings out of range and sizes over the device's limits come back from encode.
        let settings = panel::side_settings(knobs, side, frame);
        let method = knobs.sides[side].method;
        let r = &mut gpu.renderer;
        let input = vsao::FrameInput::new(&gpu.geometry, &view, &settings, method).with_frame_index(index);
        let recorded = match side {
            0 => r.encode(encoder, &input),
            _ => r.encode_view(&mut gpu.right, encoder, &input),
        };
        recorded.map_err(|e| e.to_string())?;
        let ao = if side == 0 { r.ao_output() } else { gpu.right.ao_output() }.expect("a frame was recorded");
        gpu.present.accumulate(&gpu.ctx.device, encoder, side, ao.texture_view);
    }
    Ok(())
}

/// Turns the panel's drags, wheel and keys over the image into camera moves. `pixels_per_point`
/// maps the shown image's points to the rendered image's pixels.
fn navigate_with(ui: &egui::Ui, response: &egui::Response, camera: &mut Camera, mode: Mode, diagonal: f32, points_per_pixel: f32) {
    let delta = response.drag_delta() / points_per_pixel.max(1e-6);
    if response.dragged_by(egui::PointerButton::Primary) {
        navigate::turn(camera, mode, delta.x, delta.y);
    } else if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) {
        let height = ui.available_rect_before_wrap().height().max(1.0) / points_per_pixel.max(1e-6);
        navigate::pan(camera, delta.x, delta.y, height);
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            match mode {
                Mode::Orbit => navigate::dolly(camera, scroll),
                Mode::Fly => navigate::fly(camera, scroll * 0.002 * diagonal, 0.0, 0.0),
            }
        }
    }
    if mode == Mode::Fly && !ui.ctx().egui_wants_keyboard_input() {
        let (dt, keys) = ui.input(|i| {
            let k = |key| if i.key_down(key) { 1.0 } else { 0.0 };
            (
                i.stable_dt.min(0.25),
                [k(egui::Key::W) - k(egui::Key::S), k(egui::Key::D) - k(egui::Key::A), k(egui::Key::E) - k(egui::Key::Q)],
            )
        });
        if keys != [0.0; 3] {
            let step = FLY_SPEED * diagonal * dt;
            navigate::fly(camera, keys[0] * step, keys[1] * step, keys[2] * step);
            ui.ctx().request_repaint();
        }
    }
}

/// Writes side 0's averaged AO to `path` as `vsao render` writes its AO (16-bit grey + alpha).
fn save_ao(gpu: &Gpu, path: &Path) -> Result<(), String> {
    let renderer = &gpu.renderer;
    let mut ao = renderer.last_frame().read_ao().map_err(|e| e.to_string())?;
    let mean = gpu.present.mean(0).ok_or("nothing rendered yet")?;
    let bytes = gpu.ctx.read_buffer(mean).map_err(|e| e.to_string())?;
    ao.value = bytemuck::cast_slice::<u8, f32>(&bytes).to_vec();
    vsao::image_io::write_ao_png(path, &ao).map_err(|e| e.to_string())
}

/// `stem-N.ext` in the working folder for the first N that is free.
fn next_free(stem: &str, ext: &str) -> PathBuf {
    (1..).map(|n| PathBuf::from(format!("{stem}-{n}.{ext}"))).find(|p| !p.exists()).expect("some number is free")
}

/// The named widgets' rectangles in window pixels, one `name x0 y0 x1 y1` a line, then
/// `state RENDERED ACCUMULATED complete|busy`; replaced whole, so a reader never sees half.
fn write_widget_map(path: &Path, rects: &Rects, image: egui::Rect, ppp: f32, rendered: u64, accumulated: u32, complete: bool) {
    let mut text = String::new();
    for (name, r) in rects.iter().chain(std::iter::once(&("image", image))) {
        text.push_str(&format!("{name} {:.0} {:.0} {:.0} {:.0}\n", r.min.x * ppp, r.min.y * ppp, r.max.x * ppp, r.max.y * ppp));
    }
    text.push_str(&format!("state {rendered} {accumulated} {}\n", if complete { "complete" } else { "busy" }));
    let tmp = path.with_extension("tmp");
    if std::fs::write(&tmp, text).is_ok() {
        let _ = std::fs::rename(&tmp, path);
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_some() {
            return;
        }
        match self.start(event_loop) {
            Ok(gpu) => {
                gpu.window.request_redraw();
                self.gpu = Some(gpu);
            }
            Err(e) => {
                self.fatal = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(gpu) = self.gpu.as_mut() else { return };
        let response = gpu.egui_state.on_window_event(&gpu.window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                gpu.config.width = size.width;
                gpu.config.height = size.height;
                gpu.surface.configure(&gpu.ctx.device, &gpu.config);
                gpu.window.request_redraw();
            }
            WindowEvent::DroppedFile(path) => {
                self.open(&path);
                if let Some(gpu) = &self.gpu {
                    gpu.window.set_title(&format!("vsao view — {}", self.loaded.name));
                    gpu.window.request_redraw();
                }
            }
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            _ => {
                if response.repaint {
                    gpu.window.request_redraw();
                }
            }
        }
    }
}
