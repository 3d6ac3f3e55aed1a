//! Medium, phase-function and volume plugins: `homogeneous`, `heterogeneous`; `isotropic`,
//! `hg`; `constvolume`, `gridvolume`. Mitsuba 3's parameter names, and Mitsuba 0.5/0.6's
//! (`sigmaA`/`sigmaS`, or `sigmaT` with `albedo`, `material` presets, `density`, `method`; read,
//! like all 0.x names, in snake case),
//! which most published media scenes carry.

use std::sync::Arc;

use super::textures::scene_spectrum;
use super::{Builder, Child};
use crate::math::{Rgb, Transform};
use crate::medium::spectral::VoxelSpectrum;
use crate::medium::{GridVolume, Medium, MediumSpectra, PhaseFunction, SpectralVolume, Volume, VolumeGrid};
use crate::scene::error::{ErrorKind, SceneError, SceneResult};
use crate::scene::nodes::{ObjectClass, ObjectNode};
use crate::scene::props::Props;
use crate::scene::spectrum::SpectrumUse;
use crate::spectral::colour::{self, SpectrumKind};
use crate::spectral::spectrum::Spectrum;

pub(super) const SUPPORTED_MEDIA: &str = "homogeneous, heterogeneous";
pub(super) const SUPPORTED_PHASES: &str = "isotropic, hg";
pub(super) const SUPPORTED_VOLUMES: &str = "constvolume, gridvolume";

/// Largest grid accepted, in values.
const MAX_VOXEL_VALUES: u64 = 1 << 30;

/// Jensen et al. 2001's measured media (reduced scattering and absorption, per mm), which
/// Mitsuba 0.6's `material` names: `(name, σs′, σa)`.
const MEASURED: [(&str, [f32; 3], [f32; 3]); 12] = [
    ("apple", [2.29, 2.39, 1.97], [0.0030, 0.0034, 0.046]),
    ("chicken1", [0.15, 0.21, 0.38], [0.015, 0.077, 0.19]),
    ("chicken2", [0.19, 0.25, 0.32], [0.018, 0.088, 0.20]),
    ("cream", [7.38, 5.47, 3.15], [0.0002, 0.0028, 0.0163]),
    ("ketchup", [0.18, 0.07, 0.03], [0.061, 0.97, 1.45]),
    ("marble", [2.19, 2.62, 3.00], [0.0021, 0.0041, 0.0071]),
    ("potato", [0.68, 0.70, 0.55], [0.0024, 0.0090, 0.12]),
    ("skimmilk", [0.70, 1.22, 1.90], [0.0014, 0.0025, 0.0142]),
    ("skin1", [0.74, 0.88, 1.01], [0.032, 0.17, 0.48]),
    ("skin2", [1.09, 1.59, 1.79], [0.013, 0.070, 0.145]),
    ("spectralon", [11.6, 20.4, 14.9], [0.0, 0.0, 0.0]),
    ("wholemilk", [2.55, 3.21, 3.77], [0.0011, 0.0024, 0.014]),
];

