//! BSDF plugins: `diffuse`, `dielectric`, `thindielectric`, `roughdielectric`, `conductor`,
//! `roughconductor`, `plastic`, `roughplastic`, `principled`, `principledthin`, `twosided`,
//! `null`, and the wrappers `mask`, `blendbsdf`, `normalmap`, `bumpmap`.

use super::{Builder, Children, textures};
use crate::bsdf::*;
use crate::math::Rgb;
use crate::scene::dispersion::{Dispersion, GLASS_NAMES, RGB_WAVELENGTH};
use crate::scene::error::SourceLocation;
use crate::scene::error::{ErrorKind, SceneError, SceneResult, SceneWarning};
use crate::scene::nodes::{ObjectClass, ObjectNode, SpectrumValue, Value};
use crate::scene::props::Props;
use crate::scene::spectrum::{IOR_NAMES, SpectrumUse, named_ior};
use crate::spectral::colour::SpectrumKind;
use crate::spectral::spectrum::Spectrum;
use crate::texture::{SpectralTexture, Texture};

pub(super) const SUPPORTED: &str = "diffuse, dielectric, thindielectric, roughdielectric, conductor, roughconductor, plastic, roughplastic, twosided, null, mask, blendbsdf, normalmap, bumpmap, principled, principledthin";

/// An index of refraction property: a number, a material name, or a dispersive index
/// ([`crate::scene::dispersion`]). Returns the index (a dispersive one's at 550 nm) and the
/// dispersion with where it was given.
fn ior<'p>(
    p: &'p Props,
    name: &'static str,
    default: &str,
) -> SceneResult<(f32, Option<(Dispersion, &'p SourceLocation)>)> {
    let Some(prop) = p.get(name) else {
        return Ok((named_ior(default).expect("default IOR name is known"), None));
    };
    let dispersive = |d: Dispersion| (d.ior(RGB_WAVELENGTH) as f32, Some((d, &prop.value_loc)));
    let (v, dispersion) = match &prop.value {
        Value::Float(f) => (*f as f32, None),
        Value::Integer(i) => (*i as f32, None),
        Value::Spectrum(SpectrumValue::Uniform(v) | SpectrumValue::EqualEnergy(v)) => (*v as f32, None),
        Value::Spectrum(SpectrumValue::Sampled(pairs)) => dispersive(Dispersion::Sampled(pairs.clone())),
        Value::String(s) => match Dispersion::parse(s) {
            Ok(Some(d)) => dispersive(d),
            Err(e) => return Err(SceneError::at(ErrorKind::InvalidValue, &prop.value_loc, format!("'{name}': {e}"))),
            Ok(None) => (
                named_ior(s).ok_or_else(|| {
                    SceneError::at(
                        ErrorKind::InvalidValue,
                        &prop.value_loc,
                        format!("unknown material '{s}' for '{name}'"),
                    )
                    .with_hint(format!(
                        "known: {IOR_NAMES}; dispersive glasses: glass-NAME ({GLASS_NAMES}), or \
                             sellmeier:, cauchy:, abbe: coefficients"
                    ))
                })?,
                None,
            ),
        },
        v => {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                &prop.loc,
                format!("'{name}' must be a number or a material name, not a {}", v.type_name()),
            ));
        }
    };
    if !(v > 0.0) || !v.is_finite() {
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            &prop.value_loc,
            format!("'{name}' must be positive, but is {v}"),
        ));
    }
    Ok((v, dispersion))
}

