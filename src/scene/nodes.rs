//! Stage two of loading: plain [`Element`]s → Mitsuba's object model: objects (a plugin class,
//! a `type`, an optional `id`), their typed properties, nested objects and references. Values
//! are parsed and checked here (numbers must be finite, lists have the right length), so that
//! every malformed value is reported at its own position.

use std::path::PathBuf;
use std::sync::Arc;

use glam::{DMat4, DVec3};

use super::error::{ErrorKind, SceneError, SceneResult, SourceLocation};
use super::spectrum::{SpectrumUse, cie_d65, sampled_to_rgb};
use super::xml::Element;
use crate::image_io::srgb_to_linear;
use crate::math::{Mat4, Rgb, Vec3};

/// The plugin classes of Mitsuba's scene format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObjectClass {
    Shape,
    Bsdf,
    Emitter,
    Sensor,
    Film,
    Sampler,
    RFilter,
    Integrator,
    Texture,
    Medium,
    Phase,
    Volume,
}

impl ObjectClass {
    /// The class for an element tag (including Mitsuba 0.x's `luminaire` and `camera`).
    pub fn from_tag(tag: &str) -> Option<ObjectClass> {
        Some(match tag {
            "shape" => ObjectClass::Shape,
            "bsdf" => ObjectClass::Bsdf,
            "emitter" | "luminaire" => ObjectClass::Emitter,
            "sensor" | "camera" => ObjectClass::Sensor,
            "film" => ObjectClass::Film,
            "sampler" => ObjectClass::Sampler,
            "rfilter" => ObjectClass::RFilter,
            "integrator" => ObjectClass::Integrator,
            "texture" => ObjectClass::Texture,
            "medium" => ObjectClass::Medium,
            "phase" => ObjectClass::Phase,
            "volume" => ObjectClass::Volume,
            _ => return None,
        })
    }

    /// The element tag.
    pub fn tag(&self) -> &'static str {
        match self {
            ObjectClass::Shape => "shape",
            ObjectClass::Bsdf => "bsdf",
            ObjectClass::Emitter => "emitter",
            ObjectClass::Sensor => "sensor",
            ObjectClass::Film => "film",
            ObjectClass::Sampler => "sampler",
            ObjectClass::RFilter => "rfilter",
            ObjectClass::Integrator => "integrator",
            ObjectClass::Texture => "texture",
            ObjectClass::Medium => "medium",
            ObjectClass::Phase => "phase",
            ObjectClass::Volume => "volume",
        }
    }
}

/// A spectrum as written in the file, converted to RGB when the builder knows whether it is
/// a reflectance or an emission.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumValue {
    Uniform(f64),
    /// `(wavelength in nm, value)` pairs, increasing in wavelength.
    Sampled(Vec<(f64, f64)>),
    /// The same value at every wavelength as light is equal energy, not white (Mitsuba 3's
    /// `uniform` spectrum plugin; `Uniform` is the `value` attribute's number, which Mitsuba's
    /// spectral variants read as that multiple of D65 for emitters).
    EqualEnergy(f64),
    /// Planck's law at `kelvin`, times `scale` (Mitsuba 0.6's `<blackbody>`).
    Blackbody {
        kelvin: f64,
        scale: f64,
    },
}

/// A typed property value.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Integer(i64),
    Float(f64),
    Boolean(bool),
    String(String),
    /// Linear RGB (`<rgb>`, or `<srgb>` after decoding).
    Rgb(Rgb),
    Spectrum(SpectrumValue),
    Point(Vec3),
    Vector(Vec3),
    Transform(Mat4),
    /// `<animation>`: keyframes (time, matrix) in the order written.
    Animation(Vec<(f32, Mat4)>),
}

impl Value {
    /// Name of the value's type, for messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Integer(_) => "integer",
            Value::Float(_) => "float",
            Value::Boolean(_) => "boolean",
            Value::String(_) => "string",
            Value::Rgb(_) => "rgb",
            Value::Spectrum(_) => "spectrum",
            Value::Point(_) => "point",
            Value::Vector(_) => "vector",
            Value::Transform(_) => "transform",
            Value::Animation(_) => "animation",
        }
    }
}

/// A named property of an object.
#[derive(Clone, Debug)]
pub struct PropertyNode {
    pub name: String,
    pub value: Value,
    /// The property's element.
    pub loc: SourceLocation,
    /// The property's value (its `value` attribute, or the element when there is none).
    pub value_loc: SourceLocation,
}

