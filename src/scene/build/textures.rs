//! Texture plugins (`bitmap`, `checkerboard`) and colour-valued parameters that may be a
//! constant or a texture.

use std::sync::Arc;

use super::{Builder, Children};
use crate::image_io::read_image;
use crate::math::{Mat3, Rgb, Vec2, Vec3};
use crate::scene::error::{ErrorKind, SceneError, SceneResult};
use crate::scene::nodes::{ObjectClass, ObjectNode, Value};
use crate::scene::props::Props;
use crate::scene::spectrum::SpectrumUse;
use crate::spectral::colour::SpectrumKind;
use crate::spectral::spectrum::Spectrum;
use crate::texture::{Bitmap, FilterType, SpectralTexture, Texture, WrapMode};

pub(super) const SUPPORTED: &str = "bitmap, checkerboard, rawconstant, mesh_attribute";

/// Largest texture accepted, in texels.
const MAX_TEXELS: u64 = 1 << 28;

/// A colour parameter: a property (`rgb`, `spectrum`, `float`), a nested `<texture
/// name="…">`, or a `<ref name="…" id="…"/>` to a texture.
pub(super) fn texture_param<'n>(
    b: &mut Builder<'n>,
    p: &Props,
    children: &Children<'n>,
    name: &'static str,
    default: Rgb,
    usage: SpectrumUse,
) -> SceneResult<Texture> {
    if p.has(name) {
        return Ok(Texture::Constant(p.color(name, default, usage)?));
    }
    if let Some(c) = children.take_slot(name) {
        if c.node.class != ObjectClass::Texture {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                c.loc,
                format!("'{name}' must be a colour or a <texture>, not a <{}>", c.node.class.tag()),
            ));
        }
        return b.texture_value(c.node);
    }
    Ok(Texture::Constant(default))
}

/// A colour that enters transport as a colour (a reflectance or transmittance):
/// [`texture_param`] as a reflectance, made spectral in a scene loaded for spectral transport.
pub(super) fn colour_param<'n>(
    b: &mut Builder<'n>,
    p: &Props,
    children: &Children<'n>,
    name: &'static str,
    default: Rgb,
) -> SceneResult<Texture> {
    let t = texture_param(b, p, children, name, default, SpectrumUse::Reflectance)?;
    Ok(spectral_param(b, p, name, t, SpectrumKind::Reflectance))
}

/// The parameter `name`, read as `t`, for transport: in a spectral scene its own spectrum where
/// it is written as a `<spectrum>` (bounded by 1 for reflectances), else `t` as a
/// [`SpectralTexture`] of `kind`; `t` unchanged in RGB transport. Cost: one spectrum fit for a
/// constant colour.
pub(super) fn spectral_param(b: &Builder, p: &Props, name: &'static str, t: Texture, kind: SpectrumKind) -> Texture {
    if !b.opts.spectral {
        return t;
    }
    match scene_spectrum(p, name, kind == SpectrumKind::Reflectance) {
        Some(s) => Texture::Spectral(Box::new(SpectralTexture::with_spectrum(t, kind, s))),
        None => spectral(b, t, kind),
    }
}

/// The property `name` as its own spectrum when it is a `<spectrum>` (a list, uniform, or
/// `blackbody`), for spectral transport; `None` for `rgb`, `float` and textures.
pub(super) fn scene_spectrum(p: &Props, name: &'static str, reflectance: bool) -> Option<Spectrum> {
    match &p.get(name)?.value {
        Value::Spectrum(v) => Some(Spectrum::from_value(v, reflectance)),
        _ => None,
    }
}

/// `t` as a [`SpectralTexture`] of `kind` in a scene loaded for spectral transport, else
/// unchanged. Cost: one spectrum fit for a constant.
pub(super) fn spectral(b: &Builder, t: Texture, kind: SpectrumKind) -> Texture {
    if b.opts.spectral { Texture::Spectral(Box::new(SpectralTexture::new(t, kind))) } else { t }
}

/// The 2D affine texture-coordinate transform (`to_uv`, or Mitsuba 0.6's `uoffset`, `voffset`,
/// `uscale`, `vscale`).
fn uv_transform(p: &Props) -> SceneResult<Mat3> {
    if let Some(m) = p.matrix_opt("to_uv")? {
        let c = m.to_cols_array_2d();
        // keep the 2D affine part: x, y and the translation column
        return Ok(Mat3::from_cols(
            Vec3::new(c[0][0], c[0][1], 0.0),
            Vec3::new(c[1][0], c[1][1], 0.0),
            Vec3::new(c[3][0], c[3][1], 1.0),
        ));
    }
    let off = Vec2::new(p.float("uoffset", 0.0)?, p.float("voffset", 0.0)?);
    let scale = Vec2::new(p.float("uscale", 1.0)?, p.float("vscale", 1.0)?);
    Ok(Mat3::from_cols(Vec3::new(scale.x, 0.0, 0.0), Vec3::new(0.0, scale.y, 0.0), Vec3::new(off.x, off.y, 1.0)))
}

