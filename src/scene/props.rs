//! Typed, checked access to an object's properties. Every property read is recorded, and
//! [`Props::finish`] reports any that were never read: a misspelled or unsupported parameter
//! is an error that names it, as in Mitsuba 3.

use std::cell::{Cell, RefCell};

use super::error::{ErrorKind, SceneError, SceneResult, SourceLocation};
use super::nodes::{ObjectNode, PropertyNode, Value};
use super::spectrum::{SpectrumUse, spectrum_to_rgb};
use crate::math::{Mat4, Motion, MotionError, Rgb, Transform, Vec3};

/// Property reader for one object.
pub struct Props<'a> {
    pub obj: &'a ObjectNode,
    used: Vec<Cell<bool>>,
    asked: RefCell<Vec<&'static str>>,
    /// Warnings produced while reading (clamped colours and the like).
    pub warnings: RefCell<Vec<(String, SourceLocation)>>,
}

fn type_error(p: &PropertyNode, expected: &str) -> SceneError {
    SceneError::at(
        ErrorKind::InvalidValue,
        &p.loc,
        format!("property '{}' must be {expected}, but a <{}> was given", p.name, p.value.type_name()),
    )
}

impl<'a> Props<'a> {
    /// A reader for `obj`'s properties.
    pub fn new(obj: &'a ObjectNode) -> Props<'a> {
        Props {
            obj,
            used: obj.props.iter().map(|_| Cell::new(false)).collect(),
            asked: RefCell::new(Vec::new()),
            warnings: RefCell::new(Vec::new()),
        }
    }

    /// Location of the object (for errors about it as a whole).
    pub fn loc(&self) -> &SourceLocation {
        &self.obj.loc
    }

    /// The property `name`, marked as read.
    pub fn get(&self, name: &'static str) -> Option<&'a PropertyNode> {
        self.asked.borrow_mut().push(name);
        let i = self.obj.props.iter().position(|p| p.name == name)?;
        self.used[i].set(true);
        Some(&self.obj.props[i])
    }

    /// True when the property is present (does not mark it read).
    pub fn has(&self, name: &str) -> bool {
        self.obj.props.iter().any(|p| p.name == name)
    }

    /// A float (integers are accepted).
    pub fn float_opt(&self, name: &'static str) -> SceneResult<Option<(f32, &'a SourceLocation)>> {
        let Some(p) = self.get(name) else {
            return Ok(None);
        };
        let v = match &p.value {
            Value::Float(f) => *f,
            Value::Integer(i) => *i as f64,
            _ => return Err(type_error(p, "a float")),
        };
        let f = v as f32;
        if !f.is_finite() {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                &p.value_loc,
                format!("'{name}' = {v} is out of the range of a 32-bit float"),
            ));
        }
        Ok(Some((f, &p.value_loc)))
    }

    /// A float with a default.
    pub fn float(&self, name: &'static str, default: f32) -> SceneResult<f32> {
        Ok(self.float_opt(name)?.map(|(v, _)| v).unwrap_or(default))
    }

    /// A float that must satisfy `ok`, described by `what` in the error (e.g. "positive").
    pub fn float_checked(
        &self,
        name: &'static str,
        default: f32,
        what: &str,
        ok: impl Fn(f32) -> bool,
    ) -> SceneResult<f32> {
        match self.float_opt(name)? {
            None => Ok(default),
            Some((v, loc)) if ok(v) => {
                let _ = loc;
                Ok(v)
            }
            Some((v, loc)) => {
                Err(SceneError::at(ErrorKind::InvalidValue, loc, format!("'{name}' must be {what}, but is {v}")))
            }
        }
    }

    /// An integer.
    pub fn int_opt(&self, name: &'static str) -> SceneResult<Option<(i64, &'a SourceLocation)>> {
        let Some(p) = self.get(name) else {
            return Ok(None);
        };
        match &p.value {
            Value::Integer(i) => Ok(Some((*i, &p.value_loc))),
            _ => Err(type_error(p, "an integer")),
        }
    }