/// An object: `<shape type="obj" id="…">` and what it contains.
#[derive(Clone, Debug)]
pub struct ObjectNode {
    pub class: ObjectClass,
    pub plugin: String,
    pub id: Option<String>,
    /// The slot this nested object fills (its `name` attribute), if any.
    pub slot: Option<String>,
    pub props: Vec<PropertyNode>,
    pub children: Vec<ChildNode>,
    pub loc: SourceLocation,
    /// Location of the `type` attribute's value.
    pub plugin_loc: SourceLocation,
    /// Directory relative file names resolve against.
    pub dir: Arc<PathBuf>,
}

impl ObjectNode {
    /// An object with no properties that no file declared (a default, or a command-line choice).
    pub fn synthetic(class: ObjectClass, plugin: &str) -> ObjectNode {
        let file = Arc::new(super::error::SourceFile { path: "<command line>".into(), text: String::new() });
        let loc = SourceLocation::new(&file, 0, 0);
        ObjectNode {
            class,
            plugin: plugin.to_string(),
            id: None,
            slot: None,
            props: Vec::new(),
            children: Vec::new(),
            loc: loc.clone(),
            plugin_loc: loc,
            dir: Default::default(),
        }
    }
}

/// Something nested in an object: another object or a reference to one by id.
#[derive(Clone, Debug)]
pub enum ChildNode {
    Object(ObjectNode),
    Ref { id: String, slot: Option<String>, loc: SourceLocation },
}

/// Mitsuba 0.6 wrote property names in camel case (`intIOR`, `sampleCount`, `toWorld`);
/// Mitsuba 3 uses snake case. Converts the former to the latter.
pub fn camel_to_snake(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 4);
    let chars: Vec<char> = name.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        if c.is_ascii_uppercase() && i > 0 && (chars[i - 1].is_ascii_lowercase() || chars[i - 1].is_ascii_digit()) {
            out.push('_');
        }
        out.push(c.to_ascii_lowercase());
    }
    out
}

fn err(loc: &SourceLocation, msg: impl Into<String>) -> SceneError {
    SceneError::at(ErrorKind::InvalidValue, loc, msg)
}

/// Parses a finite number.
pub fn parse_number(s: &str, loc: &SourceLocation) -> SceneResult<f64> {
    let t = s.trim();
    let v: f64 = t.parse().map_err(|_| err(loc, format!("'{t}' is not a number")))?;
    if !v.is_finite() {
        return Err(err(loc, format!("'{t}' is not a finite number")));
    }
    // every number ends up in a 32-bit float: refuse what would become infinite there
    if v.abs() > f32::MAX as f64 {
        return Err(err(loc, format!("'{t}' is out of the range of a 32-bit float (at most about 3.4e38)")));
    }
    Ok(v)
}

/// Parses numbers separated by commas and/or whitespace.
pub fn parse_numbers(s: &str, loc: &SourceLocation) -> SceneResult<Vec<f64>> {
    s.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty()).map(|t| parse_number(t, loc)).collect()
}

fn attr<'a>(el: &'a Element, name: &str) -> SceneResult<&'a super::xml::Attr> {
    el.attr(name)
        .ok_or_else(|| SceneError::at(ErrorKind::Syntax, &el.loc, format!("<{}> needs a '{name}' attribute", el.tag)))
}

fn check_attrs(el: &Element, allowed: &[&str]) -> SceneResult<()> {
    for a in &el.attrs {
        if !allowed.contains(&a.name.as_str()) {
            return Err(SceneError::at(
                ErrorKind::Syntax,
                &a.loc,
                format!("<{}> has no attribute '{}'", el.tag, a.name),
            )
            .with_hint(format!("allowed here: {}", allowed.join(", "))));
        }
    }
    Ok(())
}

fn no_children(el: &Element) -> SceneResult<()> {
    if let Some(c) = el.children.first() {
        return Err(SceneError::at(ErrorKind::Syntax, &c.loc, format!("<{}> cannot contain <{}>", el.tag, c.tag)));
    }
    Ok(())
}

