//! One frame of the window: the panel, then (while the average is incomplete) vsao's frame for
//! each side and its accumulation, the display, egui; one submission.

use vsao::debug::debug_image;
use vsao::{wgpu, Method};
use winit::event_loop::ActiveEventLoop;

use crate::panel::{self, Knobs, Rects, ReferenceState, Status};
use crate::present::DisplayParams;
use crate::{navigate_with, next_free, reference_key, reference_state, render_sides, save_ao, write_widget_map};
use crate::{App, Gpu, ReferenceJob, Showing, PANEL_WIDTH};

/// What the panel's pass over the window left: egui's output, what the panel asked for, and the
/// named widgets' and the image's rectangles.
struct UiPass {
    output: egui::FullOutput,
    requests: panel::Requests,
    rects: Rects,
    image_rect: egui::Rect,
}

impl App {
    pub(crate) fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        let Some(mut gpu) = self.gpu.take() else { return };
        let (before, before_camera) = (self.knobs.clone(), self.camera);
        let ui = self.run_ui(&mut gpu);
        let key = self.react(&gpu, &ui.requests, &before, before_camera);

        let mut encoder = gpu.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("vsao_view_frame") });
        let (rendered_now, reference_state) = self.render_ao(&mut gpu, &mut encoder, &key);
        let output = ui.output;
        let ppp = output.pixels_per_point;
        let repaint_now = output.viewport_output.get(&egui::ViewportId::ROOT).is_some_and(|v| v.repaint_delay.is_zero());
        present_ui(&mut gpu, &self.egui, encoder, output);
        if let Some(e) = gpu.uncaptured.lock().unwrap_or_else(|p| p.into_inner()).take() {
            self.message = Some((format!("GPU error: {e}"), true));
        }
        self.after_frame(&mut gpu, rendered_now);

        // Complete once the average is, and the reference asked for is traced (or failed).
        let wants_reference = self.knobs.wipe && self.knobs.reference;
        let reference_done = !wants_reference || matches!(reference_state, ReferenceState::Ready | ReferenceState::Failed(_));
        let complete = self.accumulated >= self.knobs.accumulate && reference_done;
        self.save_if_asked(&gpu, event_loop, ui.requests.save, complete);
        if let Some(path) = &self.outputs.widget_map {
            write_widget_map(path, &ui.rects, ui.image_rect, ppp, self.rendered, self.accumulated, complete);
        }
        if !complete || repaint_now {
            gpu.window.request_redraw();
        }
        self.gpu = Some(gpu);
    }

    /// The panel and the image with its wipe and HUD, through egui; moves the camera by the
    /// pointer and keys over the image.
    fn run_ui(&mut self, gpu: &mut Gpu) -> UiPass {
        let input = gpu.egui_state.take_egui_input(&gpu.window);
        let mut rects: Rects = Vec::new();
        let mut requests = panel::Requests::default();
        let mut image_rect = egui::Rect::NOTHING;
        let status = Status {
            scene: self.loaded.name.clone(),
            adapter: gpu.ctx.adapter_label(),
            accumulated: self.accumulated,
            frame_ms: self.frame_ms,
            stages: self.stages.clone(),
            message: self.message.clone(),
            diagonal: self.loaded.diagonal,
            saved_to: self.saved_to.clone(),
            reference: reference_state(&self.reference, &reference_key(&self.knobs, &self.camera, self.scene_generation)),
            history: self.knobs.settings.history,
        };
        let texture = match self.knobs.showing {
            Showing::Stage(_) => self.stage_texture.as_ref().map(|t| t.id()),
            Showing::Live(_) => gpu.shown_id,
        };
        let mut output = self.egui.run_ui(input, |ui| {
            egui::Panel::left("knobs").resizable(false).exact_size(PANEL_WIDTH).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    requests = panel::show(ui, &mut self.knobs, &status, &mut rects);
                });
            });
            egui::CentralPanel::no_frame().show(ui, |ui| {
                let available = ui.available_rect_before_wrap();
                let (_, response) = ui.allocate_exact_size(available.size(), egui::Sense::click_and_drag());
                // The image, scaled to fit the panel, its aspect kept.
                let (w, h) = (self.knobs.size.0 as f32, self.knobs.size.1 as f32);
                let scale = (available.width() / w).min(available.height() / h);
                image_rect = egui::Rect::from_center_size(available.center(), egui::vec2(w * scale, h * scale));
                draw_image(ui, &self.knobs, &status, texture, image_rect);
                draw_hud(ui, &status, available);
                navigate_with(ui, &response, &mut self.camera, self.knobs.navigation, self.loaded.diagonal, image_rect.height() / h);
            });
        });
        gpu.egui_state.handle_platform_output(&gpu.window, std::mem::take(&mut output.platform_output));
        UiPass { output, requests, rects, image_rect }
    }

    /// What the panel's changes and the camera's move call for: the camera's home and depth
    /// range, a new average, a stale stage image, a reference to trace. Returns what a reference
    /// of the view now is of.
    fn react(&mut self, gpu: &Gpu, requests: &panel::Requests, before: &Knobs, before_camera: vsao::Camera) -> crate::ReferenceKey {
        if requests.reset_camera {
            self.camera = self.loaded.home;
        }
        if self.camera != before_camera {
            self.camera.fit_near_far(&self.loaded.scene.mesh.bounds());
        }
        if panel::changes_ao(before, &self.knobs) || self.camera != before_camera {
            self.accumulated = 0;
        }
        if self.knobs.showing != before.showing || self.accumulated == 0 {
            self.stage_stale = true;
        }
        let wants_reference = self.knobs.wipe && self.knobs.reference;
        let key = reference_key(&self.knobs, &self.camera, self.scene_generation);
        let running = matches!(reference_state(&self.reference, &key), ReferenceState::Running(_));
        if wants_reference && !running && (requests.compute_reference || self.reference.is_none()) {
            self.reference = Some(ReferenceJob::start(self.loaded.scene.mesh.clone(), key, gpu.window.clone()));
        }
        if self.knobs.size != before.size {
            // Keep the framing's aspect: the fov is vertical, so only the width changes the view.
            gpu.window.request_redraw();
        }
        key
    }

    /// Records the AO of the frame into `encoder`: the shown texture made for the size, the
    /// reference loaded once traced, one more frame of each side averaged while the average is
    /// incomplete, and the display of the mean. Returns whether a frame was rendered and the
    /// reference's state.
    fn render_ao(&mut self, gpu: &mut Gpu, encoder: &mut wgpu::CommandEncoder, key: &crate::ReferenceKey) -> (bool, ReferenceState) {
        let (device, queue) = (gpu.ctx.device.clone(), gpu.ctx.queue.clone());
        let (w, h) = self.knobs.size;
        if gpu.present.resize(&device, w, h) {
            let view = gpu.present.shown().expect("just made");
            match gpu.shown_id {
                Some(id) => gpu.egui_renderer.update_egui_texture_from_wgpu_texture(&device, view, wgpu::FilterMode::Linear, id),
                None => gpu.shown_id = Some(gpu.egui_renderer.register_native_texture(&device, view, wgpu::FilterMode::Linear)),
            }
            self.accumulated = 0;
            if let Some(job) = &mut self.reference {
                job.loaded = false;
            }
        }
        // A reference traced for this view goes into the right side's mean, once.
        let reference_state = reference_state(&self.reference, key);
        if let (Some(job), ReferenceState::Ready) = (&mut self.reference, &reference_state) {
            if !job.loaded {
                if let Some(Ok(values)) = job.result.lock().unwrap_or_else(|p| p.into_inner()).as_ref() {
                    job.loaded = gpu.present.load(&queue, 1, values);
                }
            }
        }
        let reference_loaded = reference_state == ReferenceState::Ready && self.reference.as_ref().is_some_and(|j| j.loaded);
        let mut rendered_now = false;
        if self.accumulated < self.knobs.accumulate {
            match render_sides(gpu, encoder, &self.knobs, &self.camera, self.accumulated, self.rendered as u32) {
                Ok(()) => {
                    self.accumulated += 1;
                    self.rendered += 1;
                    rendered_now = true;
                    if self.message.as_ref().is_some_and(|(_, e)| *e) {
                        self.message = None;
                    }
                }
                Err(e) => {
                    self.message = Some((e, true));
                    // Nothing more to average until a knob changes.
                    self.accumulated = self.knobs.accumulate;
                }
            }
        }
        if let Showing::Live(shown) = self.knobs.showing {
            let last = gpu.renderer.last_frame();
            if let Ok((depth, normals)) = last.gbuffer_textures() {
                let wipe = self.knobs.wipe && (!self.knobs.reference || reference_loaded);
                let split = if wipe { (self.knobs.split * w as f32).round() as u32 } else { u32::MAX };
                let params = DisplayParams { shown, split, origin: last.output_origin(), near: self.camera.near, far: self.camera.far };
                let (nv, dv) = (normals.create_view(&Default::default()), depth.create_view(&Default::default()));
                gpu.present.display(&device, &queue, encoder, params, &nv, &dv);
            }
        }
        (rendered_now, reference_state)
    }

    /// After the submission: the frame's time, the stages' times from the ring, and the stage
    /// image read back when it is shown and stale.
    fn after_frame(&mut self, gpu: &mut Gpu, rendered_now: bool) {
        if rendered_now {
            // Once more, so that the panel shows the frame just averaged.
            gpu.window.request_redraw();
            let now = std::time::Instant::now();
            if let Some(last) = self.last_frame {
                self.frame_ms = Some(now.duration_since(last).as_secs_f64() * 1e3);
            }
            self.last_frame = Some(now);
        } else {
            self.last_frame = None;
        }
        if let Some(t) = gpu.renderer.frame_timings().and_then(|t| t.ms) {
            self.stages = Some(t);
        }
        let Showing::Stage(which) = self.knobs.showing else { return };
        if !self.stage_stale || self.accumulated == 0 {
            return;
        }
        self.stage_stale = false;
        let uses = self.knobs.sides[0].method;
        let fits = (!which.needs_voxels() || uses.uses_voxels()) && (!which.needs_multires() || uses == Method::Vsao);
        let image = if fits {
            debug_image(&gpu.renderer, which).map_err(|e| e.to_string())
        } else {
            Err(format!(
                "{} needs method {}",
                Showing::Stage(which).label(),
                if which.needs_multires() { "vsao" } else { "vsao or vsao-full" }
            ))
        };
        match image {
            Ok(img) => {
                let color = egui::ColorImage::from_rgb([img.width as usize, img.height as usize], &img.rgb);
                self.stage_texture = Some(self.egui.load_texture("vsao_view_stage", color, egui::TextureOptions::NEAREST));
            }
            Err(e) => {
                self.stage_texture = None;
                self.message = Some((e, true));
            }
        }
        gpu.window.request_redraw();
    }

    /// Saves the AO when the panel or Ctrl+S asks, or, with `--exit-after-screenshot`, once the
    /// average is `complete`, and then closes.
    fn save_if_asked(&mut self, gpu: &Gpu, event_loop: &ActiveEventLoop, asked: bool, complete: bool) {
        let save_now = asked || self.egui.input(|i| i.modifiers.command && i.key_pressed(egui::Key::S));
        let batch = self.outputs.exit_after_screenshot && complete && !self.screenshot_done && self.rendered > 0;
        if !(save_now || batch) {
            return;
        }
        let path = self.outputs.screenshot.clone().unwrap_or_else(|| next_free("vsao-view", "png"));
        match save_ao(gpu, &path) {
            Ok(()) => self.saved_to = Some(path.display().to_string()),
            Err(e) => {
                if batch {
                    self.fatal = Some(crate::ViewError::Window(format!("saving the AO: {e}")));
                }
                self.message = Some((e, true));
            }
        }
        if batch {
            self.screenshot_done = true;
            event_loop.exit();
        }
    }
}

