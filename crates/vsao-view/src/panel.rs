//! The viewer's state a user changes, and the side panel of knobs that changes it.

use std::collections::BTreeMap;

use vsao::debug::DebugImage;
use vsao::settings::{Kind, Preset, Range, Setting, Traversal, Unit, Value, SETTINGS};
use vsao::{Method, Settings};

use crate::error::ViewError;
use crate::navigate::Mode;
use crate::present::Shown;

/// What one side of the image renders: a method, and for the voxel methods how a direction is
/// tested (the exact traversal, or the paper's point stepping).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Technique {
    pub method: Method,
    pub traversal: Traversal,
}

impl Technique {
    /// Every choice the method menus offer.
    pub const ALL: [Technique; 8] = [
        Technique { method: Method::Vsao, traversal: Traversal::Exact },
        Technique { method: Method::Vsao, traversal: Traversal::Steps },
        Technique { method: Method::VsaoFull, traversal: Traversal::Exact },
        Technique { method: Method::VsaoFull, traversal: Traversal::Steps },
        Technique { method: Method::Ssao, traversal: Traversal::Exact },
        Technique { method: Method::Gtao, traversal: Traversal::Exact },
        Technique { method: Method::Vbao, traversal: Traversal::Exact },
        Technique { method: Method::Vbao2Layer, traversal: Traversal::Exact },
    ];

    /// What `--wipe` names: a method, with `:steps` for a voxel method's point stepping
    /// (`vsao:steps`).
    pub fn parse(s: &str) -> Result<Technique, ViewError> {
        let (name, steps) = match s.strip_suffix(":steps") {
            Some(name) => (name, true),
            None => (s, false),
        };
        let method = Method::parse(name)?;
        if steps && !method.uses_voxels() {
            return Err(ViewError::Invalid { flag: "--wipe", message: format!("{s}: only vsao and vsao-full step (:steps)") });
        }
        Ok(Technique { method, traversal: if steps { Traversal::Steps } else { Traversal::Exact } })
    }

    pub fn label(&self) -> String {
        match (self.method.uses_voxels(), self.traversal) {
            (true, Traversal::Steps) => format!("{} (point steps)", self.method.name()),
            _ => self.method.name().to_string(),
        }
    }
}

/// What the right side of a split view shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wipe {
    /// Another technique, rendered live.
    Against(Technique),
    /// The ray-traced reference of the view, a still.
    Reference,
}

impl Wipe {
    /// What `--wipe` names: `reference`, or a technique ([`Technique::parse`]).
    pub fn parse(s: &str) -> Result<Wipe, ViewError> {
        match s {
            "reference" => Ok(Wipe::Reference),
            _ => Technique::parse(s).map(Wipe::Against).map_err(|e| match e {
                ViewError::Vsao(vsao::Error::Invalid { param: vsao::error::Param::Method, .. }) => ViewError::Invalid {
                    flag: "--wipe",
                    message: format!(
                        "{s}: expected reference or a method: vsao, vsao-full (either with :steps), ssao, gtao, vbao or vbao-2layer"
                    ),
                },
                e => e,
            }),
        }
    }
}

/// What the image shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Showing {
    /// Drawn on the GPU from the accumulated AO and the G-buffer.
    Live(Shown),
    /// One of the stages' images, read back from the last frame (see [`vsao::debug`]).
    Stage(DebugImage),
}