/// Three coordinates from `x`/`y`/`z` attributes (missing ones are `default`) or `value`.
fn parse_xyz(el: &Element, default: f64) -> SceneResult<DVec3> {
    if let Some(v) = el.attr("value") {
        let n = parse_numbers(&v.value, &v.loc)?;
        return match n.len() {
            1 => Ok(DVec3::splat(n[0])),
            3 => Ok(DVec3::new(n[0], n[1], n[2])),
            k => Err(err(&v.loc, format!("expected 3 numbers, found {k}"))),
        };
    }
    let mut c = [default; 3];
    for (i, n) in ["x", "y", "z"].iter().enumerate() {
        if let Some(a) = el.attr(n) {
            c[i] = parse_number(&a.value, &a.loc)?;
        }
    }
    Ok(DVec3::from_array(c))
}

fn parse_point_attr(el: &Element, name: &str) -> SceneResult<DVec3> {
    let a = attr(el, name)?;
    let n = parse_numbers(&a.value, &a.loc)?;
    if n.len() != 3 {
        return Err(err(&a.loc, format!("'{name}' needs 3 numbers, found {}", n.len())));
    }
    Ok(DVec3::new(n[0], n[1], n[2]))
}

/// Mitsuba's `look_at`: columns (left, up, dir, origin).
pub fn look_at(origin: DVec3, target: DVec3, up: DVec3) -> Option<DMat4> {
    let dir = (target - origin).normalize_or_zero();
    if dir == DVec3::ZERO {
        return None;
    }
    let left = up.cross(dir).normalize_or_zero();
    if left == DVec3::ZERO || !left.is_finite() {
        return None;
    }
    let new_up = dir.cross(left);
    Some(DMat4::from_cols(left.extend(0.0), new_up.extend(0.0), dir.extend(0.0), origin.extend(1.0)))
}

fn parse_transform(el: &Element) -> SceneResult<Mat4> {
    let mut m = DMat4::IDENTITY;
    for op in &el.children {
        let step = match op.tag.as_str() {
            "translate" => {
                check_attrs(op, &["x", "y", "z", "value"])?;
                DMat4::from_translation(parse_xyz(op, 0.0)?)
            }
            "scale" => {
                check_attrs(op, &["x", "y", "z", "value"])?;
                let s = parse_xyz(op, 1.0)?;
                if s.x == 0.0 || s.y == 0.0 || s.z == 0.0 {
                    return Err(err(&op.loc, "a scale of zero collapses the object"));
                }
                DMat4::from_scale(s)
            }
            "rotate" => {
                check_attrs(op, &["x", "y", "z", "value", "angle"])?;
                let axis = parse_xyz(op, 0.0)?;
                let a = attr(op, "angle")?;
                let angle = parse_number(&a.value, &a.loc)?;
                let axis = axis.normalize_or_zero();
                if axis == DVec3::ZERO {
                    return Err(err(&op.loc, "<rotate> needs a non-zero axis (x, y, z or value)"));
                }
                DMat4::from_axis_angle(axis, angle.to_radians())
            }
            "matrix" => {
                check_attrs(op, &["value"])?;
                let a = attr(op, "value")?;
                let n = parse_numbers(&a.value, &a.loc)?;
                match n.len() {
                    16 => DMat4::from_cols_array(&[
                        n[0], n[4], n[8], n[12], n[1], n[5], n[9], n[13], n[2], n[6], n[10], n[14], n[3], n[7], n[11],
                        n[15],
                    ]),
                    9 => DMat4::from_cols_array(&[
                        n[0], n[3], n[6], 0.0, n[1], n[4], n[7], 0.0, n[2], n[5], n[8], 0.0, 0.0, 0.0, 0.0, 1.0,
                    ]),
                    k => {
                        return Err(err(&a.loc, format!("a matrix needs 16 (or 9) numbers, found {k}")));
                    }
                }
            }
            "lookat" => {
                check_attrs(op, &["origin", "target", "up"])?;
                let o = parse_point_attr(op, "origin")?;
                let t = parse_point_attr(op, "target")?;
                let up = if op.attr("up").is_some() {
                    parse_point_attr(op, "up")?
                } else {
                    // Mitsuba picks any up vector orthogonal to the view direction
                    let d = (t - o).normalize_or_zero();
                    if d.x.abs() > 0.9 { DVec3::Y.cross(d) } else { DVec3::X.cross(d) }
                };
                look_at(o, t, up).ok_or_else(|| {
                    err(&op.loc, "<lookat> needs distinct origin and target and an up vector not parallel to the view")
                })?
            }
            other => {
                return Err(SceneError::at(
                    ErrorKind::Syntax,
                    &op.loc,
                    format!("<{other}> is not a transform operation"),
                )
                .with_hint("use translate, rotate, scale, matrix or lookat"));
            }
        };
        no_children(op)?;
        m = step * m;
    }
    let m = m.as_mat4();
    if !m.is_finite() {
        return Err(err(&el.loc, "the transform has non-finite entries"));
    }
    Ok(m)
}