/// The image in `rect`, and over it the wipe's line and the two sides' labels.
fn draw_image(ui: &egui::Ui, knobs: &Knobs, status: &Status, texture: Option<egui::TextureId>, rect: egui::Rect) {
    let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
    if let Some(id) = texture {
        ui.painter().image(id, rect, uv, egui::Color32::WHITE);
    }
    // The right side of the wipe: a rendered technique, or the reference once traced.
    let reference_shown = knobs.wipe && knobs.reference && status.reference == ReferenceState::Ready;
    let show_wipe = knobs.wipe && (!knobs.reference || reference_shown);
    if !show_wipe || !matches!(knobs.showing, Showing::Live(_)) {
        return;
    }
    let color = egui::Color32::from_rgb(255, 200, 0);
    let x = rect.left() + knobs.split * rect.width();
    ui.painter().line_segment([egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())], (1.5, color));
    let font = egui::FontId::proportional(13.0);
    let right = if knobs.reference { format!("reference ({} rays)", knobs.reference_spp) } else { knobs.sides[1].label() };
    let painter = ui.painter();
    painter.text(rect.left_top() + egui::vec2(6.0, 4.0), egui::Align2::LEFT_TOP, knobs.sides[0].label(), font.clone(), color);
    painter.text(rect.right_top() + egui::vec2(-6.0, 4.0), egui::Align2::RIGHT_TOP, right, font, color);
}

