//! Shape plugins: `obj`, `ply`, `serialized`, `rectangle`, `cube`, `sphere`, `disk`, `cylinder`
//! (`shapegroup` and `instance` are in [`super::instances`]).

use rayon::prelude::*;

use super::{Builder, emitters};
use crate::geometry::{Cylinder, Disk, Shape, ShapeGeometry, Sphere, TriangleMesh, obj, ply, serialized};
use crate::math::{Mat3, Mat4, Vec3};
use crate::medium::MediumInterface;
use crate::scene::error::{ErrorKind, SceneError, SceneResult};
use crate::scene::nodes::{ObjectClass, ObjectNode};
use crate::scene::props::Props;

pub(super) const SUPPORTED: &str =
    "obj, ply, serialized, rectangle, cube, sphere, disk, cylinder, shapegroup, instance";

/// Largest mesh file accepted (bytes); bigger files are refused before reading.
const MAX_MESH_FILE: u64 = 8 << 30;

pub(super) fn build_shape<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<()> {
    let p = Props::new(o);
    let flip_normals = p.bool("flip_normals", false)?;
    let geometry = match o.plugin.as_str() {
        "obj" | "ply" | "serialized" => {
            let (name, loc) = p.string_opt("filename")?.ok_or_else(|| {
                SceneError::at(ErrorKind::Missing, &o.loc, format!("shape '{}' needs a 'filename'", o.plugin))
            })?;
            let mut face_normals = p.bool("face_normals", false)?;
            let flip_tex = if o.plugin == "obj" { p.bool("flip_tex_coords", true)? } else { false };
            let shape_index =
                if o.plugin == "serialized" { p.int_in("shape_index", 0, 0..=u32::MAX as i64)? as usize } else { 0 };
            let to_world = p.transform("to_world")?;
            let path = b.resolve(o, name, loc)?;
            let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            if size > MAX_MESH_FILE {
                return Err(SceneError::at(
                    ErrorKind::Scene,
                    loc,
                    format!("mesh '{name}' is {} GiB, more than the 8 GiB accepted", size >> 30),
                ));
            }
            let bytes = crate::resources::FileBytes::open(&path)
                .map_err(|e| SceneError::at(ErrorKind::Io, loc, format!("cannot read '{}': {e}", path.display())))?;
            let data = match o.plugin.as_str() {
                "obj" => obj::parse_obj(&bytes, flip_tex),
                "ply" => ply::parse_ply(&bytes),
                _ => serialized::parse_serialized(&bytes, shape_index).map(|m| {
                    // Mitsuba: the file's face-normal flag, or the parameter
                    face_normals |= m.face_normals;
                    m.data
                }),
            }
            .map_err(|m| SceneError::at(ErrorKind::InvalidValue, loc, format!("'{}': {m}", path.display())))?;
            let attribute_bytes: usize = data.attributes.iter().map(|a| a.values.len() * 4).sum();
            b.mesh_bytes += (data.positions.len() * 36 + data.indices.len() * 16 + attribute_bytes) as u64;
            let mut mesh =
                TriangleMesh::new(data.positions, data.normals, data.uvs, data.indices, &to_world, face_normals)
                    .map_err(|e| SceneError::at(ErrorKind::InvalidValue, loc, format!("'{}': {e}", path.display())))?;
            mesh.attributes = data.attributes;
            let degenerate = (0..mesh.indices.len()).into_par_iter().filter(|&i| mesh.triangle_area(i) == 0.0).count();
            if degenerate > 0 {
                b.warn(
                    Some(loc),
                    format!(
                        "'{name}': {degenerate} of {} triangles have zero area and are skipped",
                        mesh.indices.len()
                    ),
                );
            }
            ShapeGeometry::Mesh(mesh)
        }
        "rectangle" => ShapeGeometry::Mesh(TriangleMesh::rectangle(&p.transform("to_world")?)),
        "cube" => ShapeGeometry::Mesh(TriangleMesh::cube(&p.transform("to_world")?)),
        "sphere" => {
            let center = p.point_opt("center")?.unwrap_or(Vec3::ZERO);
            let radius = p.float_checked("radius", 1.0, "positive", |r| r > 0.0)?;
            let to_world = p.transform("to_world")?;
            // Mitsuba: to_world · translate(center) · scale(radius), which must stay a sphere
            let m = to_world.m * Mat4::from_translation(center) * Mat4::from_scale(Vec3::splat(radius));
            let lin = Mat3::from_mat4(m);
            let (sx, sy, sz) = (lin.x_axis.length(), lin.y_axis.length(), lin.z_axis.length());
            let ortho =
                lin.x_axis.dot(lin.y_axis).abs() + lin.x_axis.dot(lin.z_axis).abs() + lin.y_axis.dot(lin.z_axis).abs();
            if (sx - sy).abs() > 1e-4 * sx || (sx - sz).abs() > 1e-4 * sx || ortho > 1e-4 * sx * sx {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    &o.loc,
                    "a sphere's to_world may only rotate, translate and scale uniformly",
                )
                .with_hint("use an obj or ply mesh for ellipsoids"));
            }
            let rotation = Mat3::from_cols(lin.x_axis / sx, lin.y_axis / sy, lin.z_axis / sz);
            ShapeGeometry::Sphere(Sphere { center: m.w_axis.truncate(), radius: sx, rotation })
        }
        "disk" => {
            let t = p.transform("to_world")?;
            ShapeGeometry::Disk(
                Disk::new(t).ok_or_else(|| {
                    SceneError::at(ErrorKind::InvalidValue, &o.loc, "the disk's to_world collapses it")
                })?,
            )
        }
        "cylinder" => {
            let p0 = p.point_opt("p0")?.unwrap_or(Vec3::ZERO);
            let p1 = p.point_opt("p1")?.unwrap_or(Vec3::Z);
            let radius = p.float_checked("radius", 1.0, "positive", |r| r > 0.0)?;
            let t = p.transform("to_world")?;
            ShapeGeometry::Cylinder(Cylinder::from_axis(p0, p1, radius, &t).ok_or_else(|| {
                SceneError::at(
                    ErrorKind::InvalidValue,
                    &o.loc,
                    "the cylinder is degenerate: p0 and p1 coincide, or its to_world collapses it",
                )
            })?)
        }
        "sdfgrid" => {
            b.unsupported(
                o,
                SUPPORTED,
                Some("signed-distance grids are not rendered; convert the surface to a mesh (e.g. by marching cubes)"),
            )?;
            return Ok(());
        }
        _ => {
            b.unsupported(o, SUPPORTED, None)?;
            return Ok(());
        }
    };
    check_extent(&geometry, o)?;
    let shape_index = b.shapes.len() as u32;
    let children = b.children(o)?;
    let bsdfs = children.take_class(ObjectClass::Bsdf);
    if bsdfs.len() > 1 {
        return Err(SceneError::at(ErrorKind::InvalidValue, bsdfs[1].loc, "a shape can have only one BSDF"));
    }
    let ems = children.take_class(ObjectClass::Emitter);
    // Mitsuba 0.x: a shape with media but no BSDF is an index-matched boundary
    let legacy_boundary = b.version.0 < 2
        && bsdfs.is_empty()
        && (children.peek_slot("interior").is_some() || children.peek_slot("exterior").is_some());
    let bsdf = match bsdfs.first() {
        Some(c) => b.bsdf_index(*c)?,
        None if legacy_boundary => b.null_bsdf(),
        None => b.default_bsdf(!ems.is_empty()),
    };
    if ems.len() > 1 {
        return Err(SceneError::at(ErrorKind::InvalidValue, ems[1].loc, "a shape can carry only one emitter"));
    }
    let mut emitter = None;
    if let Some(c) = ems.first() {
        if c.node.plugin != "area" {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                c.loc,
                format!("only 'area' emitters can be attached to a shape, not '{}'", c.node.plugin),
            ));
        }
        if b.bsdfs.get(bsdf as usize).is_some_and(|x| x.has_mask()) {
            return Err(SceneError::at(
                ErrorKind::Unsupported,
                c.loc,
                "an emitting shape cannot have a 'mask' BSDF (its emission would be masked too)",
            ));
        }
        if let Some(e) = emitters::build_emitter(b, c.node, Some(shape_index))? {
            emitter = Some(b.push_emitter(e));
        }
    }
    let interior = children.take_slot("interior").map(|c| b.medium_index(c)).transpose()?;
    let exterior = children.take_slot("exterior").map(|c| b.medium_index(c)).transpose()?;
    if let Some(m) =
        children.take_class(ObjectClass::Medium).into_iter().find(|c| !matches!(c.slot, Some("interior" | "exterior")))
    {
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            m.loc,
            "a shape's medium must be named 'interior' or 'exterior'",
        ));
    }
    let media = MediumInterface { interior, exterior, is_transition: interior.is_some() || exterior.is_some() };
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    let name = o.id.clone().unwrap_or_else(|| o.plugin.clone());
    let shape = Shape { geometry, bsdf, emitter, flip_normals, name, media };
    if shape.area() == 0.0 {
        b.warn(Some(&o.loc), format!("shape '{}' has no area and cannot be seen", shape.name));
    }
    b.shapes.push(shape);
    Ok(())
}