/// `<animation>`: one `<transform time="…">` per key, at strictly increasing times.
fn parse_animation(el: &Element) -> SceneResult<Vec<(f32, Mat4)>> {
    let mut keys: Vec<(f32, Mat4)> = Vec::new();
    for k in &el.children {
        if k.tag != "transform" {
            return Err(SceneError::at(
                ErrorKind::Syntax,
                &k.loc,
                format!("<{}> cannot stand in an <animation>: its keys are <transform time=\"...\">", k.tag),
            ));
        }
        check_attrs(k, &["time"])?;
        let a = attr(k, "time")?;
        let time = parse_number(&a.value, &a.loc)?;
        if !time.is_finite() || time.abs() > f32::MAX as f64 {
            return Err(err(&a.loc, format!("a key's time must be a finite number, not '{}'", a.value.trim())));
        }
        let time = time as f32;
        if let Some(&(prev, _)) = keys.last() {
            if !(time > prev) {
                return Err(err(
                    &a.loc,
                    format!("animation keys must come in strictly increasing time: {time} follows {prev}"),
                ));
            }
        }
        keys.push((time, parse_transform(k)?));
    }
    if keys.is_empty() {
        return Err(SceneError::at(
            ErrorKind::Missing,
            &el.loc,
            "an <animation> needs at least one <transform time=\"...\"> key",
        ));
    }
    Ok(keys)
}

fn parse_spectrum(el: &Element) -> SceneResult<SpectrumValue> {
    if let Some(f) = el.attr("filename") {
        let path = el.dir.join(&f.value);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            SceneError::at(ErrorKind::Missing, &f.loc, format!("cannot read spectrum file '{}': {e}", path.display()))
        })?;
        let mut pairs = Vec::new();
        for line in text.lines() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let n = parse_numbers(line, &f.loc)?;
            if n.len() != 2 {
                return Err(err(&f.loc, format!("spectrum file line '{line}' needs a wavelength and a value")));
            }
            pairs.push((n[0], n[1]));
        }
        return sampled(pairs, &f.loc);
    }
    let a = attr(el, "value")?;
    let v = a.value.trim();
    if !v.contains(':') {
        let n = parse_numbers(v, &a.loc)?;
        return match n.len() {
            1 => Ok(SpectrumValue::Uniform(n[0])),
            _ => Err(err(&a.loc, "a spectrum is one number or a list of wavelength:value pairs")),
        };
    }
    let mut pairs = Vec::new();
    for item in v.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (w, x) =
            item.split_once(':').ok_or_else(|| err(&a.loc, format!("'{item}' is not a wavelength:value pair")))?;
        pairs.push((parse_number(w, &a.loc)?, parse_number(x, &a.loc)?));
    }
    sampled(pairs, &a.loc)
}

