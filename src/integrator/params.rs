//! Integrator plugins, read from an [`IntegratorDesc`]: the `match` on plugin names is the
//! registry. Every parameter is checked here, with its position in the scene file or on the
//! command line, so a misspelt or out-of-range value is an error wherever it was given.

use super::vcm::mis::Heuristic;
use super::vcm::{StartRadius, VcmConfig, VcmMode};
use super::{
    DirectConfig, DirectIntegrator, Integrator, ParticleTracerConfig, PathConfig, PathTracer, PhotonMapperConfig,
    SppmConfig, VolPathConfig, VolPathTracer,
};
use crate::photon::KernelFilter;
use crate::scene::error::{ErrorKind, SceneError, SceneResult, SceneWarning};
use crate::scene::nodes::ChildNode;
use crate::scene::props::Props;
use crate::scene::{IntegratorDesc, from_command_line};

/// The integrator plugins Caustica renders with.
pub const SUPPORTED: &str = "path, direct, volpath, volpathmis, ptracer, photonmapper, sppm, bdpt, vcm, moment";

/// `max_depth` as Mitsuba takes it: −1 (unlimited) or at least 1.
fn max_depth(p: &Props, default: i32) -> SceneResult<i32> {
    let v = p.int_in("max_depth", default as i64, -1..=i32::MAX as i64)? as i32;
    if v == 0 {
        let loc = p.get("max_depth").map(|n| n.value_loc.clone()).unwrap_or_else(|| p.loc().clone());
        return Err(SceneError::at(ErrorKind::InvalidValue, &loc, "max_depth must be -1 (unlimited) or at least 1"));
    }
    Ok(v)
}

/// Builds integrator `plugin` from `p` (`lenient`: what would be an error about a parameter's
/// use is a warning); `Ok(None)` for an unknown plugin.
fn integrator_from_props(plugin: &str, p: &Props, lenient: bool) -> SceneResult<Option<Integrator>> {
    Ok(Some(match plugin {
        "path" => {
            let max_depth = max_depth(p, -1)?;
            let rr_depth = p.int_in("rr_depth", 5, 1..=i32::MAX as i64)? as i32;
            let hide_emitters = p.bool("hide_emitters", false)?;
            Integrator::Path(PathTracer {
                config: PathConfig { max_depth, rr_depth, hide_emitters, guides: Default::default() },
            })
        }
        "volpath" | "volpathmis" => {
            let max_depth = max_depth(p, -1)?;
            let rr_depth = p.int_in("rr_depth", 5, 1..=i32::MAX as i64)? as i32;
            let hide_emitters = p.bool("hide_emitters", false)?;
            let plugin = if plugin == "volpathmis" { "volpathmis" } else { "volpath" };
            Integrator::VolPath(VolPathTracer {
                config: VolPathConfig { max_depth, rr_depth, hide_emitters, guides: Default::default() },
                plugin,
            })
        }
        "direct" => {
            // Mitsuba 3: `shading_samples` sets both counts, which the specific ones override
            let shading = p.int_in("shading_samples", 1, 0..=1_000_000)?;
            let emitter_samples = p.int_in("emitter_samples", shading, 0..=1_000_000)? as u32;
            let bsdf_samples = p.int_in("bsdf_samples", shading, 0..=1_000_000)? as u32;
            let hide_emitters = p.bool("hide_emitters", false)?;
            Integrator::Direct(DirectIntegrator {
                config: DirectConfig { emitter_samples, bsdf_samples, hide_emitters, guides: Default::default() },
            })
        }
        "ptracer" => Integrator::ParticleTracer(ParticleTracerConfig {
            guides: Default::default(),
            max_depth: max_depth(p, -1)?,
            rr_depth: p.int_in("rr_depth", 5, 1..=i32::MAX as i64)? as i32,
            hide_emitters: p.bool("hide_emitters", false)?,
            samples_per_pass: samples_per_pass(p)?,
        }),
        "photonmapper" => Integrator::PhotonMapper(photon_mapper(p, lenient)?),
        "sppm" => Integrator::Sppm(sppm(p)?),
        "vcm" | "bdpt" => Integrator::Vcm(vcm(plugin, p)?),
        _ => return Ok(None),
    }))
}