/// The relative index `int_ior / ext_ior` (or Mitsuba's `eta`), and per wavelength when either
/// index is dispersive and `spectral` (a dielectric of a spectral scene: the ratio tabulated
/// per nanometre). A dispersive index that is not kept renders with its value at 550 nm, with
/// a warning saying why.
fn relative_eta(
    p: &Props,
    int_default: &str,
    spectral: bool,
    warnings: &mut Vec<SceneWarning>,
) -> SceneResult<(f32, Option<Spectrum>)> {
    if let Some((eta, loc)) = p.float_opt("eta")? {
        if !(eta > 0.0) {
            return Err(SceneError::at(ErrorKind::InvalidValue, loc, format!("'eta' must be positive, but is {eta}")));
        }
        return Ok((eta, None));
    }
    let (int, int_d) = ior(p, "int_ior", int_default)?;
    let (ext, ext_d) = ior(p, "ext_ior", "air")?;
    if int_d.is_none() && ext_d.is_none() {
        return Ok((int / ext, None));
    }
    if spectral {
        let at = |d: &Option<(Dispersion, &SourceLocation)>, n: f32, nm: f64| {
            d.as_ref().map_or(n as f64, |(d, _)| d.ior(nm))
        };
        let table = Spectrum::tabulated(|nm| (at(&int_d, int, nm) / at(&ext_d, ext, nm)) as f32);
        return Ok((int / ext, Some(table)));
    }
    for (name, d, n) in [("int_ior", &int_d, int), ("ext_ior", &ext_d, ext)] {
        if let Some((_, loc)) = d {
            let why = if p.obj.plugin.contains("dielectric") {
                "Caustica transports RGB here (render with --spectral to split light into colours)"
            } else {
                "only dielectrics split light by wavelength"
            };
            warnings.push(SceneWarning {
                message: format!(
                    "'{name}' is dispersive; {why}, so it renders with the index at {RGB_WAVELENGTH} nm, {n:.4}"
                ),
                location: Some((*loc).clone()),
            });
        }
    }
    Ok((int / ext, None))
}

fn distribution(p: &Props, default: &'static str) -> SceneResult<Microfacet> {
    let kind = match p.choice("distribution", default, &["beckmann", "ggx", "phong", "as"])? {
        "ggx" => MicrofacetType::Ggx,
        "beckmann" => MicrofacetType::Beckmann,
        other => {
            return Err(SceneError::at(
                ErrorKind::Unsupported,
                p.loc(),
                format!("microfacet distribution '{other}' is not supported (use beckmann or ggx)"),
            ));
        }
    };
    let check = |v: f32| v > 0.0 && v.is_finite();
    let (au, av) = if p.has("alpha_u") || p.has("alpha_v") {
        let au = p.float_checked("alpha_u", 0.1, "positive", check)?;
        let av = p.float_checked("alpha_v", 0.1, "positive", check)?;
        (au, av)
    } else {
        let a = p.float_checked("alpha", 0.1, "positive", check)?;
        (a, a)
    };
    let visible = p.bool("sample_visible", true)?;
    Ok(Microfacet::new(kind, au, av, visible))
}

/// [`distribution`] where `alpha`, `alpha_u` or `alpha_v` may also be a `<texture>` (Mitsuba 3's
/// `roughconductor` and `roughdielectric`): the textures go into an [`AlphaTexture`], and the
/// distribution's own α are their means.
fn textured_distribution<'n>(
    b: &mut Builder<'n>,
    p: &Props,
    children: &Children<'n>,
    default: &'static str,
) -> SceneResult<(Microfacet, Option<Box<AlphaTexture>>)> {
    let slot = |n: &str| children.peek_slot(n).is_some();
    if !(slot("alpha") || slot("alpha_u") || slot("alpha_v")) {
        return Ok((distribution(p, default)?, None));
    }
    let anisotropic = p.has("alpha_u") || p.has("alpha_v") || slot("alpha_u") || slot("alpha_v");
    let mut tex = |name: &'static str| -> SceneResult<Texture> {
        let t = textures::texture_param(b, p, children, name, Rgb::splat(0.1), SpectrumUse::Unbounded)?;
        no_mesh_attribute(&t, p, name)?;
        if let Some(c) = t.constant() {
            let v = c.luminance();
            if !(v > 0.0 && v.is_finite()) {
                let loc = p.get(name).map(|v| v.value_loc.clone()).unwrap_or_else(|| p.loc().clone());
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    &loc,
                    format!("'{name}' must be positive, but is {v}"),
                ));
            }
        }
        Ok(t)
    };
    let (tu, tv) = if anisotropic {
        (tex("alpha_u")?, tex("alpha_v")?)
    } else {
        let t = tex("alpha")?;
        (t.clone(), t)
    };
    // the kind and sampling flag as for constant roughness; α from the textures' means
    let kind_only = distribution(p, default)?;
    let mean = |t: &Texture| t.mean().luminance().max(1e-4);
    let d = Microfacet::new(kind_only.kind, mean(&tu), mean(&tv), kind_only.sample_visible);
    Ok((d, Some(Box::new(AlphaTexture { alpha_u: tu, alpha_v: tv }))))
}