/// Builds a `<medium>`.
pub(super) fn build_medium<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<Medium> {
    let p = Props::new(o);
    let children = b.children(o)?;
    let legacy = b.version.0 < 2;
    let phase = match children.take_class(ObjectClass::Phase).as_slice() {
        [] => PhaseFunction::Isotropic,
        [c] => build_phase(b, c.node)?,
        [_, second, ..] => {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                second.loc,
                "a medium can have only one phase function",
            ));
        }
    };
    let _ = p.bool("sample_emitters", true)?;
    // Mitsuba 0.6: integration method and step size of its heterogeneous medium (delta tracking
    // here whatever the choice)
    let _ = p.choice("method", "woodcock", &["woodcock", "simpson"])?;
    let _ = p.float_opt("step_size")?;
    let scale = p.float_checked("scale", 1.0, "non-negative", |v| v >= 0.0)?;
    let density_multiplier = p.float_checked("density_multiplier", 1.0, "non-negative", |v| v >= 0.0)?;
    let scale = scale * density_multiplier;
    let unb = SpectrumUse::Unbounded;
    let medium = match o.plugin.as_str() {
        "homogeneous" => {
            let spectral = b.opts.spectral;
            let (sigma_t, albedo, spectra) = if let Some((name, loc)) = p.string_opt("material")? {
                let key: String = name.chars().filter(|c| !c.is_whitespace()).collect::<String>().to_lowercase();
                let Some((_, ss, sa)) = MEASURED.iter().find(|(n, _, _)| *n == key) else {
                    let names: Vec<&str> = MEASURED.iter().map(|(n, _, _)| *n).collect();
                    return Err(SceneError::at(
                        ErrorKind::Unsupported,
                        loc,
                        format!("medium material preset '{name}' is not known"),
                    )
                    .with_hint(format!("known presets (Jensen et al. 2001, per mm): {}", names.join(", "))));
                };
                let (sa, ss) = (Rgb::from_array(*sa), Rgb::from_array(*ss));
                let spectra =
                    spectral.then(|| absorption_scattering_spectra(fit_coefficient(sa), fit_coefficient(ss), scale));
                let (t, a) = from_absorption_scattering(sa, ss);
                (t, a, spectra)
            } else if p.has("sigma_a") || p.has("sigma_s") {
                let sa = p.color("sigma_a", Rgb::splat(0.0), unb)?;
                let ss = p.color("sigma_s", Rgb::splat(0.0), unb)?;
                let own = |name, c| scene_spectrum(&p, name, false).unwrap_or_else(|| fit_coefficient(c));
                let spectra =
                    spectral.then(|| absorption_scattering_spectra(own("sigma_a", sa), own("sigma_s", ss), scale));
                let (t, a) = from_absorption_scattering(sa, ss);
                (t, a, spectra)
            } else {
                let t = constant_volume(b, &p, &children, &["sigma_t"], Rgb::WHITE)?;
                let a = constant_volume(b, &p, &children, &["albedo"], Rgb::splat(0.75))?;
                let spectra = spectral.then(|| MediumSpectra {
                    sigma_t: SpectralVolume::Uniform(t.spectrum(coefficient_kind(t.colour)).scaled(scale)),
                    albedo: SpectralVolume::Uniform(a.spectrum(SpectrumKind::Reflectance)),
                });
                (t.colour, a.colour, spectra)
            };
            check_albedo(&p, albedo)?;
            Medium::homogeneous(sigma_t * scale, albedo, phase).with_spectra(spectra)
        }
        "heterogeneous" => {
            let sigma_t = if legacy || p.has("density") || children.peek_slot("density").is_some() {
                volume_param(b, &p, &children, &["density"], Rgb::WHITE)?
            } else {
                volume_param(b, &p, &children, &["sigma_t"], Rgb::WHITE)?
            };
            let albedo = volume_param(b, &p, &children, &["albedo"], Rgb::splat(0.75))?;
            if let Volume::Constant(a) = &albedo.volume {
                check_albedo(&p, *a)?;
            }
            let _ = p.bool("has_spectral_extinction", true)?;
            if let Some(c) = children.take_slot("orientation") {
                return Err(SceneError::at(
                    ErrorKind::Unsupported,
                    c.loc,
                    "anisotropic media (an 'orientation' volume) are not supported",
                ));
            }
            let spectra = b.opts.spectral.then(|| MediumSpectra {
                sigma_t: sigma_t.spectral(SpectrumKind::Unbounded, true),
                albedo: albedo.spectral(SpectrumKind::Reflectance, false),
            });
            Medium::heterogeneous(sigma_t.volume, albedo.volume, scale, phase, sigma_t.extent).with_spectra(spectra)
        }
        _ => {
            // with --lenient, a vacuum stands in (the shapes that bound it become boundaries)
            b.unsupported(o, SUPPORTED_MEDIA, None)?;
            return Ok(Medium::homogeneous(Rgb::BLACK, Rgb::BLACK, PhaseFunction::Isotropic));
        }
    };
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    Ok(medium)
}