/// Builds the integrator `desc` describes. Parameters it does not take are errors (warnings
/// with `lenient`); when the plugin was replaced after loading, those the scene file gave are
/// dropped with a warning (they were written for another integrator), while those given on
/// the command line stay errors.
pub fn build(desc: &IntegratorDesc, lenient: bool) -> SceneResult<(Integrator, Vec<SceneWarning>)> {
    let node = desc.node();
    let p = Props::new(node);
    let plugin = desc.plugin();
    if plugin == "moment" {
        return moment(desc, lenient);
    }
    let integrator = integrator_from_props(plugin, &p, lenient)?.ok_or_else(|| {
        let msg = format!("integrator plugin '{plugin}' is not supported");
        let hint = format!("supported: {SUPPORTED}; choose one with --integrator");
        SceneError::at(ErrorKind::Unsupported, &node.plugin_loc, msg).with_hint(hint)
    })?;
    let mut warnings = Vec::new();
    let replaced = desc.is_replaced();
    p.finish_with(
        |prop| {
            if from_command_line(&prop.loc) {
                None
            } else if replaced {
                Some("ignored: the scene's integrator was replaced")
            } else {
                lenient.then_some("ignored (--lenient)")
            }
        },
        &mut warnings,
    )?;
    if let Some(ChildNode::Object(o)) = node.children.iter().find(|c| matches!(c, ChildNode::Object(_))) {
        let msg = format!("integrator '{plugin}' does not take a nested <{}>", o.class.tag());
        if lenient {
            warnings
                .push(SceneWarning { message: format!("{msg}; ignored (--lenient)"), location: Some(o.loc.clone()) });
        } else {
            return Err(SceneError::at(ErrorKind::Unsupported, &o.loc, msg));
        }
    }
    Ok((integrator, warnings))
}

/// Mitsuba's `moment`: one nested per-sample integrator.
fn moment(desc: &IntegratorDesc, lenient: bool) -> SceneResult<(Integrator, Vec<SceneWarning>)> {
    let node = desc.node();
    let p = Props::new(node);
    let mut warnings = Vec::new();
    p.finish(lenient, &mut warnings)?;
    let nested: Vec<&crate::scene::nodes::ObjectNode> = node
        .children
        .iter()
        .filter_map(|c| match c {
            ChildNode::Object(o) => Some(o),
            _ => None,
        })
        .collect();
    if nested.len() > 1 {
        return Err(SceneError::at(
            ErrorKind::Unsupported,
            &nested[1].loc,
            "moment wraps one integrator here; more than one is not supported",
        ));
    }
    let Some(inner_desc) = desc.nested() else {
        return Err(SceneError::at(ErrorKind::Missing, &node.loc, "moment needs a nested <integrator>"));
    };
    let (inner, w) = build(&inner_desc, lenient)?;
    warnings.extend(w);
    match inner {
        Integrator::Path(_) | Integrator::Direct(_) | Integrator::VolPath(_) => {
            Ok((Integrator::Moment(Box::new(inner)), warnings))
        }
        other => {
            let msg = format!(
                "moment takes the second moment of pixel samples, and '{}' does not estimate pixel samples one at a \
                 time; moment wraps path, direct, volpath or volpathmis",
                other.name()
            );
            let loc = inner_desc.node().plugin_loc.clone();
            if !lenient {
                return Err(SceneError::at(ErrorKind::Unsupported, &loc, msg));
            }
            warnings.push(SceneWarning {
                message: format!("{msg}; rendering it without the moment layers (--lenient)"),
                location: Some(loc),
            });
            Ok((other, warnings))
        }
    }
}

/// `samples_per_pass`: −1 (the default) or a count of at most 2²⁰.
fn samples_per_pass(p: &Props) -> SceneResult<Option<u32>> {
    Ok(match p.int_opt("samples_per_pass")? {
        None => None,
        Some((v, _)) if v < 0 => None,
        Some((v, loc)) if v == 0 || v > 1 << 20 => {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                loc,
                "samples_per_pass must be between 1 and 1048576 (or -1)",
            ));
        }
        Some((v, _)) => Some(v as u32),
    })
}

