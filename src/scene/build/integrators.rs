//! Integrator plugins: `path` (also Mitsuba's `direct` and, without media, `volpath`).

use super::Builder;
use crate::integrator::{IntegratorConfig, PathConfig};
use crate::scene::error::{ErrorKind, SceneError, SceneResult};
use crate::scene::nodes::ObjectNode;
use crate::scene::props::Props;

pub(super) const SUPPORTED: &str = "path, direct, volpath (surfaces only)";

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
        _ => return Ok(None),
    }))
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