/// Conductor `eta`/`k`: explicit values, else a named material (default: a perfect mirror).
fn conductor_ior(b: &mut Builder, p: &Props) -> SceneResult<(Rgb, Rgb)> {
    let eta = p.color_opt("eta", SpectrumUse::Unbounded)?;
    let k = p.color_opt("k", SpectrumUse::Unbounded)?;
    let material = p.string_opt("material")?;
    match (eta, k) {
        (Some((e, _)), Some((k, _))) => {
            if let Some((_, loc)) = material {
                b.warn(Some(loc), "'material' is ignored because 'eta' and 'k' are given");
            }
            Ok((e, k))
        }
        (None, None) => {
            let (name, loc) = material.unwrap_or(("none", p.loc()));
            crate::scene::conductors::named_conductor(name).ok_or_else(|| {
                SceneError::at(ErrorKind::InvalidValue, loc, format!("unknown conductor material '{name}'"))
                    .with_hint(format!("known: {}", crate::scene::conductors::CONDUCTOR_NAMES))
            })
        }
        _ => Err(SceneError::at(ErrorKind::InvalidValue, p.loc(), "a conductor needs both 'eta' and 'k' (or neither)")),
    }
}

/// [`conductor_ior`] where `eta` or `k` may be a `<texture>` (Mitsuba 3 accepts both as
/// textures): the pair goes into an [`IorTexture`] (a constant for the one given as a value).
fn conductor_ior_textured<'n>(
    b: &mut Builder<'n>,
    p: &Props,
    children: &Children<'n>,
) -> SceneResult<(Rgb, Rgb, Option<Box<IorTexture>>)> {
    let slot = |n: &str| children.peek_slot(n).is_some();
    if !(slot("eta") || slot("k")) {
        let (eta, k) = conductor_ior(b, p)?;
        if !b.opts.spectral {
            return Ok((eta, k, None));
        }
        // spectral transport looks the index up per wavelength, as a textured one is: a
        // `<spectrum>` list as written, an RGB value as its spectrum, a named material's
        // measured spectra as Mitsuba 3's spectral variants read them
        let named = (!p.has("eta") && !p.has("k")).then(|| p.string_opt("material")).transpose()?.flatten();
        let measured = named.and_then(|(name, _)| crate::scene::conductors::named_conductor_spectra(name));
        let ior = match measured {
            Some((eta_nm, k_nm)) => {
                let tabulated = |c, s: &[(f32, f32)]| {
                    let s = Spectrum::Sampled(s.into());
                    Texture::Spectral(Box::new(SpectralTexture::with_spectrum(
                        Texture::Constant(c),
                        SpectrumKind::Unbounded,
                        s,
                    )))
                };
                IorTexture { eta: tabulated(eta, eta_nm), k: tabulated(k, k_nm) }
            }
            None => {
                let unbounded =
                    |name, c| textures::spectral_param(b, p, name, Texture::Constant(c), SpectrumKind::Unbounded);
                IorTexture { eta: unbounded("eta", eta), k: unbounded("k", k) }
            }
        };
        return Ok((eta, k, Some(Box::new(ior))));
    }
    if !((p.has("eta") || slot("eta")) && (p.has("k") || slot("k"))) {
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            p.loc(),
            "a conductor needs both 'eta' and 'k' (or neither)",
        ));
    }
    if let Some((_, loc)) = p.string_opt("material")? {
        b.warn(Some(loc), "'material' is ignored because 'eta' and 'k' are given");
    }
    let un = SpectrumUse::Unbounded;
    let eta = textures::texture_param(b, p, children, "eta", Rgb::BLACK, un)?;
    let k = textures::texture_param(b, p, children, "k", Rgb::WHITE, un)?;
    no_mesh_attribute(&eta, p, "eta")?;
    no_mesh_attribute(&k, p, "k")?;
    let (eta_mean, k_mean) = (eta.mean(), k.mean());
    let eta = textures::spectral(b, eta, SpectrumKind::Unbounded);
    let k = textures::spectral(b, k, SpectrumKind::Unbounded);
    Ok((eta_mean, k_mean, Some(Box::new(IorTexture { eta, k }))))
}