/// How a constant coefficient's colour `c` becomes a spectrum: as a reflectance where its
/// components lie in [0, 1], as Mitsuba 3's spectral variants read such a colour (they accept
/// no other: `scale` makes it larger), and in the unbounded form beyond.
fn coefficient_kind(c: Rgb) -> SpectrumKind {
    if c.max_channel() <= 1.0 { SpectrumKind::Reflectance } else { SpectrumKind::Unbounded }
}

/// The fitted spectrum of a constant coefficient `c` ([`coefficient_kind`]).
fn fit_coefficient(c: Rgb) -> Spectrum {
    Spectrum::Fitted(colour::fitted(c, coefficient_kind(c)))
}

/// A homogeneous medium's spectra from its absorption and scattering spectra: `σ_t = scale ·
/// (σ_a + σ_s)` and `albedo = σ_s / (σ_a + σ_s)` per wavelength (tabulated per nanometre).
fn absorption_scattering_spectra(sa: Spectrum, ss: Spectrum, scale: f32) -> MediumSpectra {
    let at = |nm: f64| (sa.eval(nm as f32).max(0.0), ss.eval(nm as f32).max(0.0));
    MediumSpectra {
        sigma_t: SpectralVolume::Uniform(Spectrum::tabulated(|nm| {
            let (a, s) = at(nm);
            (a + s) * scale
        })),
        albedo: SpectralVolume::Uniform(Spectrum::tabulated(|nm| {
            let (a, s) = at(nm);
            ratio(s, a + s)
        })),
    }
}

/// `(σ_t, albedo)` from absorption and scattering coefficients.
fn from_absorption_scattering(sa: Rgb, ss: Rgb) -> (Rgb, Rgb) {
    let t = sa + ss;
    let albedo = Rgb::new(ratio(ss.r, t.r), ratio(ss.g, t.g), ratio(ss.b, t.b));
    (t, albedo)
}

#[inline]
fn ratio(a: f32, b: f32) -> f32 {
    if b > 0.0 { (a / b).clamp(0.0, 1.0) } else { 0.0 }
}

fn check_albedo(p: &Props, albedo: Rgb) -> SceneResult<()> {
    if albedo.max_channel() > 1.0 {
        let loc = p.get("albedo").map(|n| n.value_loc.clone()).unwrap_or_else(|| p.loc().clone());
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            &loc,
            format!("a medium's albedo must lie in [0, 1], but is ({}, {}, {})", albedo.r, albedo.g, albedo.b),
        ));
    }
    Ok(())
}

/// A constant colour and, where the scene writes one, its `<spectrum>`.
struct ConstantColour {
    colour: Rgb,
    spectrum: Option<Spectrum>,
}

impl ConstantColour {
    /// The spectrum for spectral transport: the scene's own, or the colour's fit as `kind`.
    fn spectrum(&self, kind: SpectrumKind) -> Spectrum {
        self.spectrum.clone().unwrap_or_else(|| Spectrum::Fitted(colour::fitted(self.colour, kind)))
    }
}

/// A volume-valued parameter: the volume, its box (world → unit cube; `None` where it has
/// none), and a constant's `<spectrum>` where the scene writes one.
struct VolumeParam {
    volume: Volume,
    extent: Option<Transform>,
    spectrum: Option<Spectrum>,
}

