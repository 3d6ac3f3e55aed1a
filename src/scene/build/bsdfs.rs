//! BSDF plugins: `diffuse`, `dielectric`, `thindielectric`, `roughdielectric`, `conductor`,
//! `roughconductor`, `plastic`, `roughplastic`, `twosided`, `null`.

use super::{Builder, textures};
use crate::bsdf::*;
use crate::math::Rgb;
use crate::scene::error::{ErrorKind, SceneError, SceneResult};
use crate::scene::nodes::{ObjectClass, ObjectNode, Value};
use crate::scene::props::Props;
use crate::scene::spectrum::{IOR_NAMES, SpectrumUse, named_ior};
use crate::texture::Texture;

pub(super) const SUPPORTED: &str = "diffuse, dielectric, thindielectric, roughdielectric, conductor, roughconductor, plastic, roughplastic, twosided, null";

/// An index of refraction given as a number or a material name.
fn ior(p: &Props, name: &'static str, default: &str) -> SceneResult<f32> {
    let Some(prop) = p.get(name) else {
        return Ok(named_ior(default).expect("default IOR name is known"));
    };
    let v = match &prop.value {
        Value::Float(f) => *f as f32,
        Value::Integer(i) => *i as f32,
        Value::String(s) => named_ior(s).ok_or_else(|| {
            SceneError::at(ErrorKind::InvalidValue, &prop.value_loc, format!("unknown material '{s}' for '{name}'"))
                .with_hint(format!("known: {IOR_NAMES}"))
        })?,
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
    Ok(v)
}

/// The relative index `int_ior / ext_ior` (or Mitsuba's `eta`).
fn relative_eta(p: &Props, int_default: &str) -> SceneResult<f32> {
    if let Some((eta, loc)) = p.float_opt("eta")? {
        if !(eta > 0.0) {
            return Err(SceneError::at(ErrorKind::InvalidValue, loc, format!("'eta' must be positive, but is {eta}")));
        }
        return Ok(eta);
    }
    let int = ior(p, "int_ior", int_default)?;
    let ext = ior(p, "ext_ior", "air")?;
    Ok(int / ext)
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

pub(super) fn build_bsdf<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<Bsdf> {
    let p = Props::new(o);
    let children = b.children(o)?;
    let refl = SpectrumUse::Reflectance;
    let bsdf = match o.plugin.as_str() {
        "diffuse" => {
            let reflectance = textures::texture_param(b, &p, &children, "reflectance", Rgb::splat(0.5), refl)?;
            Bsdf::Diffuse(Diffuse { reflectance })
        }
        "dielectric" | "thindielectric" | "roughdielectric" => {
            let eta = relative_eta(&p, "bk7")?;
            let specular_reflectance =
                textures::texture_param(b, &p, &children, "specular_reflectance", Rgb::WHITE, refl)?;
            let specular_transmittance =
                textures::texture_param(b, &p, &children, "specular_transmittance", Rgb::WHITE, refl)?;
            match o.plugin.as_str() {
                "dielectric" => Bsdf::Dielectric(Dielectric { eta, specular_reflectance, specular_transmittance }),
                "thindielectric" => {
                    Bsdf::ThinDielectric(ThinDielectric { eta, specular_reflectance, specular_transmittance })
                }
                _ => {
                    let distribution = distribution(&p, "beckmann")?;
                    Bsdf::RoughDielectric(RoughDielectric {
                        eta,
                        distribution,
                        specular_reflectance,
                        specular_transmittance,
                    })
                }
            }
        }
        "conductor" | "roughconductor" => {
            let (eta, k) = conductor_ior(b, &p)?;
            let specular_reflectance =
                textures::texture_param(b, &p, &children, "specular_reflectance", Rgb::WHITE, refl)?;
            if o.plugin == "conductor" {
                Bsdf::Conductor(Conductor { eta, k, specular_reflectance })
            } else {
                let distribution = distribution(&p, "beckmann")?;
                Bsdf::RoughConductor(RoughConductor { eta, k, distribution, specular_reflectance })
            }
        }
        "plastic" | "roughplastic" => {
            let eta = relative_eta(&p, "polypropylene")?;
            let diffuse = textures::texture_param(b, &p, &children, "diffuse_reflectance", Rgb::splat(0.5), refl)?;
            let specular = textures::texture_param(b, &p, &children, "specular_reflectance", Rgb::WHITE, refl)?;
            let nonlinear = p.bool("nonlinear", false)?;
            if o.plugin == "plastic" {
                Bsdf::Plastic(Plastic::new(eta, diffuse, specular, nonlinear))
            } else {
                let distribution = distribution(&p, "beckmann")?;
                Bsdf::RoughPlastic(RoughPlastic::new(eta, distribution, diffuse, specular, nonlinear))
            }
        }
        "twosided" => {
            let nested = children.take_class(ObjectClass::Bsdf);
            let (front, back) = match nested.as_slice() {
                [f] => {
                    let f = b.bsdf_value(f.node)?;
                    (f.clone(), f)
                }
                [f, k] => (b.bsdf_value(f.node)?, b.bsdf_value(k.node)?),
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
        other => {
            let hint = match other {
                "roughdiffuse" => Some("approximate it with 'diffuse'"),
                "mask" | "bumpmap" | "normalmap" | "blendbsdf" | "principled" | "principledthin" | "hair"
                | "measured" | "pplastic" | "polarizer" | "retarder" | "circular" => {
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
