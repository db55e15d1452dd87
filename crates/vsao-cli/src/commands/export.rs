//! `vsao export`: the scene as vsao renders it (the floor included) as OBJ, and its camera as JSON.

use serde_json::json;
use vsao::image_io;
use vsao::Result;

use super::shared::{check_outputs, load, scene_input, write_json};
use crate::args::ExportArgs;

pub(super) fn run(a: ExportArgs) -> Result<()> {
    check_outputs(&[Some(a.output.as_path()), a.camera.as_deref()], &scene_input(&a.scene))?;
    let loaded = load(&a.scene)?;
    let mesh = &loaded.scene.mesh;
    image_io::write_atomic(&a.output, |w| {
        writeln!(w, "# {} as vsao renders it: {} triangles", loaded.scene.name, mesh.triangle_count())?;
        for p in &mesh.positions {
            writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
        }
        for n in &mesh.normals {
            writeln!(w, "vn {} {} {}", n.x, n.y, n.z)?;
        }
        let normals = !mesh.normals.is_empty();
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [t[0] + 1, t[1] + 1, t[2] + 1];
            if normals {
                writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}")?;
            } else {
                writeln!(w, "f {a} {b} {c}")?;
            }
        }
        Ok(())
    })?;
    if let Some(p) = &a.camera {
        let (c, v) = (loaded.view.camera, &loaded.view);
        let j = json!({"eye": c.eye.to_array(), "target": c.target.to_array(), "up": c.up.to_array(), "fov_y_deg": c.fov_y_deg,
                       "near": c.near, "far": c.far, "width": v.width, "height": v.height,
                       "default_radius": loaded.default_radius, "diagonal": loaded.default_radius / vsao::scene::DEFAULT_RADIUS_FRACTION});
        write_json(p, &j)?;
    }
    eprintln!("vsao: {} ({} triangles) -> {}", loaded.scene.name, mesh.triangle_count(), a.output.display());
    Ok(())
}
