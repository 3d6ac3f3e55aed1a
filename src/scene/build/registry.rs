//! The plugin registry: the names the loader supports per object class, and the one
//! normalisation applied to them before building (plugin names that differ only in case).

use super::{Builder, bsdfs, emitters, media, sensor, shapes, textures};
use crate::scene::nodes::{ChildNode, ObjectClass};

/// The plugins the loader supports for objects of `class`, comma-separated.
pub(super) fn supported_for(class: ObjectClass) -> &'static str {
    match class {
        ObjectClass::Shape => shapes::SUPPORTED,
        ObjectClass::Bsdf => bsdfs::SUPPORTED,
        ObjectClass::Emitter => emitters::SUPPORTED,
        ObjectClass::Sensor => sensor::SUPPORTED_SENSORS,
        ObjectClass::Film => sensor::SUPPORTED_FILMS,
        ObjectClass::RFilter => sensor::SUPPORTED_FILTERS,
        ObjectClass::Sampler => sensor::SUPPORTED_SAMPLERS,
        ObjectClass::Texture => textures::SUPPORTED,
        ObjectClass::Integrator => crate::integrator::SUPPORTED,
        ObjectClass::Medium => media::SUPPORTED_MEDIA,
        ObjectClass::Phase => media::SUPPORTED_PHASES,
        ObjectClass::Volume => media::SUPPORTED_VOLUMES,
    }
}

impl Builder<'_> {
    /// Reads a plugin name that differs from a supported one only in case (`Rectangle`) as
    /// that one, with a warning: Mitsuba's names are case-sensitive where its plugin files
    /// are looked up on a case-sensitive file system, and scenes written elsewhere carry such
    /// names. Cost: one pass over the objects.
    pub(super) fn fold_plugin_case(&mut self, nodes: &mut [ChildNode]) {
        for n in nodes {
            let ChildNode::Object(o) = n else { continue };
            let supported = supported_for(o.class);
            let mut names = supported.split(|c: char| c == ',' || c.is_whitespace()).filter(|x| !x.is_empty());
            if !names.clone().any(|x| x == o.plugin) {
                if let Some(name) = names.find(|x| x.eq_ignore_ascii_case(&o.plugin)) {
                    self.warn(
                        Some(&o.plugin_loc),
                        format!("plugin '{}' read as '{name}' (Mitsuba's plugin names are lower case)", o.plugin),
                    );
                    o.plugin = name.to_string();
                }
            }
            self.fold_plugin_case(&mut o.children);
        }
    }
}

/// Names of the plugins the loader supports, per class, for `caustica info` and the README
/// (integrators: [`crate::integrator::SUPPORTED`]).
pub fn supported_plugins() -> Vec<(&'static str, &'static str)> {
    vec![
        ("shape", shapes::SUPPORTED),
        ("bsdf", bsdfs::SUPPORTED),
        ("emitter", emitters::SUPPORTED),
        ("sensor", sensor::SUPPORTED_SENSORS),
        ("film", sensor::SUPPORTED_FILMS),
        ("rfilter", sensor::SUPPORTED_FILTERS),
        ("sampler", sensor::SUPPORTED_SAMPLERS),
        ("texture", textures::SUPPORTED),
    ]
}