/// Largest coordinate accepted for geometry: far beyond any scene's size, small enough that the
/// BVH's areas and costs (products of two extents and a primitive count) stay finite in f32.
pub(super) const MAX_COORDINATE: f32 = 1e14;

/// Refuses geometry that a transform (or the file) put at non-finite or absurdly large
/// coordinates, before it reaches the BVH builder.
pub(super) fn check_extent(g: &ShapeGeometry, o: &ObjectNode) -> SceneResult<()> {
    let bounds = match g {
        ShapeGeometry::Mesh(m) => {
            if let Some(i) = m.positions.iter().position(|p| !p.is_finite()) {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    &o.loc,
                    format!("the shape's to_world makes vertex {i} non-finite"),
                ));
            }
            m.bounds()
        }
        ShapeGeometry::Sphere(s) => s.bounds(),
        ShapeGeometry::Disk(d) => d.bounds(),
        ShapeGeometry::Cylinder(c) => c.bounds(),
    };
    let ok = |v: Vec3| v.is_finite() && v.abs().max_element() <= MAX_COORDINATE;
    let empty = bounds.min.x == f32::INFINITY && bounds.max.x == f32::NEG_INFINITY;
    let fine = empty || (ok(bounds.min) && ok(bounds.max));
    if !fine {
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            &o.loc,
            format!(
                "the shape reaches coordinates from {:?} to {:?}: non-finite or beyond ±{MAX_COORDINATE:e}",
                bounds.min, bounds.max
            ),
        )
        .with_hint("check the shape's to_world (a scale or translation out of range?) and its file's units"));
    }
    Ok(())
}