pub(super) fn build_bsdf<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<Bsdf> {
    let p = Props::new(o);
    let children = b.children(o)?;
    let refl = SpectrumUse::Reflectance;
    let bsdf = match o.plugin.as_str() {
        "diffuse" => {
            let reflectance = textures::colour_param(b, &p, &children, "reflectance", Rgb::splat(0.5))?;
            Bsdf::Diffuse(Diffuse { reflectance })
        }
        "dielectric" | "thindielectric" | "roughdielectric" => {
            let (eta, dispersion) = relative_eta(&p, "bk7", b.opts.spectral, &mut b.warnings)?;
            let specular_reflectance = textures::colour_param(b, &p, &children, "specular_reflectance", Rgb::WHITE)?;
            let specular_transmittance =
                textures::colour_param(b, &p, &children, "specular_transmittance", Rgb::WHITE)?;
            match o.plugin.as_str() {
                "dielectric" => {
                    Bsdf::Dielectric(Dielectric { eta, specular_reflectance, specular_transmittance, dispersion })
                }
                "thindielectric" => Bsdf::ThinDielectric(ThinDielectric {
                    eta,
                    specular_reflectance,
                    specular_transmittance,
                    dispersion,
                }),
                _ => {
                    let (distribution, alpha_texture) = textured_distribution(b, &p, &children, "beckmann")?;
                    Bsdf::RoughDielectric(RoughDielectric {
                        eta,
                        dispersion,
                        distribution,
                        specular_reflectance,
                        specular_transmittance,
                        alpha_texture,
                    })
                }
            }
        }
        "conductor" | "roughconductor" => {
            let (eta, k, ior_texture) = conductor_ior_textured(b, &p, &children)?;
            let specular_reflectance = textures::colour_param(b, &p, &children, "specular_reflectance", Rgb::WHITE)?;
            if o.plugin == "conductor" {
                Bsdf::Conductor(Conductor { eta, k, specular_reflectance, ior_texture })
            } else {
                let (distribution, alpha_texture) = textured_distribution(b, &p, &children, "beckmann")?;
                Bsdf::RoughConductor(RoughConductor {
                    eta,
                    k,
                    distribution,
                    specular_reflectance,
                    ior_texture,
                    alpha_texture,
                })
            }
        }
        "plastic" | "roughplastic" => {
            let (eta, _) = relative_eta(&p, "polypropylene", false, &mut b.warnings)?;
            let diffuse = textures::colour_param(b, &p, &children, "diffuse_reflectance", Rgb::splat(0.5))?;
            let specular = textures::colour_param(b, &p, &children, "specular_reflectance", Rgb::WHITE)?;
            no_mesh_attribute(&diffuse, &p, "diffuse_reflectance")?;
            no_mesh_attribute(&specular, &p, "specular_reflectance")?;
            let nonlinear = p.bool("nonlinear", false)?;
            if o.plugin == "plastic" {
                Bsdf::Plastic(Plastic::new(eta, diffuse, specular, nonlinear))
            } else {
                let distribution = distribution(&p, "beckmann")?;
                Bsdf::RoughPlastic(RoughPlastic::new(eta, distribution, diffuse, specular, nonlinear))
            }
        }
        "phong" => {
            let diffuse = textures::colour_param(b, &p, &children, "diffuse_reflectance", Rgb::splat(0.5))?;
            let specular = textures::colour_param(b, &p, &children, "specular_reflectance", Rgb::splat(0.2))?;
            let exponent =
                textures::texture_param(b, &p, &children, "exponent", Rgb::splat(30.0), SpectrumUse::Unbounded)?;
            if exponent.max_value() > 1e6 || !(exponent.mean().r >= 0.0) {
                return Err(SceneError::at(ErrorKind::InvalidValue, &o.loc, "phong's exponent must lie in [0, 10⁶]"));
            }
            if diffuse.max_value() + specular.max_value() > 1.0 {
                b.warnings.push(SceneWarning {
                    message: "phong: diffuse_reflectance + specular_reflectance exceeds 1 somewhere; the BSDF \
                              reflects more light than it receives there (as in Mitsuba)"
                        .into(),
                    location: Some(o.loc.clone()),
                });
            }
            Bsdf::Phong(Phong::new(diffuse, specular, exponent))
        }
        "principled" | "principledthin" => principled(b, &p, &children, o)?,
        "twosided" => {
            let nested = children.take_class(ObjectClass::Bsdf);
            let (front, back) = match nested.as_slice() {
                [f] => {
                    let f = nested_bsdf(b, f.node, o)?;
                    (f.clone(), f)
                }
                [f, k] => (nested_bsdf(b, f.node, o)?, nested_bsdf(b, k.node, o)?),
                _ => {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        &o.loc,
                        format!("'twosided' needs one or two nested BSDFs, found {}", nested.len()),
                    ));
                }
            };
            if matches!(front, Bsdf::TwoSided(..)) || matches!(back, Bsdf::TwoSided(..)) {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    &o.loc,
                    "a twosided BSDF cannot nest another twosided BSDF",
                ));
            }
            Bsdf::TwoSided(Box::new(front), Box::new(back))
        }
        "null" => Bsdf::Null,
        "mask" | "normalmap" | "bumpmap" => {
            let nested = children.take_class(ObjectClass::Bsdf);
            let nested = match nested.as_slice() {
                [n] => nested_bsdf(b, n.node, o)?,
                _ => {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        &o.loc,
                        format!("'{}' needs exactly one nested BSDF, found {}", o.plugin, nested.len()),
                    ));
                }
            };
            if o.plugin == "mask" {
                if nested.has_mask() {
                    return Err(SceneError::at(ErrorKind::InvalidValue, &o.loc, "a mask cannot nest another mask")
                        .with_hint("multiply the opacities into one texture"));
                }
                let opacity = textures::texture_param(b, &p, &children, "opacity", Rgb::splat(0.5), refl)?;
                Bsdf::Mask(Mask { opacity, nested: Box::new(nested) })
            } else if o.plugin == "bumpmap" {
                // Mitsuba: one nested texture of any name, the height field
                let textures = children.take_class(ObjectClass::Texture);
                let [t] = textures.as_slice() else {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        &o.loc,
                        format!("'bumpmap' needs exactly one nested <texture> (the height), found {}", textures.len()),
                    ));
                };
                let height = b.texture_value(t.node)?;
                no_inner_wrapper(&nested, o)?;
                let scale = p.float_checked("scale", 1.0, "finite", |v| v.is_finite())?;
                Bsdf::NormalMap(NormalMap {
                    normals: Perturbation::Bump { height, scale },
                    nested: Box::new(nested),
                    flip_invalid_normals: p.bool("flip_invalid_normals", true)?,
                    use_shadowing_function: p.bool("use_shadowing_function", true)?,
                })
            } else {
                let Some(c) = children.take_slot("normalmap") else {
                    return Err(SceneError::at(
                        ErrorKind::Missing,
                        &o.loc,
                        "'normalmap' needs a <texture name=\"normalmap\"> (a bitmap with raw=true)",
                    ));
                };
                if c.node.class != ObjectClass::Texture {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        c.loc,
                        format!("'normalmap' must be a <texture>, not a <{}>", c.node.class.tag()),
                    ));
                }
                let normals = Perturbation::NormalTexture(b.texture_value(c.node)?);
                no_inner_wrapper(&nested, o)?;
                // Mitsuba 3.9's defaults
                let flip_invalid_normals = p.bool("flip_invalid_normals", true)?;
                let use_shadowing_function = p.bool("use_shadowing_function", true)?;
                Bsdf::NormalMap(NormalMap {
                    normals,
                    nested: Box::new(nested),
                    flip_invalid_normals,
                    use_shadowing_function,
                })
            }
        }
        "blendbsdf" => {
            let nested = children.take_class(ObjectClass::Bsdf);
            let (b0, b1) = match nested.as_slice() {
                [x, y] => (nested_bsdf(b, x.node, o)?, nested_bsdf(b, y.node, o)?),
                _ => {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        &o.loc,
                        format!("'blendbsdf' needs exactly two nested BSDFs, found {}", nested.len()),
                    ));
                }
            };
            if !p.has("weight") && children.peek_slot("weight").is_none() {
                return Err(SceneError::at(
                    ErrorKind::Missing,
                    &o.loc,
                    "'blendbsdf' needs a 'weight' (a float or a texture in [0, 1])",
                ));
            }
            let weight = textures::texture_param(b, &p, &children, "weight", Rgb::splat(0.5), refl)?;
            if let Some(c) = weight.constant() {
                if !(0.0..=1.0).contains(&c.luminance()) {
                    let loc = p.get("weight").map(|v| v.value_loc.clone()).unwrap_or_else(|| o.loc.clone());
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        &loc,
                        format!("'weight' must be in [0, 1], but is {}", c.luminance()),
                    ));
                }
            }
            no_inner_wrapper(&b0, o)?;
            no_inner_wrapper(&b1, o)?;
            Bsdf::Blend(Blend { weight, bsdfs: Box::new([b0, b1]) })
        }
        other => {
            let hint = match other {
                "roughdiffuse" => Some("approximate it with 'diffuse'"),
                "hair" | "measured" | "pplastic" | "polarizer" | "retarder" | "circular" => {
                    Some("this plugin is on the roadmap")
                }
                _ => None,
            };
            b.unsupported(o, SUPPORTED, hint)?;
            // --lenient stand-in: a neutral grey diffuse surface
            return Ok(Bsdf::Diffuse(Diffuse { reflectance: Texture::Constant(Rgb::splat(0.5)) }));
        }
    };
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    Ok(bsdf)
}