impl VolumeParam {
    /// How the volume becomes values at wavelengths: a constant's colour converted as `kind`
    /// unless it is a `coefficient` ([`coefficient_kind`]); a three-channel grid voxel by voxel,
    /// a coefficient's in the unbounded form as Mitsuba 3.9's `gridvolume` converts every colour
    /// grid, an albedo's as `kind` (a reflectance: Mitsuba's unbounded form would give albedos
    /// above 1, light out of nothing); a one-channel grid grey.
    fn spectral(&self, kind: SpectrumKind, coefficient: bool) -> SpectralVolume {
        match &self.volume {
            Volume::Constant(c) => {
                let kind = if coefficient { coefficient_kind(*c) } else { kind };
                SpectralVolume::Uniform(ConstantColour { colour: *c, spectrum: self.spectrum.clone() }.spectrum(kind))
            }
            Volume::Grid(g) if g.grid.channels == 1 => SpectralVolume::Grey,
            Volume::Grid(g) => {
                SpectralVolume::per_voxel(&g.grid, if coefficient { SpectrumKind::Unbounded } else { kind })
            }
        }
    }
}

/// A constant colour for one of `names`: a property, or a nested (or referenced)
/// `constvolume`.
fn constant_volume<'n>(
    b: &mut Builder<'n>,
    p: &Props,
    children: &super::Children<'n>,
    names: &[&'static str],
    default: Rgb,
) -> SceneResult<ConstantColour> {
    let v = volume_param(b, p, children, names, default)?;
    match v.volume {
        Volume::Constant(c) => Ok(ConstantColour { colour: c, spectrum: v.spectrum }),
        Volume::Grid(_) => {
            let c = names.iter().find_map(|n| children.peek_slot(n));
            let loc = c.map(|c| c.loc.clone()).unwrap_or_else(|| p.loc().clone());
            Err(SceneError::at(
                ErrorKind::InvalidValue,
                &loc,
                format!(
                    "a homogeneous medium's '{}' must be a constant; use a heterogeneous medium for grids",
                    names[0]
                ),
            ))
        }
    }
}

/// A volume-valued parameter under one of `names`: a colour property, or a nested or
/// referenced `<volume>`. A colour is a `constvolume` with the default placement, as in
/// Mitsuba 3.
fn volume_param<'n>(
    b: &mut Builder<'n>,
    p: &Props,
    children: &super::Children<'n>,
    names: &[&'static str],
    default: Rgb,
) -> SceneResult<VolumeParam> {
    let default_box = constvolume_box(b, Transform::IDENTITY);
    for &name in names {
        if p.has(name) {
            return Ok(VolumeParam {
                volume: Volume::Constant(p.color(name, default, SpectrumUse::Unbounded)?),
                extent: default_box,
                spectrum: scene_spectrum(p, name, false),
            });
        }
        if let Some(c) = children.take_slot(name) {
            if c.node.class != ObjectClass::Volume {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    c.loc,
                    format!("'{name}' must be a colour or a <volume>, not a <{}>", c.node.class.tag()),
                ));
            }
            return build_volume(b, c);
        }
    }
    Ok(VolumeParam { volume: Volume::Constant(default), extent: default_box, spectrum: None })
}

/// The box of a constant volume placed by `to_world` (world → unit cube): Mitsuba 3 bounds
/// every volume by its placed unit cube; Mitsuba 0.6's constant volumes fill all space.
fn constvolume_box(b: &Builder, to_world: Transform) -> Option<Transform> {
    if b.version.0 < 2 { None } else { Some(to_world.inverse()) }
}

