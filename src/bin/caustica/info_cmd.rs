//! `caustica info SCENE`: what a scene contains.

use std::fmt::Write;

use caustica::geometry::ShapeGeometry;
use caustica::scene::build::LoadOptions;
use caustica::session::Session;

use crate::cli::InfoArgs;
use crate::render_cmd::Failure;

pub fn run(args: &InfoArgs) -> Result<(), Failure> {
    // load leniently so that everything that would not render is listed, not just the first
    let opts = LoadOptions { params: args.define.clone(), lenient: true, ..Default::default() };
    let session = Session::load_file(&args.scene, &opts).map_err(Failure::Scene)?;
    let s = session.scene();
    let sensor = session.sensor();
    let (w, h) = sensor.resolution();
    let mut out = String::new();
    let _ = writeln!(out, "scene: {}", args.scene.display());
    let c = &sensor.camera;
    let p = c.position();
    let f = c.forward();
    let _ = writeln!(
        out,
        "camera: {w}×{h}, horizontal fov {:.2}°, at ({:.4}, {:.4}, {:.4}) looking ({:.3}, {:.3}, {:.3}), {} spp ({:?} sampler), filter {:?}",
        (2.0 * c.tan_half.x.atan()).to_degrees(),
        p.x,
        p.y,
        p.z,
        f.x,
        f.y,
        f.z,
        sensor.spp,
        sensor.sampler,
        sensor.filter
    );
    let _ = writeln!(out, "integrator: {:?}", session.integrator());
    let b = s.bounds();
    let _ = writeln!(
        out,
        "bounds: ({:.4}, {:.4}, {:.4}) to ({:.4}, {:.4}, {:.4})",
        b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z
    );
    let tris: usize =
        s.shapes.iter().map(|sh| if let ShapeGeometry::Mesh(m) = &sh.geometry { m.indices.len() } else { 0 }).sum();
    let _ = writeln!(
        out,
        "shapes: {} ({} triangles, {} primitives in the BVH)",
        s.shapes.len(),
        tris,
        s.accel.primitive_count()
    );
    for sh in &s.shapes {
        let kind = match &sh.geometry {
            ShapeGeometry::Mesh(m) => format!("mesh, {} triangles", m.indices.len()),
            ShapeGeometry::Sphere(sp) => format!("sphere, radius {}", sp.radius),
            ShapeGeometry::Disk(_) => "disk".to_string(),
            ShapeGeometry::Cylinder(_) => "cylinder".to_string(),
        };
        let bsdf = &s.bsdfs[sh.bsdf as usize];
        let bsdf_name = format!("{bsdf:?}");
        let bsdf_name = bsdf_name.split(['(', ' ', '{']).next().unwrap_or("");
        let _ = writeln!(
            out,
            "  {:<24} {kind:<28} area {:<12.5} bsdf {bsdf_name}{}",
            sh.name,
            sh.area(),
            if sh.emitter.is_some() { ", emitter" } else { "" }
        );
    }
    let _ = writeln!(out, "bsdfs: {}", s.bsdfs.len());
    let _ = writeln!(out, "emitters: {}", s.emitters.len());
    for e in &s.emitters {
        let pw = e.power(&s.shapes);
        let _ = writeln!(out, "  {:<12} power ({:.4}, {:.4}, {:.4}) W", e.kind_name(), pw.r, pw.g, pw.b);
    }
    let warnings: Vec<_> = session.warnings().collect();
    if warnings.is_empty() {
        let _ = writeln!(out, "would render: everything");
    } else {
        let _ = writeln!(out, "would not render as written ({} issues):", warnings.len());
        for w in &warnings {
            let _ = writeln!(out, "  {w}");
        }
    }
    crate::report::print_stdout(&out);
    Ok(())
}
