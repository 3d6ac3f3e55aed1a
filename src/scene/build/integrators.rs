//! Integrator plugins: `path` (also Mitsuba's `direct` and, without media, `volpath`).

use super::Builder;
use crate::integrator::{IntegratorConfig, PathConfig, PhotonMapperConfig, SppmConfig};
use crate::photon::KernelFilter;
use crate::scene::error::{ErrorKind, SceneError, SceneResult};
use crate::scene::nodes::ObjectNode;
use crate::scene::props::Props;

pub(super) const SUPPORTED: &str = "path, direct, volpath (surfaces only), photonmapper, sppm";

/// Builds integrator `plugin` from `p`; `Ok(None)` for an unknown plugin.
pub fn integrator_from_props(plugin: &str, p: &Props) -> SceneResult<Option<IntegratorConfig>> {
    Ok(Some(match plugin {
        "path" | "volpath" | "volpathmis" => {
            let max_depth = p.int_in("max_depth", -1, -1..=i32::MAX as i64)? as i32;
            if max_depth == 0 {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    p.loc(),
                    "max_depth must be -1 (unlimited) or at least 1",
                ));
            }
            let rr_depth = p.int_in("rr_depth", 5, 1..=i32::MAX as i64)? as i32;
            let hide_emitters = p.bool("hide_emitters", false)?;
            IntegratorConfig::Path(PathConfig { max_depth, rr_depth, hide_emitters })
        }
        "direct" => {
            // direct illumination = paths of at most two segments
            let _ = p.int_opt("emitter_samples")?;
            let _ = p.int_opt("bsdf_samples")?;
            let hide_emitters = p.bool("hide_emitters", false)?;
            IntegratorConfig::Path(PathConfig { max_depth: 2, rr_depth: i32::MAX, hide_emitters })
        }
        "photonmapper" => IntegratorConfig::PhotonMapper(photon_mapper(p)?),
        "sppm" => IntegratorConfig::Sppm(sppm(p)?),
        _ => return Ok(None),
    }))
}

/// SPPM's parameters, with Mitsuba 0.6's names read as snake case (`photonCount`,
/// `initialRadius`, `alpha`, `maxPasses`, `maxDepth`, `rrDepth`).
fn sppm(p: &Props) -> SceneResult<SppmConfig> {
    let d = SppmConfig::default();
    let max_depth = p.int_in("max_depth", d.max_depth as i64, -1..=i32::MAX as i64)? as i32;
    if max_depth == 0 {
        return Err(SceneError::at(ErrorKind::InvalidValue, p.loc(), "max_depth must be -1 (unlimited) or at least 1"));
    }
    let _ = p.int_opt("granularity")?;
    Ok(SppmConfig {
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
/// Caustica's own (`filter`, `final_gather`, `gather_samples`, `caustic_samples`,
/// `normal_threshold`).
fn photon_mapper(p: &Props) -> SceneResult<PhotonMapperConfig> {
    let d = PhotonMapperConfig::default();
    let count = |name: &'static str, default: usize| -> SceneResult<usize> {
        Ok(p.int_in(name, default as i64, 0..=100_000_000)? as usize)
    };
    let samples = |name: &'static str, default: u32| -> SceneResult<u32> {
        Ok(p.int_in(name, default as i64, 1..=1_000_000)? as u32)
    };
    let max_depth = p.int_in("max_depth", d.max_depth as i64, -1..=i32::MAX as i64)? as i32;
    if max_depth == 0 {
        return Err(SceneError::at(ErrorKind::InvalidValue, p.loc(), "max_depth must be -1 (unlimited) or at least 1"));
    }
    let filter = match p.choice("filter", "cone", &["none", "cone", "gaussian", "epanechnikov"])? {
        "none" => KernelFilter::None,
        "gaussian" => KernelFilter::Gaussian,
        "epanechnikov" => KernelFilter::Epanechnikov,
        _ => KernelFilter::Cone { k: 1.1 },
    };
    let positive = |v: f32| v > 0.0 && v <= 1.0;
    if let Some((v, loc)) = p.int_opt("volume_photons")? {
        if v > 0 {
            return Err(SceneError::at(
                ErrorKind::Unsupported,
                loc,
                "volume photons need participating media, which are not supported yet",
            ));
        }
    }
    // Mitsuba's work-unit size: it changes scheduling, not the image
    let _ = p.int_opt("granularity")?;
    Ok(PhotonMapperConfig {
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
        lookup_size: p.int_in("lookup_size", d.lookup_size as i64, 1..=10_000)? as usize,
        direct_samples: samples("direct_samples", d.direct_samples)?,
        glossy_samples: samples("glossy_samples", d.glossy_samples)?,
        gather_samples: samples("gather_samples", d.gather_samples)?,
        caustic_samples: samples("caustic_samples", d.caustic_samples)?,
        max_depth,
        rr_depth: p.int_in("rr_depth", d.rr_depth as i64, 1..=i32::MAX as i64)? as i32,
        filter,
        final_gather: p.bool("final_gather", d.final_gather)?,
        normal_threshold: p
            .float_checked("normal_threshold", d.normal_threshold, "between -1 and 1", |v| (-1.0..=1.0).contains(&v))?,
        hide_emitters: p.bool("hide_emitters", d.hide_emitters)?,
        aovs: Vec::new(),
    })
}

/// The scene's integrator, or the `--integrator` override applied to the scene's parameters.
/// Returns the configuration and the scene's integrator parameters the chosen one ignored.
pub(super) fn build_integrator<'n>(
    b: &mut Builder<'n>,
    node: Option<&'n ObjectNode>,
) -> SceneResult<(IntegratorConfig, Vec<String>)> {
    let override_type = b.opts.integrator.clone();
    let Some(node) = node else {
        let plugin = override_type.unwrap_or_else(|| "path".into());
        let empty = ObjectNode::synthetic(crate::scene::nodes::ObjectClass::Integrator, &plugin);
        let p = Props::new(&empty);
        let c = integrator_from_props(&plugin, &p)?.ok_or_else(|| unknown(&plugin, None))?;
        return Ok((c, Vec::new()));
    };
    let p = Props::new(node);
    let plugin = override_type.clone().unwrap_or_else(|| node.plugin.clone());
    let Some(config) = integrator_from_props(&plugin, &p)? else {
        return Err(unknown(&plugin, if override_type.is_some() { None } else { Some(node) }));
    };
    let children = b.children(node)?;
    if override_type.is_some() {
        // the scene's parameters were written for another integrator: keep what applies
        let mut ignored = Vec::new();
        let mut w = Vec::new();
        p.finish(true, &mut w)?;
        for warning in w {
            ignored.push(warning.message);
        }
        return Ok((config, ignored));
    }
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    Ok((config, Vec::new()))
}

fn unknown(plugin: &str, node: Option<&ObjectNode>) -> SceneError {
    let msg = format!("integrator plugin '{plugin}' is not supported");
    let hint = format!("supported: {SUPPORTED}; choose one with --integrator");
    match node {
        Some(n) => SceneError::at(ErrorKind::Unsupported, &n.plugin_loc, msg).with_hint(hint),
        None => SceneError::general(ErrorKind::Unsupported, msg).with_hint(hint),
    }
}