/// Mitsuba 3's spectrum plugins, `<spectrum type="…" name="…">` with their parameters as
/// children: `d65` (`scale`; normalised to white, luminance 1), `uniform` (`value`: equal
/// energy), `blackbody` (`temperature`), `irregular` (`wavelengths`, `values`) and `regular`
/// (`wavelength_min`, `wavelength_max`, `values`). A parameter a plugin does not take is an
/// error, as in Mitsuba.
fn parse_typed_spectrum(el: &Element) -> SceneResult<SpectrumValue> {
    let t = attr(el, "type")?;
    let mut params = Vec::new();
    for c in &el.children {
        match parse_property(c)? {
            Some(p) if matches!(p.value, Value::Float(_) | Value::Integer(_) | Value::String(_)) => params.push(p),
            _ => {
                return Err(err(
                    &c.loc,
                    format!("<{}> cannot stand in a <spectrum>: its parameters are <float> and <string>", c.tag),
                ));
            }
        }
    }
    let mut used = vec![false; params.len()];
    let mut get = |name: &str| -> Option<&PropertyNode> {
        let i = params.iter().position(|p| p.name == name)?;
        used[i] = true;
        Some(&params[i])
    };
    let number = |p: &PropertyNode| match &p.value {
        Value::Float(f) => Ok(*f),
        Value::Integer(i) => Ok(*i as f64),
        _ => Err(err(&p.value_loc, format!("'{}' must be a number", p.name))),
    };
    let text = |p: &PropertyNode| match &p.value {
        Value::String(s) => Ok(s.clone()),
        _ => Err(err(&p.value_loc, format!("'{}' must be a <string> of numbers", p.name))),
    };
    let required = |p: Option<&PropertyNode>, name: &str| {
        p.cloned().ok_or_else(|| {
            SceneError::at(ErrorKind::Missing, &el.loc, format!("a '{}' spectrum needs '{name}'", t.value.trim()))
        })
    };
    let value = match t.value.trim() {
        "d65" => {
            let scale = get("scale").map(number).transpose()?.unwrap_or(1.0);
            let raw: Vec<(f64, f64)> = (0..=94).map(|k| 360.0 + 5.0 * k as f64).map(|w| (w, cie_d65(w))).collect();
            let (rgb, _) = sampled_to_rgb(&raw, SpectrumUse::Emission);
            let luminance = (0.2126 * rgb.r + 0.7152 * rgb.g + 0.0722 * rgb.b) as f64;
            SpectrumValue::Sampled(raw.into_iter().map(|(w, v)| (w, v * scale / luminance)).collect())
        }
        "uniform" => SpectrumValue::EqualEnergy(get("value").map(number).transpose()?.unwrap_or(1.0)),
        "blackbody" => {
            let p = required(get("temperature"), "temperature")?;
            let kelvin = number(&p)?;
            if !(kelvin > 0.0) {
                return Err(err(&p.value_loc, "a blackbody temperature must be positive (in kelvin)"));
            }
            SpectrumValue::Blackbody { kelvin, scale: 1.0 }
        }
        "irregular" => {
            let w = required(get("wavelengths"), "wavelengths")?;
            let v = required(get("values"), "values")?;
            let (ws, vs) = (parse_numbers(&text(&w)?, &w.value_loc)?, parse_numbers(&text(&v)?, &v.value_loc)?);
            if ws.len() != vs.len() {
                return Err(err(&v.value_loc, format!("{} wavelengths but {} values", ws.len(), vs.len())));
            }
            sampled(ws.into_iter().zip(vs).collect(), &v.value_loc)?
        }
        "regular" => {
            let lo = number(&required(get("wavelength_min"), "wavelength_min")?)?;
            let hi = number(&required(get("wavelength_max"), "wavelength_max")?)?;
            let v = required(get("values"), "values")?;
            let vs = parse_numbers(&text(&v)?, &v.value_loc)?;
            if vs.len() < 2 || !(hi > lo) {
                return Err(err(
                    &v.value_loc,
                    "a regular spectrum needs two values or more over wavelength_min < wavelength_max",
                ));
            }
            let n = (vs.len() - 1) as f64;
            sampled(vs.iter().enumerate().map(|(k, &x)| (lo + (hi - lo) * k as f64 / n, x)).collect(), &v.value_loc)?
        }
        other => {
            return Err(SceneError::at(
                ErrorKind::Unsupported,
                &t.loc,
                format!("spectrum plugin '{other}' is not supported"),
            )
            .with_hint("supported: d65, uniform, blackbody, irregular, regular (or value=\"…\", filename=\"…\")"));
        }
    };
    if let Some(i) = used.iter().position(|u| !u) {
        let p = &params[i];
        return Err(err(&p.loc, format!("'{}' is not a parameter of the '{}' spectrum", p.name, t.value.trim())));
    }
    Ok(value)
}

fn sampled(pairs: Vec<(f64, f64)>, loc: &SourceLocation) -> SceneResult<SpectrumValue> {
    if pairs.len() < 2 {
        return Err(err(loc, "a sampled spectrum needs at least two wavelength:value pairs"));
    }
    if pairs.windows(2).any(|w| w[1].0 <= w[0].0) {
        return Err(err(loc, "spectrum wavelengths must increase"));
    }
    Ok(SpectrumValue::Sampled(pairs))
}