impl Showing {
    /// What `--show` names: shaded, ao, normals, depth, voxel-count, voxel-slice (the middle bin
    /// of `bins`), curvature, discontinuity, refinement, world-grid.
    pub fn parse(s: &str, bins: u32) -> Result<Showing, ViewError> {
        Ok(match s {
            "shaded" => Showing::Live(Shown::Shaded),
            "ao" => Showing::Live(Shown::Ao),
            "normals" => Showing::Live(Shown::Normals),
            "depth" => Showing::Live(Shown::Depth),
            "voxel-count" => Showing::Stage(DebugImage::VoxelCount),
            "voxel-slice" => Showing::Stage(DebugImage::VoxelSlice(bins / 2)),
            "curvature" => Showing::Stage(DebugImage::Curvature),
            "discontinuity" => Showing::Stage(DebugImage::Discontinuity),
            "refinement" => Showing::Stage(DebugImage::Refinement),
            "world-grid" => Showing::Stage(DebugImage::WorldGrid),
            "history" => Showing::Stage(DebugImage::History),
            _ => {
                return Err(ViewError::Invalid {
                    flag: "--show",
                    message: format!("{s}: expected shaded, ao, normals, depth, voxel-count, voxel-slice, curvature, discontinuity, refinement, world-grid or history"),
                })
            }
        })
    }

    pub fn label(&self) -> String {
        match self {
            Showing::Live(Shown::Shaded) => "shaded, with AO".into(),
            Showing::Live(Shown::Ao) => "AO".into(),
            Showing::Live(Shown::Normals) => "normals".into(),
            Showing::Live(Shown::Depth) => "depth".into(),
            Showing::Stage(DebugImage::VoxelCount) => "voxel count".into(),
            Showing::Stage(DebugImage::VoxelSlice(_)) => "voxel slice".into(),
            Showing::Stage(DebugImage::Curvature) => "curvature".into(),
            Showing::Stage(DebugImage::Discontinuity) => "depth discontinuity".into(),
            Showing::Stage(DebugImage::Refinement) => "refinement level".into(),
            Showing::Stage(DebugImage::WorldGrid) => "world grid (white: held, red: missing)".into(),
            Showing::Stage(DebugImage::History) => "history (red: rejected, orange: filled from around, white: 64 frames)".into(),
            Showing::Stage(d) => d.file_name(),
        }
    }
}

/// Everything the knobs set. A change to anything but `showing`, `split` and the panel's own
/// state restarts the accumulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Knobs {
    pub sides: [Technique; 2],
    /// Split view between `sides[0]` (left) and `sides[1]` (right).
    pub wipe: bool,
    /// Where the split lies, as a fraction of the width.
    pub split: f32,
    pub preset: Preset,
    pub settings: Settings,
    /// The image's size in pixels (what `--size` sets).
    pub size: (u32, u32),
    pub showing: Showing,
    pub slice: u32,
    pub navigation: Mode,
    /// Frames averaged while the view is still.
    pub accumulate: u32,
    /// With `wipe`, the right side is the ray-traced reference of the current view (a still
    /// image, computed on demand on the CPU) instead of `sides[1]`.
    pub reference: bool,
    /// Rays a pixel of the reference.
    pub reference_spp: u32,
}

/// Where the reference of the current view stands.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceState {
    /// None was asked for this view.
    Idle,
    /// Being traced: the fraction done.
    Running(f32),
    /// Traced for this view, and shown.
    Ready,
    /// Traced for another view, size or radius, and not shown.
    Stale,
    Failed(String),
}

/// What the panel shows besides the knobs.
pub struct Status {
    pub scene: String,
    pub adapter: String,
    pub accumulated: u32,
    pub frame_ms: Option<f64>,
    pub stages: Option<BTreeMap<vsao::timing::Stage, f64>>,
    /// A line for the user, and whether it is an error.
    pub message: Option<(String, bool)>,
    pub diagonal: f32,
    pub saved_to: Option<String>,
    pub reference: ReferenceState,
    /// The frames a moving camera's history keeps (`Settings::history`; 0: none).
    pub history: u32,
}

/// What the panel asks of the viewer, besides changed knobs.
#[derive(Default)]
pub struct Requests {
    pub reset_camera: bool,
    pub save: bool,
    /// Trace the reference for the current view.
    pub compute_reference: bool,
}