pub(super) fn build_texture<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<Texture> {
    let p = Props::new(o);
    let children = b.children(o)?;
    let t = match o.plugin.as_str() {
        "bitmap" => {
            let (name, loc) = p
                .string_opt("filename")?
                .ok_or_else(|| SceneError::at(ErrorKind::Missing, &o.loc, "'bitmap' needs a 'filename'"))?;
            let filter = match p.choice("filter_type", "bilinear", &["bilinear", "nearest"])? {
                "nearest" => FilterType::Nearest,
                _ => FilterType::Bilinear,
            };
            let wrap = match p.choice("wrap_mode", "repeat", &["repeat", "mirror", "clamp"])? {
                "mirror" => WrapMode::Mirror,
                "clamp" => WrapMode::Clamp,
                _ => WrapMode::Repeat,
            };
            let raw = p.bool("raw", false)?;
            // Mitsuba 3's storage format: texels are kept as f32 whichever is named
            p.choice("format", "variant", &["auto", "variant", "float16", "uint8"])?;
            let to_uv = uv_transform(&p)?;
            let path = b.resolve(o, name, loc)?;
            let image = load_bitmap(b, &path, raw, filter, wrap, loc)?;
            Texture::Bitmap { image, to_uv }
        }
        "rawconstant" => {
            // Mitsuba 3: a value used as it is (no colour-space conversion)
            let prop = p.get("value").ok_or_else(|| {
                SceneError::at(ErrorKind::Missing, &o.loc, "'rawconstant' needs a 'value' (a float or a vector)")
            })?;
            let v = match &prop.value {
                Value::Float(f) => Rgb::splat(*f as f32),
                Value::Integer(i) => Rgb::splat(*i as f32),
                Value::Vector(v) | Value::Point(v) => Rgb::new(v.x, v.y, v.z),
                other => {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        &prop.loc,
                        format!("'value' must be a float or a 3D vector (used as it is), not a {}", other.type_name()),
                    ));
                }
            };
            if !v.is_finite() {
                return Err(SceneError::at(ErrorKind::InvalidValue, &prop.value_loc, "'value' is not finite"));
            }
            Texture::Constant(v)
        }
        "checkerboard" => {
            let color0 = p.color("color0", Rgb::splat(0.4), SpectrumUse::Reflectance)?;
            let color1 = p.color("color1", Rgb::splat(0.2), SpectrumUse::Reflectance)?;
            Texture::Checkerboard { color0, color1, to_uv: uv_transform(&p)? }
        }
        "mesh_attribute" => {
            let (name, loc) = p.string_opt("name")?.ok_or_else(|| {
                SceneError::at(ErrorKind::Missing, &o.loc, "'mesh_attribute' needs a 'name' (such as vertex_color)")
            })?;
            if !(name.starts_with("vertex_") || name.starts_with("face_")) {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    loc,
                    format!("mesh attribute '{name}' must start with 'vertex_' or 'face_'"),
                ));
            }
            let scale = p.float_checked("scale", 1.0, "finite", |v| v.is_finite())?;
            let t = std::sync::Arc::new(crate::texture::AttributeTexture::new(name.to_string(), scale));
            b.mesh_attributes.push((t.clone(), o.loc.clone()));
            Texture::MeshAttribute(t)
        }
        _ => {
            b.unsupported(o, SUPPORTED, None)?;
            Texture::Constant(Rgb::splat(0.5))
        }
    };
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    Ok(t)
}

/// Loads (once per file and settings) a bitmap as linear RGB.
pub(super) fn load_bitmap(
    b: &mut Builder,
    path: &std::path::Path,
    raw: bool,
    filter: FilterType,
    wrap: WrapMode,
    loc: &crate::scene::SourceLocation,
) -> SceneResult<Arc<Bitmap>> {
    let key = (path.to_path_buf(), raw, filter == FilterType::Bilinear, wrap as u8);
    if let Some(bm) = b.bitmaps.get(&key) {
        return Ok(bm.clone());
    }
    let img = read_image(path, raw).map_err(|e| SceneError::at(ErrorKind::Io, loc, e.to_string()))?;
    if img.width as u64 * img.height as u64 > MAX_TEXELS {
        return Err(SceneError::at(
            ErrorKind::Scene,
            loc,
            format!(
                "texture '{}' is {}×{}, more than the {} texels accepted",
                path.display(),
                img.width,
                img.height,
                MAX_TEXELS
            ),
        ));
    }
    let bm =
        Arc::new(Bitmap::new(img.width as usize, img.height as usize, img.pixels, filter, wrap).ok_or_else(|| {
            SceneError::at(ErrorKind::InvalidValue, loc, format!("texture '{}' has no pixels", path.display()))
        })?);
    b.bitmaps.insert(key, bm.clone());
    Ok(bm)
}

/// Gives each `mesh_attribute` texture the values of the meshes that have its attribute;
/// an attribute that no mesh has is an error at the texture (as in Mitsuba 3).
pub(super) fn bind_mesh_attributes(b: &Builder) -> SceneResult<()> {
    use crate::geometry::ShapeGeometry;
    use crate::texture::BoundAttribute;
    for (tex, loc) in &b.mesh_attributes {
        let per_shape: Vec<Option<BoundAttribute>> = b
            .shapes
            .iter()
            .map(|s| match &s.geometry {
                ShapeGeometry::Mesh(m) => {
                    m.attributes.iter().find(|a| a.name == tex.name).map(|a| BoundAttribute::bind(a, &m.indices))
                }
                _ => None,
            })
            .collect();
        if per_shape.iter().all(|a| a.is_none()) {
            let mut known: Vec<&str> = b
                .shapes
                .iter()
                .filter_map(|s| match &s.geometry {
                    ShapeGeometry::Mesh(m) => Some(m.attributes.iter().map(|a| a.name.as_str())),
                    _ => None,
                })
                .flatten()
                .collect();
            known.sort_unstable();
            known.dedup();
            let hint = if known.is_empty() {
                "no mesh in the scene has attributes".to_string()
            } else {
                format!("the meshes have: {}", known.join(", "))
            };
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                loc,
                format!("no mesh has the attribute '{}'", tex.name),
            )
            .with_hint(hint));
        }
        tex.bind(per_shape);
    }
    Ok(())
}