/// The HUD, over the lower left corner of `area`.
fn draw_hud(ui: &egui::Ui, status: &Status, area: egui::Rect) {
    let font = egui::FontId::monospace(11.0);
    let lines = panel::hud_lines(status);
    let line_height = 14.0;
    let mut pos = area.left_bottom() + egui::vec2(8.0, -8.0 - line_height * lines.len() as f32);
    for line in lines {
        ui.painter().text(pos, egui::Align2::LEFT_TOP, line, font.clone(), egui::Color32::from_gray(200));
        pos.y += line_height;
    }
}

/// egui over the whole window, recorded after vsao's passes in `encoder`; submits the frame and
/// presents it.
fn present_ui(gpu: &mut Gpu, egui_ctx: &egui::Context, mut encoder: wgpu::CommandEncoder, mut output: egui::FullOutput) {
    let (device, queue) = (gpu.ctx.device.clone(), gpu.ctx.queue.clone());
    let ppp = output.pixels_per_point;
    let jobs = egui_ctx.tessellate(std::mem::take(&mut output.shapes), ppp);
    let mut textures = std::mem::take(&mut output.textures_delta);
    for (id, deltas) in textures.set.drain() {
        for delta in deltas {
            gpu.egui_renderer.update_texture(&device, &queue, id, &delta);
        }
    }
    let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: [gpu.config.width, gpu.config.height], pixels_per_point: ppp };
    let extra = gpu.egui_renderer.update_buffers(&device, &queue, &mut encoder, &jobs, &screen);
    let frame = match gpu.surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => Some(t),
        wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
            gpu.surface.configure(&device, &gpu.config);
            None
        }
        _ => None,
    };
    if let Some(frame) = &frame {
        let target = frame.texture.create_view(&Default::default());
        let mut pass = encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("vsao_view_egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r: 0.03, g: 0.03, b: 0.035, a: 1.0 }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            })
            .forget_lifetime();
        gpu.egui_renderer.render(&mut pass, &jobs, &screen);
    }
    queue.submit(extra.into_iter().chain([encoder.finish()]));
    if let Some(frame) = frame {
        gpu.window.pre_present_notify();
        queue.present(frame);
    }
    for id in textures.free.drain() {
        gpu.egui_renderer.free_texture(&id);
    }
}