/// A BSDF nested in the wrapper `o`. A dispersive dielectric cannot be one: hero-wavelength
/// MIS is kept for the dielectric's own sampling only, not through a wrapper's choices.
/// Cost: building the nested BSDF.
fn nested_bsdf<'n>(b: &mut Builder<'n>, node: &'n ObjectNode, o: &ObjectNode) -> SceneResult<Bsdf> {
    let nested = b.bsdf_value(node)?;
    if nested.is_dispersive() {
        return Err(SceneError::at(
            ErrorKind::Unsupported,
            &node.loc,
            format!("a dispersive dielectric cannot be nested in '{}' in spectral transport", o.plugin),
        )
        .with_hint("give the dielectric a constant index, or render without --spectral"));
    }
    Ok(nested)
}

/// Masks act where rays meet surfaces, and a bump map's normal is computed where a hit is
/// completed, both from the outermost BSDF (through `twosided` and, for bumps, `mask`); refuse
/// either nested deeper, where it could not be found.
fn no_inner_wrapper(nested: &Bsdf, o: &ObjectNode) -> SceneResult<()> {
    for (inner, what) in [(nested.has_mask(), "mask"), (nested.has_bump(), "bumpmap")] {
        if inner {
            return Err(SceneError::at(
                ErrorKind::Unsupported,
                &o.loc,
                format!("a '{what}' inside '{}' is not supported", o.plugin),
            )
            .with_hint(format!("put the {what} around the '{}'", o.plugin)));
        }
    }
    Ok(())
}