/// `vcm`'s parameters, and `bdpt`'s (Mitsuba 0.6's `maxDepth`, `rrDepth`, `lightImage`,
/// `sampleDirect`, read as snake case): `bdpt` is `vcm` in mode `bpt` with the power
/// heuristic.
fn vcm(plugin: &str, p: &Props) -> SceneResult<VcmConfig> {
    let bdpt = plugin == "bdpt";
    let d = VcmConfig::default();
    let mode = if bdpt {
        VcmMode::Bpt
    } else {
        VcmMode::from_name(p.choice("mode", "vcm", &VcmMode::ALL.map(VcmMode::name))?).unwrap_or(VcmMode::Vcm)
    };
    if bdpt && !p.bool("sample_direct", true)? {
        let loc = p.get("sample_direct").map(|n| n.value_loc.clone()).unwrap_or_else(|| p.loc().clone());
        return Err(SceneError::at(
            ErrorKind::Unsupported,
            &loc,
            "bdpt always samples emitters and the lens directly (sampleDirect = true); sampleDirect = false is not \
             supported",
        ));
    }
    // a parameter the mode has no use for stays unread, so that it is reported as unused
    let merges = matches!(mode, VcmMode::Vcm | VcmMode::Ppm | VcmMode::Bpm);
    let weighs = !matches!(mode, VcmMode::Ppm | VcmMode::Lt);
    let heuristic = match if weighs {
        p.choice("mis", if bdpt { "power" } else { "balance" }, &["balance", "power"])?
    } else {
        "balance"
    } {
        "power" => Heuristic::Power,
        _ => Heuristic::Balance,
    };
    let positive = |v: f32| v > 0.0 && v.is_finite();
    let given: Vec<&'static str> =
        ["radius", "radius_factor", "radius_pixels"].into_iter().filter(|n| merges && p.has(n)).collect();
    if given.len() > 1 {
        let loc = p.get(given[1]).map(|n| n.loc.clone()).unwrap_or_else(|| p.loc().clone());
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            &loc,
            format!("give one of radius, radius_factor and radius_pixels, not {}", given.join(" and ")),
        ));
    }
    let radius = if !merges {
        d.radius
    } else if p.has("radius") {
        StartRadius::Absolute(p.float_checked("radius", 1.0, "positive (world units)", positive)?)
    } else if p.has("radius_factor") {
        StartRadius::SceneFactor(p.float_checked(
            "radius_factor",
            0.003,
            "positive (times the scene's bounding-sphere radius)",
            positive,
        )?)
    } else {
        StartRadius::Pixels(p.float_checked("radius_pixels", 1.0, "positive (pixel footprints)", positive)?)
    };
    let radius_alpha = if merges {
        p.float_checked("radius_alpha", d.radius_alpha, "in (0, 1]", |v| v > 0.0 && v <= 1.0)?
    } else {
        d.radius_alpha
    };
    let light_image = matches!(mode, VcmMode::Vcm | VcmMode::Bpt) && p.bool("light_image", true)?;
    let correlation_mis = matches!(mode, VcmMode::Vcm | VcmMode::Bpm) && p.bool("correlation_mis", true)?;
    let volume_merging = merges && p.bool("volume_merging", d.volume_merging)?;
    let beam_merging = matches!(mode, VcmMode::Vcm | VcmMode::Bpm) && p.bool("beam_merging", d.beam_merging)?;
    let light_paths_per_pixel = if mode == VcmMode::Pt {
        d.light_paths_per_pixel
    } else {
        p.int_in("light_paths_per_pixel", d.light_paths_per_pixel as i64, 1..=64)? as u32
    };
    Ok(VcmConfig {
        plugin: if bdpt { "bdpt" } else { "vcm" },
        mode,
        max_depth: max_depth(p, d.max_depth)?,
        rr_depth: p.int_in("rr_depth", d.rr_depth as i64, 1..=i32::MAX as i64)? as i32,
        light_image: light_image || mode == VcmMode::Lt,
        heuristic,
        radius,
        radius_alpha,
        correlation_mis,
        volume_merging,
        beam_merging,
        light_paths_per_pixel,
        hide_emitters: p.bool("hide_emitters", false)?,
        samples_per_pass: samples_per_pass(p)?,
        guides: Default::default(),
    })
}