/// Widgets whose screen rectangles a test may ask for (`--widget-map`), by name.
pub type Rects = Vec<(&'static str, egui::Rect)>;

/// The HUD's lines: the frame's cost, from vsao's timestamp ring (never waited for), and the
/// adapter.
pub fn hud_lines(status: &Status) -> Vec<String> {
    let mut lines = vec![match status.frame_ms {
        Some(ms) => format!("frame {ms:.1} ms (one accumulated frame to the next)"),
        None => "frame –".into(),
    }];
    lines.push(match status.history {
        0 => "history off: each frame from nothing".into(),
        n => format!("history {n} frames moving, {} still", vsao::settings::FRAME_CYCLE),
    });
    match &status.stages {
        Some(stages) => {
            // In the paper's order, the stages that ran.
            let ran: Vec<String> = vsao::timing::Stage::ALL
                .iter()
                .filter_map(|s| stages.get(s).filter(|&&ms| ms > 0.0).map(|ms| format!("{s} {ms:.2}")))
                .collect();
            lines.push(format!("GPU {:.2} ms:", stages.values().sum::<f64>()));
            for chunk in ran.chunks(4) {
                lines.push(format!("  {}", chunk.join(" · ")));
            }
        }
        None => lines.push("GPU stage times: waiting (or no timestamp queries)".into()),
    }
    lines.push(status.adapter.clone());
    lines
}

/// The side panel, changing `knobs` in place: the scene and the last message, the methods and the wipe, the settings, what the
/// image shows, the camera and the average. Returns what else was asked.
pub fn show(ui: &mut egui::Ui, knobs: &mut Knobs, status: &Status, rects: &mut Rects) -> Requests {
    let mut requests = Requests::default();
    ui.heading("vsao view");
    ui.label(format!("scene: {}", status.scene));
    ui.label(egui::RichText::new("Drop a .obj, .ply, .gltf or .glb file on the window to open it.").small());
    if let Some((text, is_error)) = &status.message {
        let color = if *is_error { egui::Color32::from_rgb(255, 110, 100) } else { egui::Color32::from_rgb(230, 200, 90) };
        ui.label(egui::RichText::new(text).color(color));
    }
    ui.separator();

    wipe_section(ui, knobs, status, rects, &mut requests);
    settings_section(ui, knobs, status, rects);
    view_section(ui, knobs, status, rects, &mut requests);
    requests
}

/// The methods of the two sides, the wipe between them, and the reference on the right.
fn wipe_section(ui: &mut egui::Ui, knobs: &mut Knobs, status: &Status, rects: &mut Rects, requests: &mut Requests) {
    technique_menu(ui, "method", &mut knobs.sides[0], rects, "method");
    ui.horizontal(|ui| {
        let r = ui.checkbox(&mut knobs.wipe, "wipe against");
        rects.push(("wipe", r.rect));
        if knobs.wipe {
            // Greyed while the reference takes the right side.
            let reference = knobs.reference;
            ui.add_enabled_ui(!reference, |ui| technique_menu(ui, "", &mut knobs.sides[1], rects, "method_b"));
        }
    });
    if knobs.wipe {
        let r = ui.add(egui::Slider::new(&mut knobs.split, 0.0..=1.0).text("split"));
        rects.push(("split", rail(ui, &r)));
        let r = ui.checkbox(&mut knobs.reference, "right: the ray-traced reference (still)");
        rects.push(("reference", r.rect));
        // Choosing the reference asks for it; after that, a camera move makes it stale until
        // asked again (tracing is far slower than a frame).
        requests.compute_reference |= r.changed() && knobs.reference && status.reference != ReferenceState::Ready;
    }
    if knobs.wipe && knobs.reference {
        ui.add(egui::Slider::new(&mut knobs.reference_spp, 1..=vsao::reference::MAX_SPP).logarithmic(true).text("reference rays"));
        match &status.reference {
            ReferenceState::Running(done) => {
                ui.add(egui::ProgressBar::new(*done).text(format!("tracing the reference: {:.0}%", done * 100.0)));
            }
            ReferenceState::Ready => {
                ui.label(egui::RichText::new(format!("reference of this view, {} rays a pixel", knobs.reference_spp)).small());
            }
            state => {
                let why = match state {
                    ReferenceState::Stale => "the reference is of another view".to_string(),
                    ReferenceState::Failed(e) => format!("the reference failed: {e}"),
                    _ => "no reference of this view yet".to_string(),
                };
                ui.horizontal(|ui| {
                    ui.label(egui::RichText::new(why).small());
                    requests.compute_reference |= ui.button("trace it").clicked();
                });
            }
        }
    }
}

/// The preset and every setting.
fn settings_section(ui: &mut egui::Ui, knobs: &mut Knobs, status: &Status, rects: &mut Rects) {
    let before = knobs.preset;
    egui::ComboBox::from_label("preset").selected_text(knobs.preset.name()).show_ui(ui, |ui| {
        for &p in Preset::ALL {
            ui.selectable_value(&mut knobs.preset, p, p.name());
        }
    });
    if knobs.preset != before {
        // A preset sets everything but the radius and the seed, as `--preset` does.
        let mut s = knobs.preset.settings();
        s.radius = knobs.settings.radius;
        s.seed = knobs.settings.seed;
        for side in &mut knobs.sides {
            side.traversal = s.traversal;
        }
        knobs.settings = s;
    }

    let d = status.diagonal.max(1e-6);
    for entry in SETTINGS.iter().filter(|e| !PER_SIDE.contains(&e.name())) {
        let enabled = knobs.sides.iter().any(|t| entry.applies.to(t.method, t.traversal));
        if let Some(rect) = setting_control(ui, entry, &mut knobs.settings, d, enabled) {
            rects.push((entry.name(), rect));
        }
    }
    let s = &knobs.settings;
    ui.label(egui::RichText::new(format!("radius {:.1}% of the diagonal", 100.0 * s.radius / d)).small());
    ui.horizontal(|ui| {
        ui.label("size");
        ui.add(egui::DragValue::new(&mut knobs.size.0).range(16..=4096));
        ui.label("×");
        ui.add(egui::DragValue::new(&mut knobs.size.1).range(16..=4096));
    });
    ui.separator();
}

/// What the image shows, the camera, the average and saving.
fn view_section(ui: &mut egui::Ui, knobs: &mut Knobs, status: &Status, rects: &mut Rects, requests: &mut Requests) {
    egui::ComboBox::from_label("show").selected_text(knobs.showing.label()).show_ui(ui, |ui| {
        for choice in [
            Showing::Live(Shown::Shaded),
            Showing::Live(Shown::Ao),
            Showing::Live(Shown::Normals),
            Showing::Live(Shown::Depth),
            Showing::Stage(DebugImage::VoxelCount),
            Showing::Stage(DebugImage::VoxelSlice(knobs.slice)),
            Showing::Stage(DebugImage::Curvature),
            Showing::Stage(DebugImage::Discontinuity),
            Showing::Stage(DebugImage::Refinement),
            Showing::Stage(DebugImage::WorldGrid),
            Showing::Stage(DebugImage::History),
        ] {
            let label = choice.label();
            ui.selectable_value(&mut knobs.showing, choice, label);
        }
    });
    if let Showing::Stage(DebugImage::VoxelSlice(_)) = knobs.showing {
        let top = knobs.settings.bins - 1;
        knobs.slice = knobs.slice.min(top);
        ui.add(egui::Slider::new(&mut knobs.slice, 0..=top).text("bin"));
        knobs.showing = Showing::Stage(DebugImage::VoxelSlice(knobs.slice));
    }
    ui.horizontal(|ui| {
        ui.label("camera");
        ui.selectable_value(&mut knobs.navigation, Mode::Orbit, "orbit");
        ui.selectable_value(&mut knobs.navigation, Mode::Fly, "fly");
        requests.reset_camera = ui.button("reset").clicked();
    });
    ui.label(
        egui::RichText::new(match knobs.navigation {
            Mode::Orbit => "drag: turn · right drag: pan · wheel: zoom",
            Mode::Fly => "drag: look · W A S D Q E: move · wheel: forward",
        })
        .small(),
    );
    let r = ui.add(egui::Slider::new(&mut knobs.accumulate, 1..=256).logarithmic(true).text("frames to average"));
    rects.push(("accumulate", rail(ui, &r)));
    ui.add(
        egui::ProgressBar::new(status.accumulated as f32 / knobs.accumulate.max(1) as f32)
            .text(format!("{} / {} frames", status.accumulated, knobs.accumulate)),
    );
    ui.horizontal(|ui| {
        requests.save |= ui.button("save AO (Ctrl+S)").clicked();
        if let Some(p) = &status.saved_to {
            ui.label(egui::RichText::new(format!("→ {p}")).small());
        }
    });
}

fn technique_menu(ui: &mut egui::Ui, label: &str, technique: &mut Technique, rects: &mut Rects, name: &'static str) {
    ui.horizontal(|ui| {
        let r = egui::ComboBox::from_id_salt(name).selected_text(technique.label()).show_ui(ui, |ui| {
            for t in Technique::ALL {
                ui.selectable_value(technique, t, t.label());
            }
        });
        rects.push((name, r.response.rect));
        if !label.is_empty() {
            ui.label(label);
        }
    });
}

/// A slider's rail: the part a click sets the value on (left, `slider_width` wide), not its
/// number box and label.
/// Settings that each side of the image sets for itself (its technique menu), not the panel's
/// list.
pub const PER_SIDE: [&str; 1] = ["traversal"];

/// Every setting the viewer lets a user change: the panel's controls, made from
/// [`vsao::settings::SETTINGS`], and the technique menus' ones (`PER_SIDE`: the traversal).
pub fn controls() -> Vec<&'static str> {
    SETTINGS.iter().map(|e| e.name()).collect()
}