/// Mitsuba 3's `principled` and `principledthin`: every weight a float or a texture (read by
/// its scalar value); `principled` takes `eta` or `specular` (not both), `principledthin` a
/// (possibly textured) `eta`.
fn principled<'n>(b: &mut Builder<'n>, p: &Props, children: &Children<'n>, o: &ObjectNode) -> SceneResult<Bsdf> {
    let un = SpectrumUse::Unbounded;
    let weight = |b: &mut Builder<'n>, name: &'static str, default: f32| {
        textures::texture_param(b, p, children, name, Rgb::splat(default), un)
    };
    let base_color = textures::colour_param(b, p, children, "base_color", Rgb::splat(0.5))?;
    let roughness = weight(b, "roughness", 0.5)?;
    let anisotropic = weight(b, "anisotropic", 0.0)?;
    let spec_trans = weight(b, "spec_trans", 0.0)?;
    let spec_tint = weight(b, "spec_tint", 0.0)?;
    let sheen = weight(b, "sheen", 0.0)?;
    let sheen_tint = weight(b, "sheen_tint", 0.0)?;
    let flatness = weight(b, "flatness", 0.0)?;
    let rate = |name: &'static str| p.float_checked(name, 1.0, "non-negative", |v| v >= 0.0 && v.is_finite());
    // Mitsuba's `has_spec_trans`: the parameter given, and not as the number zero
    let transmits = children.peek_slot("spec_trans").is_some() || spec_trans.constant().is_some_and(|c| c.r != 0.0);
    if o.plugin == "principledthin" {
        let diff_trans = weight(b, "diff_trans", 0.0)?;
        let eta = weight(b, "eta", 1.5)?;
        if let Some(c) = eta.constant() {
            if !(c.r > 0.0 && c.r.is_finite()) {
                let loc = p.get("eta").map(|v| v.value_loc.clone()).unwrap_or_else(|| o.loc.clone());
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    &loc,
                    format!("'eta' must be positive, but is {}", c.r),
                ));
            }
        }
        let rates = [
            rate("specular_reflectance_sampling_rate")?,
            rate("specular_transmittance_sampling_rate")?,
            rate("diffuse_reflectance_sampling_rate")?,
            rate("diffuse_transmittance_sampling_rate")?,
        ];
        return Ok(Bsdf::PrincipledThin(Box::new(PrincipledThin {
            base_color,
            roughness,
            anisotropic,
            spec_trans,
            spec_tint,
            sheen,
            sheen_tint,
            flatness,
            diff_trans,
            eta,
            rates,
        })));
    }
    let metallic = weight(b, "metallic", 0.0)?;
    let clearcoat = weight(b, "clearcoat", 0.0)?;
    let clearcoat_gloss = weight(b, "clearcoat_gloss", 0.0)?;
    let eta = match (p.get("eta"), p.get("specular")) {
        (Some(_), Some(s)) => {
            return Err(SceneError::at(ErrorKind::InvalidValue, &s.loc, "give 'eta' or 'specular', not both")
                .with_hint("'specular' s sets eta = 2 / (1 - sqrt(0.08 s)) - 1"));
        }
        (Some(_), None) => {
            let eta = p.float_checked("eta", 1.5, "positive", |v| v > 0.0 && v.is_finite())?;
            // eta = 1 cannot refract
            if transmits && eta == 1.0 { 1.001 } else { eta }
        }
        _ => {
            let s = p.float_checked("specular", 0.5, "in [0, 12.5)", |v| (0.0..12.5).contains(&v))?;
            let s = if transmits && s == 0.0 { 1e-3 } else { s };
            2.0 / (1.0 - (0.08 * s).sqrt()) - 1.0
        }
    };
    let rates = [
        rate("main_specular_sampling_rate")?,
        rate("clearcoat_sampling_rate")?,
        rate("diffuse_reflectance_sampling_rate")?,
    ];
    Ok(Bsdf::Principled(Box::new(Principled {
        base_color,
        roughness,
        anisotropic,
        metallic,
        spec_trans,
        spec_tint,
        sheen,
        sheen_tint,
        flatness,
        clearcoat,
        clearcoat_gloss,
        eta,
        rates,
    })))
}

/// Some BSDFs take sampling weights or tables from a texture's mean when they are built, before
/// the meshes' attributes are bound; a `mesh_attribute` there is refused rather than averaged
/// as black.
fn no_mesh_attribute(t: &Texture, p: &Props, name: &'static str) -> SceneResult<()> {
    let t = match t {
        Texture::Spectral(s) => &s.texture,
        t => t,
    };
    if matches!(t, Texture::MeshAttribute(_)) {
        let loc = p.get(name).map(|v| v.value_loc.clone()).unwrap_or_else(|| p.loc().clone());
        return Err(SceneError::at(
            ErrorKind::Unsupported,
            &loc,
            format!("a 'mesh_attribute' as '{name}' is not supported here (the BSDF is built from its mean)"),
        ));
    }
    Ok(())
}