/// SPPM's parameters, with Mitsuba 0.6's names read as snake case (`photonCount`,
/// `initialRadius`, `alpha`, `maxPasses`, `maxDepth`, `rrDepth`).
fn sppm(p: &Props) -> SceneResult<SppmConfig> {
    let d = SppmConfig::default();
    let max_depth = max_depth(p, d.max_depth)?;
    let _ = p.int_opt("granularity")?;
    Ok(SppmConfig {
        guides: Default::default(),
        photons_per_iteration: p.int_in("photon_count", d.photons_per_iteration as i64, 1..=100_000_000)? as usize,
        initial_radius: p.float_checked(
            "initial_radius",
            d.initial_radius,
            "in [0, 1] (relative to the scene's size; 0 picks one)",
            |v| (0.0..=1.0).contains(&v),
        )?,
        alpha: p.float_checked("alpha", d.alpha, "in (0, 1)", |v| v > 0.0 && v < 1.0)?,
        max_depth,
        rr_depth: p.int_in("rr_depth", d.rr_depth as i64, 1..=i32::MAX as i64)? as i32,
        iterations: match p.int_opt("max_passes")? {
            None => None,
            Some((v, _)) if v < 0 => None,
            Some((v, loc)) if v == 0 || v > 1_000_000 => {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    loc,
                    "max_passes must be between 1 and 1000000 (or -1)",
                ));
            }
            Some((v, _)) => Some(v as u32),
        },
        hide_emitters: p.bool("hide_emitters", d.hide_emitters)?,
    })
}

/// The photon mapper's parameters: Mitsuba 0.6's (`globalPhotons`, … read as snake case) and
/// Caustica's own (`progressive` and its per-pass counts, `filter`, `final_gather`,
/// `gather_samples`, `caustic_samples`, `normal_threshold`).
fn photon_mapper(p: &Props, lenient: bool) -> SceneResult<PhotonMapperConfig> {
    let d = PhotonMapperConfig::default();
    let count = |name: &'static str, default: usize| -> SceneResult<usize> {
        Ok(p.int_in(name, default as i64, 0..=100_000_000)? as usize)
    };
    let samples = |name: &'static str, default: u32| -> SceneResult<u32> {
        Ok(p.int_in(name, default as i64, 1..=1_000_000)? as u32)
    };
    let max_depth = max_depth(p, d.max_depth)?;
    let filter = match p.choice("filter", "cone", &["none", "cone", "gaussian", "epanechnikov"])? {
        "none" => KernelFilter::None,
        "gaussian" => KernelFilter::Gaussian,
        "epanechnikov" => KernelFilter::Epanechnikov,
        _ => KernelFilter::Cone { k: 1.1 },
    };
    let positive = |v: f32| v > 0.0 && v <= 1.0;
    // Mitsuba 0.6's volume photon count: volume photons come from every pass's photons here
    if let Some((_, loc)) = p.int_opt("volume_photons")? {
        p.warnings.borrow_mut().push((
            "photonmapper: 'volume_photons' does nothing: the photon mapper renders no participating media (sppm does, from every iteration's photons)".to_string(),
            loc.clone(),
        ));
    }
    // Mitsuba's work-unit size: it changes scheduling, not the image
    let _ = p.int_opt("granularity")?;
    let progressive = photon_mapper_mode(p, lenient)?;
    Ok(PhotonMapperConfig {
        guides: Default::default(),
        progressive,
        photons_per_pass: p.int_in("photons_per_pass", d.photons_per_pass as i64, 0..=100_000_000)? as usize,
        caustic_photons_per_pass: p.int_in(
            "caustic_photons_per_pass",
            d.caustic_photons_per_pass as i64,
            0..=100_000_000,
        )? as usize,
        spp_per_pass: samples("spp_per_pass", d.spp_per_pass)?,
        gather_rays: p.int_in("gather_rays", d.gather_rays as i64, 0..=1_000_000)? as u32,
        shadow_rays: p.int_in("shadow_rays", d.shadow_rays as i64, 0..=1_000_000)? as u32,
        caustic_lookups: p.int_in("caustic_lookups", d.caustic_lookups as i64, 0..=1_000_000)? as u32,
        alpha: p.float_checked("alpha", d.alpha, "in (0, 1)", |v| v > 0.0 && v < 1.0)?,
        global_photons: count("global_photons", d.global_photons)?,
        caustic_photons: count("caustic_photons", d.caustic_photons)?,
        global_radius: p.float_checked(
            "global_lookup_radius",
            d.global_radius,
            "in (0, 1] (relative to the scene's size)",
            positive,
        )?,
        caustic_radius: p.float_checked(
            "caustic_lookup_radius",
            d.caustic_radius,
            "in (0, 1] (relative to the scene's size)",
            positive,
        )?,
        lookup_size: p
            .int_opt("lookup_size")?
            .map(|_| p.int_in("lookup_size", 100, 1..=10_000))
            .transpose()?
            .map(|v| v as usize),
        direct_samples: samples("direct_samples", d.direct_samples)?,
        glossy_samples: samples("glossy_samples", d.glossy_samples)?,
        gather_samples: samples("gather_samples", d.gather_samples)?,
        caustic_samples: samples("caustic_samples", d.caustic_samples)?,
        max_depth,
        rr_depth: p.int_in("rr_depth", d.rr_depth as i64, 1..=i32::MAX as i64)? as i32,
        filter,
        final_gather: p.bool("final_gather", d.final_gather)?,
        low_discrepancy: p.bool("low_discrepancy", d.low_discrepancy)?,
        normal_threshold: p
            .float_checked("normal_threshold", d.normal_threshold, "between -1 and 1", |v| (-1.0..=1.0).contains(&v))?,
        hide_emitters: p.bool("hide_emitters", d.hide_emitters)?,
        aovs: Vec::new(),
    })
}