/// Integer settings wider than this get a number field, not a slider (the seed).
const SLIDER_SPAN: u32 = 4096;

/// Scene lengths' sliders span these fractions of the scene's diagonal.
const LENGTH_SPAN: (f32, f32) = (1e-4, 0.5);

/// The control of one setting, by its kind: a slider (logarithmic over a wide range, and over a
/// length, scaled by the scene's diagonal `d`), a number field, a checkbox or a menu, with an
/// `auto` checkbox beside a number that takes one. Returns the slider's rail, for scripts that
/// drag it.
fn setting_control(ui: &mut egui::Ui, entry: &Setting, s: &mut Settings, d: f32, enabled: bool) -> Option<egui::Rect> {
    let label = entry.name().replace('_', " ");
    let mut value = entry.get(s);
    let mut rail_rect = None;
    ui.add_enabled_ui(enabled, |ui| match (entry.kind, &mut value) {
        (Kind::Integer { min, max, multiple_of }, Value::Integer(n)) if max - min <= SLIDER_SPAN => {
            let slider = egui::Slider::new(n, min..=max).step_by(f64::from(multiple_of)).logarithmic(max >= 64 * min.max(1)).text(label);
            let r = ui.add(slider).on_hover_text(entry.help);
            rail_rect = Some(rail(ui, &r));
        }
        (Kind::Integer { min, max, .. }, Value::Integer(n)) => {
            ui.add(egui::DragValue::new(n).range(min..=max).prefix(format!("{label} "))).on_hover_text(entry.help);
        }
        (Kind::Number { range, unit, auto }, _) => {
            let (lo, hi) = match (range, unit) {
                (Range::Closed(lo, hi), _) => (lo, hi),
                (Range::Positive, Unit::Scene) => (LENGTH_SPAN.0 * d, LENGTH_SPAN.1 * d),
                (Range::Positive, Unit::None) => (1e-3, 1e3),
            };
            if auto {
                let mut is_auto = value == Value::Auto;
                if ui.checkbox(&mut is_auto, format!("{label}: auto")).on_hover_text(entry.help).changed() {
                    // A value to start from: a fifth into a closed range, a 64th of the radius for a length.
                    value = if is_auto {
                        Value::Auto
                    } else if unit == Unit::Scene {
                        Value::Number((s.radius / 64.0).clamp(lo, hi))
                    } else {
                        Value::Number(lo + 0.2 * (hi - lo))
                    };
                }
            }
            if let Value::Number(x) = &mut value {
                let slider = egui::Slider::new(x, lo..=hi).logarithmic(unit == Unit::Scene).text(label);
                let r = ui.add(slider).on_hover_text(entry.help);
                rail_rect = Some(rail(ui, &r));
            }
        }
        (Kind::Switch, Value::Switch(on)) => {
            ui.checkbox(on, label).on_hover_text(entry.help);
        }
        (Kind::Choice { names, .. }, Value::Choice(chosen)) => {
            ui.horizontal(|ui| {
                ui.label(label).on_hover_text(entry.help);
                for name in names {
                    ui.selectable_value(chosen, *name, *name);
                }
            });
        }
        _ => {}
    });
    // The controls keep to the kind, so the value is always one the setting takes.
    if value != entry.get(s) {
        entry.set(s, value).expect("a control sets a value of its setting's kind");
    }
    rail_rect
}