/// Builds a `<volume>` (`constvolume`, `gridvolume`), its box and a constant's spectrum (see
/// [`VolumeParam`]).
fn build_volume<'n>(b: &mut Builder<'n>, c: Child<'n>) -> SceneResult<VolumeParam> {
    let o = c.node;
    let p = Props::new(o);
    let legacy = b.version.0 < 2;
    let v = match o.plugin.as_str() {
        "constvolume" => {
            let v = p.color("value", Rgb::WHITE, SpectrumUse::Unbounded)?;
            let to_world = p.transform("to_world")?;
            if !(to_world.det3().abs() > 1e-30) {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    &o.loc,
                    "the volume's placement collapses it (a singular to_world)",
                ));
            }
            let spectrum = scene_spectrum(&p, "value", false);
            VolumeParam { volume: Volume::Constant(v), extent: constvolume_box(b, to_world), spectrum }
        }
        "gridvolume" => {
            let (name, loc) = p
                .string_opt("filename")?
                .ok_or_else(|| SceneError::at(ErrorKind::Missing, &o.loc, "a gridvolume needs a 'filename'"))?;
            let path = b.resolve(o, name, loc)?;
            let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            if size > 48 + 4 * MAX_VOXEL_VALUES {
                return Err(SceneError::at(
                    ErrorKind::Scene,
                    loc,
                    format!("volume '{name}' is too large ({size} bytes)"),
                ));
            }
            let bytes = std::fs::read(&path)
                .map_err(|e| SceneError::at(ErrorKind::Io, loc, format!("cannot read '{}': {e}", path.display())))?;
            let grid = VolumeGrid::parse(&bytes)
                .map_err(|m| SceneError::at(ErrorKind::InvalidValue, loc, format!("'{}': {m}", path.display())))?;
            let to_world = p.transform("to_world")?;
            // Mitsuba 0.6 always placed a grid by the box in its file
            let use_grid_bbox = p.bool("use_grid_bbox", legacy)?;
            let _ = p.choice("filter_type", "trilinear", &["trilinear"])?;
            let _ = p.choice("wrap_mode", "clamp", &["clamp"])?;
            // `raw` keeps a grid's colours from becoming spectra: RGB transport has none to make,
            // and spectral transport has no other use for a colour grid (Mitsuba 3 refuses to
            // look one up then)
            if p.bool("raw", false)? && b.opts.spectral && grid.channels == 3 {
                let loc = p.get("raw").map_or(&o.loc, |r| &r.loc);
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    loc,
                    "a three-channel grid with 'raw' true has no spectrum for spectral transport",
                )
                .with_hint("remove 'raw' (its colours then become spectra voxel by voxel)"));
            }
            let _ = p.bool("accel", true)?;
            let _ = p.bool("send_data", false)?;
            let gv = GridVolume::new(Arc::new(grid), &to_world, use_grid_bbox).ok_or_else(|| {
                SceneError::at(
                    ErrorKind::InvalidValue,
                    &o.loc,
                    "the grid's placement collapses it (a zero-size box or a singular to_world)",
                )
            })?;
            b.mesh_bytes += gv.grid.memory() as u64;
            if b.opts.spectral && gv.grid.channels == 3 {
                // its voxels' spectra (SpectralVolume::per_voxel)
                b.mesh_bytes += (gv.grid.voxel_count() * std::mem::size_of::<VoxelSpectrum>()) as u64;
            }
            let extent = Some(gv.to_local);
            VolumeParam { volume: Volume::Grid(gv), extent, spectrum: None }
        }
        _ => {
            return Err(SceneError::at(
                ErrorKind::Unsupported,
                &o.plugin_loc,
                format!("volume plugin '{}' is not supported", o.plugin),
            )
            .with_hint(format!("supported volume plugins: {SUPPORTED_VOLUMES}")));
        }
    };
    let children = b.children(o)?;
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    Ok(v)
}

/// Builds a `<phase>`.
fn build_phase<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<PhaseFunction> {
    let p = Props::new(o);
    let ph = match o.plugin.as_str() {
        "isotropic" => PhaseFunction::Isotropic,
        "hg" => {
            PhaseFunction::HenyeyGreenstein { g: p.float_checked("g", 0.8, "in (−1, 1)", |g| g > -1.0 && g < 1.0)? }
        }
        _ => {
            return Err(SceneError::at(
                ErrorKind::Unsupported,
                &o.plugin_loc,
                format!("phase plugin '{}' is not supported", o.plugin),
            )
            .with_hint(format!("supported phase plugins: {SUPPORTED_PHASES}")));
        }
    };
    let children = b.children(o)?;
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    Ok(ph)
}
