//! The integrator as the scene file describes it: a plugin name with its parameters, not yet
//! interpreted. Loading gives one beside the scene and the sensor; the command line and the
//! library API change it (another plugin, parameters set by name), and
//! [`crate::integrator::Integrator::from_desc`] turns it into an integrator, checking every
//! parameter with the same messages whether it came from the file or the command line.

use std::sync::Arc;

use super::error::{ErrorKind, SceneError, SceneResult, SourceFile, SourceLocation};
use super::nodes::{ChildNode, ObjectClass, ObjectNode, PropertyNode, Value};

/// An integrator's plugin name and parameters, with their source positions.
#[derive(Clone, Debug)]
pub struct IntegratorDesc {
    node: ObjectNode,
    /// The plugin was replaced after loading: parameters the file gave that the new plugin does
    /// not take are dropped with a note instead of failing.
    replaced: bool,
}

impl IntegratorDesc {
    /// The description of the scene's `<integrator>` element.
    pub fn from_node(node: ObjectNode) -> IntegratorDesc {
        IntegratorDesc { node, replaced: false }
    }

    /// A description of `plugin` with no parameters (a scene without an `<integrator>` gets
    /// `path`, as in Mitsuba).
    pub fn new(plugin: &str) -> IntegratorDesc {
        IntegratorDesc { node: ObjectNode::synthetic(ObjectClass::Integrator, plugin), replaced: false }
    }

    /// The plugin name.
    pub fn plugin(&self) -> &str {
        &self.node.plugin
    }

    /// The element with its properties and nested objects.
    pub fn node(&self) -> &ObjectNode {
        &self.node
    }

    /// True when the plugin was replaced by [`IntegratorDesc::set_plugin`].
    pub fn is_replaced(&self) -> bool {
        self.replaced
    }

    /// Replaces the plugin, keeping the parameters (those the new plugin does not take are
    /// dropped with a note when it is built). A wrapper such as `moment` keeps wrapping: the
    /// nested integrator is replaced instead.
    pub fn set_plugin(&mut self, plugin: &str) {
        if self.node.plugin == plugin {
            return;
        }
        if self.node.plugin == "moment" && plugin != "moment" {
            for c in &mut self.node.children {
                if let ChildNode::Object(o) = c {
                    if o.class == ObjectClass::Integrator {
                        o.plugin = plugin.to_string();
                        self.replaced = true;
                        return;
                    }
                }
            }
        }
        self.node.plugin = plugin.to_string();
        self.replaced = true;
    }

    /// The nested integrator description of a wrapper (`moment`), if any.
    pub fn nested(&self) -> Option<IntegratorDesc> {
        self.node.children.iter().find_map(|c| match c {
            ChildNode::Object(o) if o.class == ObjectClass::Integrator => {
                Some(IntegratorDesc { node: o.clone(), replaced: self.replaced })
            }
            _ => None,
        })
    }

    /// Sets parameter `name` from text as a command line gives it (`--param name=value`): an
    /// integer, a float, `true`/`false`, or else a string. The value's type and range are
    /// checked when the integrator is built, with an error that points at the command line.
    /// Mitsuba 0.6's camel-case names are accepted as in scene files.
    pub fn set_param(&mut self, name: &str, value: &str) -> SceneResult<()> {
        let arg = format!("--param {name}={value}");
        let file = Arc::new(SourceFile { path: "<command line>".into(), text: arg.clone() });
        let loc = SourceLocation::new(&file, 8, 8 + name.len());
        let value_start = 8 + name.len() + 1;
        let value_loc = SourceLocation::new(&file, value_start, arg.len());
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(SceneError::at(ErrorKind::InvalidValue, &loc, format!("'{name}' is not a parameter name")));
        }
        let name = super::nodes::camel_to_snake(name);
        let v = value.trim();
        let value = if let Ok(i) = v.parse::<i64>() {
            Value::Integer(i)
        } else if let Ok(f) = v.parse::<f64>() {
            if !f.is_finite() {
                return Err(SceneError::at(
                    ErrorKind::InvalidValue,
                    &value_loc,
                    format!("'{v}' is not a finite number"),
                ));
            }
            Value::Float(f)
        } else if v == "true" || v == "false" {
            Value::Boolean(v == "true")
        } else {
            Value::String(v.to_string())
        };
        let target = if self.node.plugin == "moment" {
            self.node.children.iter_mut().find_map(|c| match c {
                ChildNode::Object(o) if o.class == ObjectClass::Integrator => Some(o),
                _ => None,
            })
        } else {
            None
        };
        let node = match target {
            Some(t) => t,
            None => &mut self.node,
        };
        node.props.retain(|p| p.name != name);
        node.props.push(PropertyNode { name, value, loc, value_loc });
        Ok(())
    }
}

/// True when `loc` points at the command line rather than into a scene file.
pub fn from_command_line(loc: &SourceLocation) -> bool {
    loc.file.path.as_os_str() == "<command line>"
}