fn rail(ui: &egui::Ui, response: &egui::Response) -> egui::Rect {
    egui::Rect::from_min_size(response.rect.min, egui::vec2(ui.spacing().slider_width, response.rect.height()))
}

/// The knobs as the flags set them: the first side is `method` with the settings' traversal;
/// with `wipe`, the second side is that technique, else GTAO against a voxel method and vsao
/// against the others.
pub fn knobs(
    method: Method,
    preset: Preset,
    settings: Settings,
    size: (u32, u32),
    accumulate: u32,
    wipe: Option<Wipe>,
    showing: Showing,
) -> Knobs {
    let first = Technique { method, traversal: settings.traversal };
    let other = if method.uses_voxels() {
        Technique { method: Method::Gtao, traversal: Traversal::Exact }
    } else {
        Technique { method: Method::Vsao, traversal: Traversal::Exact }
    };
    Knobs {
        sides: [first, if let Some(Wipe::Against(t)) = wipe { t } else { other }],
        wipe: wipe.is_some(),
        reference: wipe == Some(Wipe::Reference),
        reference_spp: DEFAULT_REFERENCE_SPP,
        split: 0.5,
        preset,
        slice: match showing {
            Showing::Stage(DebugImage::VoxelSlice(k)) => k,
            _ => settings.bins / 2,
        },
        settings,
        size,
        showing,
        navigation: Mode::Orbit,
        accumulate: accumulate.max(1),
    }
}