fn parse_rgb(a: &super::xml::Attr) -> SceneResult<Rgb> {
    let v = a.value.trim();
    if let Some(hex) = v.strip_prefix('#') {
        if hex.len() == 6 && hex.chars().all(|c| c.is_ascii_hexdigit()) {
            let b = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).unwrap_or(0) as f32 / 255.0;
            return Ok(Rgb::new(srgb_to_linear(b(0)), srgb_to_linear(b(2)), srgb_to_linear(b(4))));
        }
        return Err(err(&a.loc, format!("'{v}' is not a #rrggbb colour")));
    }
    let n = parse_numbers(v, &a.loc)?;
    match n.len() {
        1 => Ok(Rgb::splat(n[0] as f32)),
        3 => Ok(Rgb::new(n[0] as f32, n[1] as f32, n[2] as f32)),
        k => Err(err(&a.loc, format!("an RGB value needs 3 numbers (or 1), found {k}"))),
    }
}

/// Parses a property element; `None` when `el` is not a property tag.
fn parse_property(el: &Element) -> SceneResult<Option<PropertyNode>> {
    let kind = el.tag.as_str();
    if !matches!(
        kind,
        "integer"
            | "float"
            | "boolean"
            | "string"
            | "rgb"
            | "srgb"
            | "color"
            | "spectrum"
            | "blackbody"
            | "point"
            | "vector"
            | "transform"
            | "animation"
    ) {
        return Ok(None);
    }
    let name = camel_to_snake(&attr(el, "name")?.value);
    let value = match kind {
        "transform" => {
            check_attrs(el, &["name"])?;
            Value::Transform(parse_transform(el)?)
        }
        "animation" => {
            check_attrs(el, &["name"])?;
            Value::Animation(parse_animation(el)?)
        }
        "point" | "vector" => {
            check_attrs(el, &["name", "x", "y", "z", "value"])?;
            no_children(el)?;
            let v = parse_xyz(el, 0.0)?.as_vec3();
            if kind == "point" { Value::Point(v) } else { Value::Vector(v) }
        }
        "spectrum" if el.attr("type").is_some() => {
            check_attrs(el, &["name", "type"])?;
            Value::Spectrum(parse_typed_spectrum(el)?)
        }
        "spectrum" => {
            check_attrs(el, &["name", "value", "filename"])?;
            no_children(el)?;
            Value::Spectrum(parse_spectrum(el)?)
        }
        "blackbody" => {
            check_attrs(el, &["name", "temperature", "scale"])?;
            no_children(el)?;
            let t = attr(el, "temperature")?;
            let k = parse_number(t.value.trim().trim_end_matches(['k', 'K']), &t.loc)?;
            if k <= 0.0 {
                return Err(err(&t.loc, "a blackbody temperature must be positive (in kelvin)"));
            }
            let scale = match el.attr("scale") {
                Some(a) => {
                    let v = parse_number(&a.value, &a.loc)?;
                    if !(v >= 0.0) || !v.is_finite() {
                        return Err(err(&a.loc, "a blackbody scale must be non-negative and finite"));
                    }
                    v
                }
                None => 1.0,
            };
            Value::Spectrum(SpectrumValue::Blackbody { kelvin: k, scale })
        }
        _ => {
            check_attrs(el, &["name", "value"])?;
            no_children(el)?;
            let a = attr(el, "value")?;
            match kind {
                "integer" => {
                    let t = a.value.trim();
                    let v: i64 = t.parse().map_err(|_| err(&a.loc, format!("'{t}' is not an integer")))?;
                    Value::Integer(v)
                }
                "float" => Value::Float(parse_number(&a.value, &a.loc)?),
                "boolean" => match a.value.trim().to_ascii_lowercase().as_str() {
                    "true" | "1" => Value::Boolean(true),
                    "false" | "0" => Value::Boolean(false),
                    t => {
                        return Err(err(&a.loc, format!("'{t}' is not a boolean (use true or false)")));
                    }
                },
                "string" => Value::String(a.value.clone()),
                "rgb" | "color" => Value::Rgb(parse_rgb(a)?),
                "srgb" => Value::Rgb(parse_rgb(a)?.map(srgb_to_linear)),
                _ => unreachable!("checked above"),
            }
        }
    };
    let value_loc =
        el.attr("value").or_else(|| el.attr("filename")).map(|a| a.loc.clone()).unwrap_or_else(|| el.loc.clone());
    Ok(Some(PropertyNode { name, value, loc: el.loc.clone(), value_loc }))
}