/// Parameters of the photon mapper's one-shot mode (Jensen's maps, Mitsuba 0.6's
/// `photonmapper`), read as snake case.
const ONE_SHOT: [&str; 8] = [
    "global_photons",
    "caustic_photons",
    "global_lookup_radius",
    "caustic_lookup_radius",
    "direct_samples",
    "glossy_samples",
    "gather_samples",
    "caustic_samples",
];

/// Parameters of the photon mapper's progressive mode.
const PROGRESSIVE: [&str; 7] = [
    "photons_per_pass",
    "caustic_photons_per_pass",
    "spp_per_pass",
    "gather_rays",
    "shadow_rays",
    "caustic_lookups",
    "alpha",
];

/// The photon mapper's mode: `progressive` where it is given; otherwise one-shot when the
/// parameters given are the one-shot mode's (a Mitsuba 0.6 scene that sets `globalPhotons`
/// means Jensen's maps), else progressive. A parameter of the other mode does nothing, so it is
/// an error (a warning under `lenient`, or when it comes from the scene file and `progressive`
/// from the command line, which overrides the file), and so is a mix of both modes' parameters
/// without `progressive`.
fn photon_mapper_mode(p: &Props, lenient: bool) -> SceneResult<bool> {
    let given = |names: &[&str]| -> Vec<&crate::scene::nodes::PropertyNode> {
        names.iter().filter_map(|n| p.obj.props.iter().find(|q| q.name == *n)).collect()
    };
    let (one_shot, progressive_only) = (given(&ONE_SHOT), given(&PROGRESSIVE));
    let explicit = p.get("progressive");
    let progressive = match explicit {
        Some(_) => p.bool("progressive", true)?,
        None => match (one_shot.first(), progressive_only.first()) {
            (Some(a), Some(b)) => {
                let msg = format!(
                    "photonmapper: '{}' belongs to the one-shot mode and '{}' to the progressive mode; set progressive \
                     to say which is meant",
                    a.name, b.name
                );
                return Err(SceneError::at(ErrorKind::InvalidValue, &a.loc, msg));
            }
            (Some(_), None) => false,
            _ => true,
        },
    };
    let (foreign, mode, instead) = if progressive {
        (
            one_shot,
            "the one-shot mode (progressive = false)",
            "progressive passes use photons_per_pass, caustic_photons_per_pass, gather_rays, shadow_rays and caustic_lookups",
        )
    } else {
        (
            progressive_only,
            "the progressive mode",
            "one-shot maps use global_photons, caustic_photons, direct_samples, gather_samples and caustic_samples",
        )
    };
    let overridden = explicit.is_some_and(|e| from_command_line(&e.loc));
    for n in foreign {
        let msg = format!("photonmapper: '{}' is a parameter of {mode} and does nothing here; {instead}", n.name);
        if lenient || (overridden && !from_command_line(&n.loc)) {
            p.warnings.borrow_mut().push((msg, n.loc.clone()));
        } else {
            return Err(SceneError::at(ErrorKind::InvalidValue, &n.loc, msg));
        }
    }
    Ok(progressive)
}