/// Whether going from `a` to `b` changes the AO (and so restarts the accumulation).
pub fn changes_ao(a: &Knobs, b: &Knobs) -> bool {
    let right_rendered = |k: &Knobs| k.wipe && !k.reference;
    a.settings != b.settings
        || a.size != b.size
        || a.sides[0] != b.sides[0]
        || (right_rendered(b) && (!right_rendered(a) || a.sides[1] != b.sides[1]))
}

/// Rays a pixel of the viewer's reference unless set: enough for a still to judge by at
/// interactive sizes (the noise's σ is at most 0.5/√128 = 0.044 a pixel).
pub const DEFAULT_REFERENCE_SPP: u32 = 128;

/// The camera a side renders with is the viewer's; this is the settings it renders with.
pub fn side_settings(knobs: &Knobs, side: usize, frame: u32) -> Settings {
    let mut s = knobs.settings;
    s.traversal = knobs.sides[side].traversal;
    // Each accumulated frame draws new sample offsets: the frame index moves the pattern through
    // a cycle of FRAME_CYCLE frames (render_sides), and each cycle of the average starts at
    // another seed, so that every frame of a long average has a pattern of its own.
    let cycle = vsao::settings::FRAME_CYCLE;
    s.seed = s.seed.wrapping_add(frame / cycle * cycle);
    s
}
