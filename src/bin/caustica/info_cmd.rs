//! `caustica info SCENE`: what a scene contains.

use std::fmt::Write;

use caustica::geometry::ShapeGeometry;
use caustica::scene::build::{LoadOptions, load_file};

use crate::cli::InfoArgs;
use crate::render_cmd::Failure;

pub fn run(args: &InfoArgs) -> Result<(), Failure> {
    // load leniently so that everything that would not render is listed, not just the first
    let opts = LoadOptions { params: args.define.clone(), lenient: true, ..Default::default() };
    let loaded = load_file(&args.scene, &opts).map_err(Failure::Scene)?;
    let s = &loaded.scene;
    let (w, h) = s.resolution();
    let mut out = String::new();
    let _ = writeln!(out, "scene: {}", args.scene.display());
    let c = &s.camera;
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
        s.sensor.spp,
        s.sensor.sampler,
        s.sensor.filter
    );
    let _ = writeln!(out, "integrator: {:?}", s.integrator);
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
    if loaded.warnings.is_empty() {
        let _ = writeln!(out, "would render: everything");
    } else {
        let _ = writeln!(out, "would not render as written ({} issues):", loaded.warnings.len());
        for w in &loaded.warnings {
            let _ = writeln!(out, "  {w}");
        }
    }
    crate::report::print_stdout(&out);
    Ok(())
}