/// Converts an object element (and everything inside it).
pub fn parse_object(el: &Element, class: ObjectClass) -> SceneResult<ObjectNode> {
    check_attrs(el, &["type", "id", "name"])?;
    let t = attr(el, "type")?;
    let mut obj = ObjectNode {
        class,
        plugin: t.value.trim().to_string(),
        id: el.attr("id").map(|a| a.value.clone()),
        slot: el.attr("name").map(|a| camel_to_snake(&a.value)),
        props: Vec::new(),
        children: Vec::new(),
        loc: el.loc.clone(),
        plugin_loc: t.loc.clone(),
        dir: el.dir.clone(),
    };
    for c in &el.children {
        if let Some(p) = parse_property(c)? {
            if let Some(prev) = obj.props.iter().find(|q| q.name == p.name) {
                return Err(err(
                    &p.loc,
                    format!("property '{}' is given twice (first at line {})", p.name, prev.loc.line),
                ));
            }
            obj.props.push(p);
        } else if c.tag == "ref" {
            check_attrs(c, &["id", "name"])?;
            no_children(c)?;
            let id = attr(c, "id")?.value.clone();
            obj.children.push(ChildNode::Ref {
                id,
                slot: c.attr("name").map(|a| camel_to_snake(&a.value)),
                loc: c.loc.clone(),
            });
        } else if let Some(class) = ObjectClass::from_tag(&c.tag) {
            obj.children.push(ChildNode::Object(parse_object(c, class)?));
        } else {
            return Err(SceneError::at(
                ErrorKind::Syntax,
                &c.loc,
                format!("unknown element <{}> inside <{}>", c.tag, el.tag),
            ));
        }
    }
    Ok(obj)
}

/// The scene-level switches: properties that stand directly in `<scene>`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneSwitches {
    /// `<boolean name="spectral" value="…"/>`: load the scene for spectral transport (a
    /// Caustica extension; Mitsuba chooses it by variant).
    pub spectral: Option<bool>,
}

/// Converts the children of the `<scene>` root, and its scene-level switches.
pub fn parse_scene(root: &Element) -> SceneResult<(Vec<ChildNode>, SceneSwitches)> {
    let mut out = Vec::new();
    let mut switches = SceneSwitches::default();
    for c in &root.children {
        if let Some(class) = ObjectClass::from_tag(&c.tag) {
            out.push(ChildNode::Object(parse_object(c, class)?));
        } else if c.tag == "ref" {
            return Err(SceneError::at(ErrorKind::Syntax, &c.loc, "<ref> is only meaningful inside an object"));
        } else if let Some(p) = parse_property(c)? {
            // Mitsuba's choice between uniform and tree-based emitter sampling: both unbiased;
            // Caustica always selects emitters in proportion to power
            if p.name == "emitter_tree" && matches!(p.value, Value::Boolean(_)) {
                continue;
            }
            if p.name == "spectral" {
                let Value::Boolean(on) = p.value else {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        &c.loc,
                        "the scene's 'spectral' is a <boolean>",
                    ));
                };
                if switches.spectral.is_some() {
                    return Err(SceneError::at(
                        ErrorKind::InvalidValue,
                        &c.loc,
                        "the scene's 'spectral' is given twice",
                    ));
                }
                switches.spectral = Some(on);
                continue;
            }
            return Err(SceneError::at(
                ErrorKind::Syntax,
                &c.loc,
                format!("a <{}> property cannot stand directly in <scene>", c.tag),
            ));
        } else {
            return Err(SceneError::at(ErrorKind::Syntax, &c.loc, format!("unknown element <{}>", c.tag))
                .with_hint("scene children are shape, bsdf, emitter, sensor, integrator, texture, medium, include, default and path"));
        }
    }
    Ok((out, switches))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camel_case_names_become_snake_case() {
        assert_eq!(camel_to_snake("intIOR"), "int_ior");
        assert_eq!(camel_to_snake("sampleCount"), "sample_count");
        assert_eq!(camel_to_snake("toWorld"), "to_world");
        assert_eq!(camel_to_snake("max_depth"), "max_depth");
        assert_eq!(camel_to_snake("globalPhotons"), "global_photons");
    }

    #[test]
    fn lookat_matches_mitsuba() {
        let m = look_at(DVec3::new(0.0, 0.0, -5.0), DVec3::ZERO, DVec3::Y).unwrap();
        // looking along +z with +y up: left is +x
        assert!((m.x_axis.truncate() - DVec3::X).length() < 1e-12);
        assert!((m.z_axis.truncate() - DVec3::Z).length() < 1e-12);
        assert!(look_at(DVec3::ZERO, DVec3::Y, DVec3::Y).is_none());
    }
}
