//! Emitter plugins: `area`, `point`, `spot` (with Mitsuba 3's `texture`), `projector`,
//! `directional`, `constant`, `envmap`.

use super::{Builder, textures};
use crate::light::*;
use crate::math::{Frame, Motion, Rgb, Vec3};
use crate::scene::error::{ErrorKind, SceneError, SceneResult};
use crate::scene::nodes::{ObjectNode, SpectrumValue, Value};
use crate::scene::props::Props;
use crate::scene::spectrum::SpectrumUse;
use crate::spectral::colour::SpectrumKind;
use crate::spectral::spectrum::Spectrum;
use crate::texture::{FilterType, SpectralTexture, Texture, WrapMode};

pub(super) const SUPPORTED: &str = "area, point, spot, projector, directional, constant, envmap";

/// An emitter as loaded, with what the scene keeps beside it.
pub(super) struct BuiltEmitter {
    pub emitter: Emitter,
    /// The medium around a light that is not on a shape.
    pub medium: Option<u32>,
    /// Keyframed placement of a moving point or spot light.
    pub motion: Option<Motion>,
    /// Mitsuba's `sampling_weight`: the emitter's share in light sampling.
    pub sampling_weight: f32,
}

impl Builder<'_> {
    /// Adds a built emitter to the scene's list, with its medium, motion and sampling weight
    /// in the lists beside it, and returns its index. Every emitter goes in here, so the lists
    /// stay aligned.
    pub(super) fn push_emitter(&mut self, e: BuiltEmitter) -> u32 {
        let i = self.emitters.len() as u32;
        self.emitters.push(e.emitter);
        self.emitter_media.push(e.medium);
        self.emitter_motion.push(e.motion.map(std::sync::Arc::new));
        self.emitter_weights.push(e.sampling_weight);
        i
    }
}