    /// An integer with a default, within `range`.
    pub fn int_in(&self, name: &'static str, default: i64, range: std::ops::RangeInclusive<i64>) -> SceneResult<i64> {
        match self.int_opt(name)? {
            None => Ok(default),
            Some((v, loc)) => {
                if !range.contains(&v) {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        loc,
                        format!("'{name}' must be between {} and {}, but is {v}", range.start(), range.end()),
                    ));
                }
                Ok(v)
            }
        }
    }

    /// A boolean with a default.
    pub fn bool(&self, name: &'static str, default: bool) -> SceneResult<bool> {
        let Some(p) = self.get(name) else {
            return Ok(default);
        };
        match &p.value {
            Value::Boolean(b) => Ok(*b),
            _ => Err(type_error(p, "a boolean")),
        }
    }

    /// A string.
    pub fn string_opt(&self, name: &'static str) -> SceneResult<Option<(&'a str, &'a SourceLocation)>> {
        let Some(p) = self.get(name) else {
            return Ok(None);
        };
        match &p.value {
            Value::String(s) => Ok(Some((s.as_str(), &p.value_loc))),
            _ => Err(type_error(p, "a string")),
        }
    }

    /// One of `choices` (case-sensitive, as Mitsuba), with a default.
    pub fn choice(&self, name: &'static str, default: &'static str, choices: &[&'static str]) -> SceneResult<&'a str>
    where
        'static: 'a,
    {
        match self.string_opt(name)? {
            None => Ok(default),
            Some((s, loc)) => {
                if choices.contains(&s) {
                    Ok(s)
                } else {
                    Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        loc,
                        format!("'{name}' = \"{s}\" is not one of: {}", choices.join(", ")),
                    ))
                }
            }
        }
    }

    /// A point.
    pub fn point_opt(&self, name: &'static str) -> SceneResult<Option<Vec3>> {
        let Some(p) = self.get(name) else {
            return Ok(None);
        };
        match &p.value {
            Value::Point(v) | Value::Vector(v) => Ok(Some(*v)),
            _ => Err(type_error(p, "a point")),
        }
    }

    /// A vector.
    pub fn vector_opt(&self, name: &'static str) -> SceneResult<Option<(Vec3, &'a SourceLocation)>> {
        let Some(p) = self.get(name) else {
            return Ok(None);
        };
        match &p.value {
            Value::Vector(v) | Value::Point(v) => Ok(Some((*v, &p.value_loc))),
            _ => Err(type_error(p, "a vector")),
        }
    }

    /// A transform (identity when absent); singular transforms are errors.
    pub fn transform(&self, name: &'static str) -> SceneResult<Transform> {
        Ok(self.transform_opt(name)?.unwrap_or(Transform::IDENTITY))
    }

    /// A transform if present.
    pub fn transform_opt(&self, name: &'static str) -> SceneResult<Option<Transform>> {
        let Some(p) = self.get(name) else {
            return Ok(None);
        };
        match &p.value {
            Value::Transform(m) => Transform::new(*m).map(Some).ok_or_else(|| {
                SceneError::at(
                    ErrorKind::InvalidValue,
                    &p.loc,
                    format!(
                        "transform '{name}' is singular (it collapses space) or too large to invert in 32-bit floats"
                    ),
                )
            }),
            Value::Animation(_) => Err(animation_refused(p, name)),
            _ => Err(type_error(p, "a transform")),
        }
    }

    /// A transform that may be keyframed: `<transform>` gives a static one, `<animation>` a
    /// [`Motion`] (the first key is returned as the transform too). Keys must be affine and
    /// invertible.
    pub fn motion_opt(&self, name: &'static str) -> SceneResult<Option<(Transform, Option<Motion>)>> {
        let Some(p) = self.get(name) else {
            return Ok(None);
        };
        let Value::Animation(keys) = &p.value else {
            return Ok(self.transform_opt(name)?.map(|t| (t, None)));
        };
        match Motion::new(keys) {
            Ok(m) => Ok(Some((m.at(f32::NEG_INFINITY), (!m.is_static()).then_some(m)))),
            Err(e) => {
                let why = match e {
                    MotionError::Degenerate(i) => format!(
                        "key {} of animation '{name}' is singular, projective or too large for 32-bit floats",
                        i + 1
                    ),
                    MotionError::Unordered(i) => format!("key {} of animation '{name}' is out of time order", i + 1),
                    MotionError::Empty => format!("animation '{name}' has no keys"),
                    MotionError::Handedness(i) => format!(
                        "key {} of animation '{name}' mirrors space where the first key does not (or the reverse): no motion passes between them",
                        i + 1
                    ),
                };
                Err(SceneError::at(ErrorKind::InvalidValue, &p.loc, why))
            }
        }
    }

    /// A raw matrix if present.
    pub fn matrix_opt(&self, name: &'static str) -> SceneResult<Option<Mat4>> {
        let Some(p) = self.get(name) else {
            return Ok(None);
        };
        match &p.value {
            Value::Transform(m) => Ok(Some(*m)),
            Value::Animation(_) => Err(animation_refused(p, name)),
            _ => Err(type_error(p, "a transform")),
        }
    }

    /// A colour from an `rgb`, `srgb`, `spectrum`, `blackbody` or plain number.
    pub fn color_opt(&self, name: &'static str, usage: SpectrumUse) -> SceneResult<Option<(Rgb, &'a SourceLocation)>> {
        let Some(p) = self.get(name) else {
            return Ok(None);
        };
        let c = match &p.value {
            Value::Rgb(c) => {
                if usage == SpectrumUse::Reflectance && c.max_channel() > 1.0 {
                    self.warnings.borrow_mut().push((
                        format!("'{name}' has a reflectance above 1 ({c:?}); it will create energy"),
                        p.loc.clone(),
                    ));
                }
                *c
            }
            Value::Float(f) => Rgb::splat(*f as f32),
            Value::Integer(i) => Rgb::splat(*i as f32),
            Value::Spectrum(s) => {
                let (c, clamped) = spectrum_to_rgb(s, usage);
                if clamped {
                    self.warnings.borrow_mut().push((
                        format!("spectrum '{name}' is out of the sRGB gamut and was clamped to {c:?}"),
                        p.loc.clone(),
                    ));
                }
                c
            }
            _ => return Err(type_error(p, "a colour (rgb, spectrum or float)")),
        };
        if !c.is_finite() {
            return Err(SceneError::at(ErrorKind::InvalidValue, &p.value_loc, format!("'{name}' is not finite")));
        }
        Ok(Some((c, &p.value_loc)))
    }

    /// A non-negative colour with a default.
    pub fn color(&self, name: &'static str, default: Rgb, usage: SpectrumUse) -> SceneResult<Rgb> {
        match self.color_opt(name, usage)? {
            None => Ok(default),
            Some((c, loc)) => {
                if c.r < 0.0 || c.g < 0.0 || c.b < 0.0 {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        loc,
                        format!("'{name}' must not be negative, but is {c:?}"),
                    ));
                }
                Ok(c)
            }
        }
    }

    /// Reports properties that were never read: an error, or (lenient) warnings.
    pub fn finish(&self, lenient: bool, warnings: &mut Vec<super::error::SceneWarning>) -> SceneResult<()> {
        self.finish_with(|_| lenient.then_some("ignored (--lenient)"), warnings)
    }

    /// Like [`Props::finish`], with the decision made per unread property: `Some(note)` makes
    /// it a warning ending in `note`, `None` an error.
    pub fn finish_with(
        &self,
        lenient: impl Fn(&PropertyNode) -> Option<&'static str>,
        warnings: &mut Vec<super::error::SceneWarning>,
    ) -> SceneResult<()> {
        for (w, loc) in self.warnings.borrow_mut().drain(..) {
            warnings.push(super::error::SceneWarning { message: w, location: Some(loc) });
        }
        for (p, used) in self.obj.props.iter().zip(&self.used) {
            if used.get() {
                continue;
            }
            let asked = self.asked.borrow();
            let similar = asked.iter().find(|a| similar_names(a, &p.name));
            let msg = format!("{} '{}' has no parameter '{}'", self.obj.class.tag(), self.obj.plugin, p.name);
            if let Some(note) = lenient(p) {
                warnings.push(super::error::SceneWarning {
                    message: format!("{msg}; {note}"),
                    location: Some(p.loc.clone()),
                });
                continue;
            }
            let mut e = SceneError::at(ErrorKind::Unsupported, &p.loc, msg);
            e = match similar {
                Some(s) => e.with_hint(format!("did you mean '{s}'?")),
                None => {
                    let mut known: Vec<&str> = asked.clone();
                    known.sort();
                    known.dedup();
                    if known.is_empty() {
                        e.with_hint("this plugin takes no parameters; pass --lenient to render anyway")
                    } else {
                        e.with_hint(format!("known parameters: {}; pass --lenient to ignore it", known.join(", ")))
                    }
                }
            };
            return Err(e);
        }
        Ok(())
    }
}

/// True when two names differ by at most two edits (a likely typo).
fn similar_names(a: &str, b: &str) -> bool {
    if a == b {
        return false;
    }
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    if a.len().abs_diff(b.len()) > 2 {
        return false;
    }
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb)).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()] <= 2
}

/// The error for an `<animation>` where a plugin takes only a fixed transform.
fn animation_refused(p: &PropertyNode, name: &str) -> SceneError {
    SceneError::at(ErrorKind::Unsupported, &p.loc, format!("'{name}' cannot be keyframed here: this plugin does not move with time"))
        .with_hint("keyframed <animation> moves instances (name=\"animation\"), sensors and point and spot emitters (name=\"to_world\")")
}

#[cfg(test)]
mod tests {
    #[test]
    fn typo_detection() {
        assert!(super::similar_names("reflectance", "reflectence"));
        assert!(super::similar_names("max_depth", "maxdepth"));
        assert!(!super::similar_names("alpha", "distribution"));
    }
}
