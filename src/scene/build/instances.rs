//! Shape plugins `shapegroup` and `instance` (Mitsuba 3's geometry instancing). A group's shapes
//! are built once, into the scene's shape list, and rendered only through instances; what
//! Mitsuba 3 refuses in a group (emitters, nested groups, nested instances) is refused here with
//! the position of the offending object.

use super::{Builder, shapes};
use crate::accel::{Instance, is_affine};
use crate::math::Aabb;
use crate::scene::error::{ErrorKind, SceneError, SceneResult};
use crate::scene::nodes::{ObjectClass, ObjectNode};
use crate::scene::props::Props;

/// A `shapegroup` met among the scene's objects: built now (so its errors are reported even if
/// nothing instances it), or found built already by an instance that referred to it earlier.
pub(super) fn declare_group<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<()> {
    if o.id.is_none() {
        b.warn(Some(&o.loc), "a shapegroup without an id cannot be instanced: it renders nothing");
    }
    group_index(b, o).map(|_| ())
}

/// The index of a group, building it on first use (shared by id). Cost: building its shapes,
/// once.
fn group_index<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<u32> {
    if let Some(g) = o.id.as_ref().and_then(|id| b.group_index.get(id)) {
        return Ok(*g);
    }
    let members = b.with_building(o, |b| build_members(b, o))?;
    let g = b.groups.len() as u32;
    b.groups.push(members);
    if let Some(id) = &o.id {
        b.group_index.insert(id.clone(), g);
    }
    Ok(g)
}

/// Builds the shapes of a group into the scene's list and returns their indices.
fn build_members<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<Vec<u32>> {
    let p = Props::new(o);
    let children = b.children(o)?;
    let mut members = Vec::new();
    for c in children.take_class(ObjectClass::Shape) {
        let refused = match c.node.plugin.as_str() {
            "shapegroup" => Some("a shapegroup cannot hold another shapegroup: Mitsuba 3 does not nest them"),
            "instance" => Some("a shapegroup cannot hold an instance: Mitsuba 3 does not permit nested instancing"),
            _ => None,
        };
        if let Some(msg) = refused {
            return Err(SceneError::at(ErrorKind::Unsupported, c.loc, msg)
                .with_hint("instance the inner group's shapes directly, with composed transforms"));
        }
        let emitter = b.children(c.node)?.take_class(ObjectClass::Emitter).first().map(|e| e.loc.clone());
        if let Some(loc) = emitter {
            return Err(SceneError::at(
                ErrorKind::Unsupported,
                &loc,
                "a shape in a shapegroup cannot carry an emitter: Mitsuba 3 does not instance emitters",
            )
            .with_hint("write the emitting shape out once per instance, with the instance's transform"));
        }
        let before = b.shapes.len() as u32;
        shapes::build_shape(b, c.node)?;
        members.extend(before..b.shapes.len() as u32);
    }
    // anything else nested (a BSDF, an emitter, ...) is refused here with its position
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    Ok(members)
}

/// An `instance`: exactly one referenced (or nested) shapegroup and an affine `to_world`, or a
/// keyframed `animation` of affine keys (Mitsuba's name for a moving instance).
pub(super) fn build_instance<'n>(b: &mut Builder<'n>, o: &'n ObjectNode) -> SceneResult<()> {
    let p = Props::new(o);
    let (to_world, motion) = match (p.motion_opt("to_world")?, p.motion_opt("animation")?) {
        (Some(_), Some(_)) => {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                &o.loc,
                "an instance takes either a to_world or an animation, not both",
            ));
        }
        (Some(x), None) | (None, Some(x)) => x,
        (None, None) => (crate::math::Transform::IDENTITY, None),
    };
    if !is_affine(&to_world.m) {
        return Err(SceneError::at(
            ErrorKind::InvalidValue,
            &o.loc,
            "an instance's to_world must be affine (its last row 0 0 0 1): a projective map does not take rays to rays",
        ));
    }
    let children = b.children(o)?;
    let mut group = None;
    for c in children.take_class(ObjectClass::Shape) {
        if c.node.plugin != "shapegroup" {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                c.loc,
                format!("an instance can only refer to a shapegroup, not to a '{}' shape", c.node.plugin),
            )
            .with_hint("put the shape in a <shape type=\"shapegroup\" id=\"...\"> and <ref> that"));
        }
        if group.is_some() {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                c.loc,
                "an instance refers to exactly one shapegroup; this is a second one",
            ));
        }
        group = Some(c);
    }
    let Some(c) = group else {
        return Err(SceneError::at(ErrorKind::Missing, &o.loc, "an instance needs a shapegroup to place")
            .with_hint("nest <ref id=\"...\"/> naming a <shape type=\"shapegroup\"> in it"));
    };
    let g = group_index(b, c.node)?;
    b.finish_children(&children)?;
    b.finish_props(&p)?;
    let instance = Instance { to_world, motion: motion.map(std::sync::Arc::new), group: g };
    let local = b.groups[g as usize].iter().fold(Aabb::EMPTY, |a, &s| a.union(&b.shapes[s as usize].bounds()));
    check_extent(&instance.bounds(&local), o)?;
    b.instances.push(instance);
    Ok(())
}

/// Refuses an instance that its transform puts at non-finite or absurdly large coordinates (as
/// [`shapes::check_extent`] does for a shape).
fn check_extent(bounds: &Aabb, o: &ObjectNode) -> SceneResult<()> {
    let limit = shapes::MAX_COORDINATE;
    let ok = |v: crate::math::Vec3| v.is_finite() && v.abs().max_element() <= limit;
    if bounds.is_empty() || (ok(bounds.min) && ok(bounds.max)) {
        return Ok(());
    }
    Err(SceneError::at(
        ErrorKind::InvalidValue,
        &o.loc,
        format!(
            "the instance reaches coordinates from {:?} to {:?}: non-finite or beyond ±{limit:e}",
            bounds.min, bounds.max
        ),
    )
    .with_hint("check the instance's to_world"))
}