/// Builds an emitter and the medium around it (lights not on a shape may name one); `shape`
/// is the shape an area emitter is attached to. `None` only under `--lenient` for an
/// unsupported plugin.
pub(super) fn build_emitter<'n>(
    b: &mut Builder<'n>,
    o: &'n ObjectNode,
    shape: Option<u32>,
) -> SceneResult<Option<BuiltEmitter>> {
    let p = Props::new(o);
    // keyframed placement, for the emitters that move (point and spot)
    let mut motion = None;
    let children = b.children(o)?;
    let medium = if shape.is_none() { b.surrounding_medium(&children)? } else { None };
    let em = SpectrumUse::Emission;
    let sampling_weight =
        p.float_checked("sampling_weight", 1.0, "non-negative and finite", |w| w >= 0.0 && w.is_finite())?;
    let e = match o.plugin.as_str() {
        "area" => {
            let Some(shape) = shape else {
                return Err(SceneError::at(ErrorKind::Scene, &o.loc, "an area emitter must be attached to a shape"));
            };
            if !p.has("radiance") && children.take_slot("radiance").is_none() {
                return Err(SceneError::at(ErrorKind::Missing, &o.loc, "an area emitter needs a 'radiance'"));
            }
            let radiance = sampled_by_uv(
                textures::texture_param(b, &p, &children, "radiance", Rgb::WHITE, em)?,
                &o.loc,
                "radiance",
            )?;
            // Mitsuba 0.6's `scale` multiplies the radiance
            let scale = p.float_checked("scale", 1.0, "non-negative", |s| s >= 0.0)?;
            let radiance = light_texture(b, &p, "radiance", radiance, scale);
            Emitter::Area(AreaLight { shape, radiance })
        }
        "point" => {
            let intensity = light_colour(b, &p, "intensity", p.color("intensity", Rgb::WHITE, em)?, 1.0);
            let (to_world, m) = p.motion_opt("to_world")?.unwrap_or_default();
            let position = match p.point_opt("position")? {
                Some(_) if m.is_some() => {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        &o.loc,
                        "a moving point light takes its position from its to_world animation, not from 'position'",
                    ));
                }
                Some(q) => q,
                None => to_world.translation(),
            };
            motion = m;
            Emitter::Point(PointLight { position, intensity })
        }
        "spot" => {
            let intensity = light_colour(b, &p, "intensity", p.color("intensity", Rgb::WHITE, em)?, 1.0);
            let (to_world, m) = p.motion_opt("to_world")?.unwrap_or_default();
            motion = m;
            let cutoff =
                p.float_checked("cutoff_angle", 20.0, "between 0 and 180 degrees", |a| a > 0.0 && a <= 180.0)?;
            let beam = p.float_checked("beam_width", cutoff * 0.75, "between 0 and the cutoff angle", |a| {
                a >= 0.0 && a <= cutoff
            })?;
            let axis = to_world.vector(Vec3::Z).normalize_or_zero();
            if axis == Vec3::ZERO {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    &o.loc,
                    "the spot light's to_world has no direction",
                ));
            }
            // the frame follows to_world's x and y: a texture is laid out along them
            let frame = Frame::from_normal_tangent(axis, to_world.vector(Vec3::X));
            let light =
                SpotLight::new(to_world.translation(), frame, intensity, cutoff.to_radians(), beam.to_radians());
            match children.take_slot("texture") {
                Some(c) => {
                    let t = child_texture(b, c, "texture")?;
                    if t.constant().is_some() {
                        b.warn(
                            Some(c.loc),
                            "a constant spot 'texture' changes nothing (as in Mitsuba): use 'intensity'",
                        );
                    }
                    // a modulation of the intensity (which is light already), converted
                    // texel by texel as Mitsuba 3's spectral variants do; a constant stays
                    // one, which the light ignores in both transports
                    let t = match t.constant() {
                        Some(_) => t,
                        None => textures::spectral(b, t, SpectrumKind::ReflectanceOrUnbounded),
                    };
                    Emitter::Spot(light.with_texture(t))
                }
                None => Emitter::Spot(light),
            }
        }
        "projector" => {
            let irradiance = match children.take_slot("irradiance") {
                Some(c) => child_texture(b, c, "irradiance")?,
                None => crate::texture::Texture::Constant(p.color("irradiance", Rgb::WHITE, em)?),
            };
            let aspect = match &irradiance {
                crate::texture::Texture::Bitmap { image, .. } => image.width as f32 / image.height as f32,
                _ => 1.0,
            };
            let irradiance = light_texture(b, &p, "irradiance", irradiance, 1.0);
            let scale = p.float_checked("scale", 1.0, "non-negative", |s| s >= 0.0 && s.is_finite())?;
            let to_world = p.transform("to_world")?;
            let axis = to_world.vector(Vec3::Z).normalize_or_zero();
            if axis == Vec3::ZERO {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    &o.loc,
                    "the projector's to_world has no direction",
                ));
            }
            let x_fov = projector_x_fov(&p, o, aspect)?;
            let frame = Frame::from_normal_tangent(axis, to_world.vector(Vec3::X));
            Emitter::Projector(ProjectorLight::new(to_world.translation(), frame, irradiance, scale, x_fov, aspect))
        }
        "directional" => {
            let irradiance = light_colour(b, &p, "irradiance", p.color("irradiance", Rgb::WHITE, em)?, 1.0);
            let to_world = p.transform("to_world")?;
            let d = match p.vector_opt("direction")? {
                Some((d, loc)) => {
                    let n = d.normalize_or_zero();
                    if n == Vec3::ZERO {
                        return Err(SceneError::at(ErrorKind::InvalidValue, loc, "'direction' must not be zero"));
                    }
                    n
                }
                None => to_world.vector(Vec3::Z).normalize_or_zero(),
            };
            Emitter::Directional(DirectionalLight { direction: d, irradiance, scene: SceneSphere::default() })
        }
        "constant" => {
            let radiance = light_colour(b, &p, "radiance", p.color("radiance", Rgb::WHITE, em)?, 1.0);
            Emitter::Constant(ConstantLight { radiance, scene: SceneSphere::default() })
        }
        "envmap" => {
            let (name, loc) = p
                .string_opt("filename")?
                .ok_or_else(|| SceneError::at(ErrorKind::Missing, &o.loc, "'envmap' needs a 'filename'"))?;
            let scale = p.float_checked("scale", 1.0, "non-negative", |s| s >= 0.0)?;
            let to_world = p.transform("to_world")?;
            let filter = match p.choice("filter_type", "bilinear", &["bilinear", "nearest"])? {
                "nearest" => FilterType::Nearest,
                _ => FilterType::Bilinear,
            };
            let path = b.resolve(o, name, loc)?;
            let image = textures::load_bitmap(b, &path, true, filter, WrapMode::Repeat, loc)?;
            Emitter::EnvMap(EnvMap::new(image, to_world, scale))
        }
        other => {
            let hint = match other {
                "sunsky" | "sky" | "sun" => {
                    Some("approximate the sun with a 'directional' emitter and the sky with an 'envmap'")
                }
                _ => None,
            };
            b.unsupported(o, SUPPORTED, hint)?;
            return Ok(None);
        }
    };
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    Ok(Some(BuiltEmitter { emitter: e, medium, motion, sampling_weight }))
}

/// An emitter's constant colour `rgb`, which is the property `name` times `scale`, with its
/// spectrum in a scene loaded for spectral transport: the scene's own `<spectrum>` list or
/// black body times `scale`, a uniform value as that multiple of D65 (white light, as Mitsuba
/// 3's spectral variants read it), or otherwise a spectrum fitted to `rgb` as light. Cost: one
/// fit, or a table of the black body.
fn light_colour(b: &Builder, p: &Props, name: &'static str, rgb: Rgb, scale: f32) -> LightColour {
    use crate::spectral::colour::fitted_emission;
    if !b.opts.spectral {
        return LightColour::new(rgb);
    }
    let s = match p.get(name).map(|prop| &prop.value) {
        Some(Value::Spectrum(SpectrumValue::Uniform(v))) => {
            Spectrum::Fitted(fitted_emission(Rgb::splat(*v as f32 * scale)))
        }
        _ => match textures::scene_spectrum(p, name, false) {
            Some(s) => s.scaled(scale),
            None => Spectrum::Fitted(fitted_emission(rgb)),
        },
    };
    LightColour::with_spectrum(rgb, s)
}

/// An emitter's texture `t` (the property `name`) times `scale`, as light in a scene loaded
/// for spectral transport: a constant with its spectrum ([`light_colour`]), anything else
/// converted where it is looked up, a bitmap texel by texel, each texel in the reflectance form
/// within [0, 1] and the unbounded form beyond, times D65. Cost: one fit for a constant.
fn light_texture(b: &Builder, p: &Props, name: &'static str, t: Texture, scale: f32) -> Texture {
    if let Some(c) = t.constant() {
        let c = c * scale;
        return match light_colour(b, p, name, c, scale).spectrum() {
            Some(s) => Texture::Spectral(Box::new(SpectralTexture::with_spectrum(
                Texture::Constant(c),
                SpectrumKind::Unbounded,
                s.clone(),
            ))),
            None => Texture::Constant(c),
        };
    }
    let t = if b.opts.spectral {
        Texture::Spectral(Box::new(SpectralTexture::light(t, SpectrumKind::ReflectanceOrUnbounded)))
    } else {
        t
    };
    if scale == 1.0 { t } else { t.scaled(scale) }
}

/// A texture given as a named child (`<texture name="…">` or a `<ref>` to one).
fn child_texture<'n>(b: &mut Builder<'n>, c: super::Child<'n>, name: &str) -> SceneResult<crate::texture::Texture> {
    if c.node.class != crate::scene::nodes::ObjectClass::Texture {
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            c.loc,
            format!("'{name}' must be a <texture>, not a <{}>", c.node.class.tag()),
        ));
    }
    sampled_by_uv(b.texture_value(c.node)?, c.loc, name)
}

/// An emitter's texture, which light sampling reads at texture coordinates alone: a
/// `mesh_attribute` (which needs a hit's triangle) is refused.
fn sampled_by_uv(
    t: crate::texture::Texture,
    loc: &crate::scene::error::SourceLocation,
    name: &str,
) -> SceneResult<crate::texture::Texture> {
    if matches!(t, crate::texture::Texture::MeshAttribute(_)) {
        return Err(SceneError::at(
            ErrorKind::Unsupported,
            loc,
            format!("a 'mesh_attribute' as an emitter's '{name}' is not supported (emitters are sampled by uv only)"),
        ));
    }
    Ok(t)
}

/// The projector's horizontal field of view in radians, from `fov` along `fov_axis` or, as
/// Mitsuba 3's cameras, `focal_length` (default 50 mm) across the diagonal; `aspect` is the
/// texture's width over height.
fn projector_x_fov(p: &Props, o: &ObjectNode, aspect: f32) -> SceneResult<f32> {
    let (fov, loc, axis) = match p.float_opt("fov")? {
        Some((f, loc)) => {
            let axis = p.choice("fov_axis", "x", &["x", "y", "diagonal", "smaller", "larger"])?;
            (f, loc.clone(), axis)
        }
        None => {
            let (text, loc) = match p.string_opt("focal_length")? {
                Some((s, loc)) => (s, loc.clone()),
                None => ("50mm", o.loc.clone()),
            };
            let fov = super::sensor::diagonal_fov_from_focal_length(text).ok_or_else(|| {
                SceneError::at(ErrorKind::InvalidValue, &loc, format!("'{text}' is not a focal length like \"50mm\""))
            })?;
            (fov, loc, "diagonal")
        }
    };
    if !(fov > 0.0 && fov < 180.0) {
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            &loc,
            format!("the field of view must be between 0 and 180 degrees, but is {fov}"),
        ));
    }
    let t = (0.5 * fov.to_radians()).tan();
    let tan_x = match axis {
        "y" => t * aspect,
        "diagonal" => t * aspect / (1.0 + aspect * aspect).sqrt(),
        "smaller" if aspect > 1.0 => t * aspect,
        "larger" if aspect < 1.0 => t * aspect,
        _ => t,
    };
    Ok(2.0 * tan_x.atan())
}
