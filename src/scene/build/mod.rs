//! Stage three of loading: Mitsuba objects → the runtime [`Scene`]. The `match` on plugin
//! names in each submodule is the plugin registry; anything not in it is an error naming the
//! plugin and its position (or, with `--lenient`, a warning and a stand-in).

mod bsdfs;
mod emitters;
mod instances;
mod media;
mod registry;
mod sensor;
mod shapes;
mod textures;

use std::cell::Cell;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::error::{ErrorKind, SceneError, SceneResult, SceneWarning, SourceLocation};
use super::nodes::{ChildNode, ObjectClass, ObjectNode, parse_scene};
use super::props::Props;
use super::xml::{self, ParsedScene};
use super::{IntegratorDesc, Scene};
use crate::bsdf::Bsdf;
use crate::geometry::Shape;
use crate::light::Emitter;
use crate::medium::Medium;
use crate::sensor::Sensor;
use crate::texture::{Bitmap, Texture};

/// How to load a scene.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `-D name=value` parameter overrides.
    pub params: Vec<(String, String)>,
    /// Turn unsupported plugins and parameters into warnings (with stand-ins) instead of errors.
    pub lenient: bool,
    /// Use this integrator plugin instead of the scene's (`--integrator`), keeping the
    /// parameters it takes. Acts on the integrator description only.
    pub integrator: Option<String>,
    /// Integrator parameters to set (`--param name=value`), checked when the integrator is
    /// built.
    pub integrator_params: Vec<(String, String)>,
    /// Override the film size (`--res W[xH]`); a missing height keeps the scene's aspect ratio.
    pub resolution: Option<(u32, Option<u32>)>,
    /// Override the reconstruction filter (`--rfilter`).
    pub filter: Option<crate::film::Filter>,
    /// Refuse scenes whose geometry would need more memory than this (default: what the
    /// machine has available).
    pub max_memory: Option<u64>,
    /// Look absolute file names up under this folder, as `root/abs/path` (a machine that was
    /// sent a scene's files keeps them there, see [`scene_files`]); relative names resolve as
    /// always, against the scene file's folder.
    pub file_root: Option<PathBuf>,
    /// Build the scene for spectral transport (`--spectral`): colours become smooth spectra,
    /// dispersive indices of refraction split light by wavelength.
    pub spectral: bool,
}

/// What loading a scene file gives: the scene, the sensor and the integrator description
/// (three separate things: the scene knows nothing of integrators), and what loading had to
/// say about them.
pub struct LoadedScene {
    pub scene: Scene,
    pub sensor: Sensor,
    pub integrator: IntegratorDesc,
    pub warnings: Vec<SceneWarning>,
    /// The scene file's text (or the text given as it).
    pub source: Arc<crate::scene::error::SourceFile>,
    /// Every file the load read besides that text: includes, then spectrum files, then the
    /// files objects name (meshes, bitmaps, volumes, environment maps), each once.
    pub files: Vec<PathBuf>,
}

/// Loads a Mitsuba scene file.
pub fn load_file(path: &Path, opts: &LoadOptions) -> SceneResult<LoadedScene> {
    let parsed = xml::parse_file(path, &opts.params, opts.file_root.as_deref())?;
    build(parsed, opts)
}

/// Loads scene text as if it were the file `path` (relative paths resolve against its folder).
pub fn load_str(text: &str, path: &Path, opts: &LoadOptions) -> SceneResult<LoadedScene> {
    let parsed = xml::parse_text(path, text.to_string(), &opts.params, opts.file_root.as_deref())?;
    build(parsed, opts)
}

/// Every file loading the scene at `path` (or the XML `text` as if it were that file) reads,
/// found without loading any: the scene file and its includes, the files its objects name
/// (`filename` of meshes, bitmaps, volumes, environment maps) and its spectrum files. This is
/// what another machine needs to load the scene. A name that does not resolve is left out (the
/// load reports it). Cost: parsing the XML.
pub fn scene_files(path: &Path, text: Option<&str>, opts: &LoadOptions) -> SceneResult<Vec<PathBuf>> {
    let root = opts.file_root.as_deref();
    let parsed = match text {
        Some(t) => xml::parse_text(path, t.to_string(), &opts.params, root)?,
        None => xml::parse_file(path, &opts.params, root)?,
    };
    let mut files = parsed.files.clone();
    if text.is_some() {
        // XML text is not read from its path
        files.remove(0);
    }
    spectrum_files(&parsed.root, &mut files);
    fn named(nodes: &[ChildNode], parsed: &ParsedScene, root: Option<&Path>, out: &mut Vec<PathBuf>) {
        for n in nodes {
            let ChildNode::Object(o) = n else { continue };
            for p in &o.props {
                if let (true, crate::scene::nodes::Value::String(name)) = (p.name == "filename", &p.value) {
                    out.extend(xml::resolve_file(&o.dir, &parsed.search_paths, root, name));
                }
            }
            named(&o.children, parsed, root, out);
        }
    }
    named(&parse_scene(&parsed.root)?.0, &parsed, root, &mut files);
    let mut seen = HashSet::new();
    files.retain(|f| seen.insert(f.clone()));
    Ok(files)
}

fn build(parsed: ParsedScene, opts: &LoadOptions) -> SceneResult<LoadedScene> {
    let (mut nodes, switches) = parse_scene(&parsed.root)?;
    // the scene's own switch turns spectral transport on; the load option turns it on too
    let spectral_opts;
    let opts = if switches.spectral == Some(true) && !opts.spectral {
        spectral_opts = LoadOptions { spectral: true, ..opts.clone() };
        &spectral_opts
    } else {
        opts
    };
    // the files read so far: the scene file's includes, and its spectrum files
    let mut files = parsed.files[1..].to_vec();
    spectrum_files(&parsed.root, &mut files);
    let mut b = Builder::new(opts, parsed.search_paths, parsed.warnings);
    b.fold_plugin_case(&mut nodes);
    b.version = parsed.version;
    b.index_ids(&nodes)?;
    b.build_all(&nodes, &parsed.root.loc, parsed.source, files)
}

/// The spectrum files the elements below `el` name (read when the elements became nodes).
fn spectrum_files(el: &xml::Element, out: &mut Vec<PathBuf>) {
    if el.tag == "spectrum" {
        if let Some(f) = el.attr("filename") {
            out.push(el.dir.join(&f.value));
        }
    }
    for c in &el.children {
        spectrum_files(c, out);
    }
}

/// A nested object or a resolved reference.
#[derive(Clone, Copy)]
pub(crate) struct Child<'n> {
    pub node: &'n ObjectNode,
    /// Slot name (`name` attribute of the object or the `<ref>`).
    pub slot: Option<&'n str>,
    /// The `<ref>` or object element: where to point errors about this use.
    pub loc: &'n SourceLocation,
}

/// Tracks which nested objects of one object have been used.
pub(crate) struct Children<'n> {
    pub owner: &'n ObjectNode,
    items: Vec<(Child<'n>, Cell<bool>)>,
}

impl<'n> Children<'n> {
    /// Nested objects of `class` (any slot), marked used.
    pub fn take_class(&self, class: ObjectClass) -> Vec<Child<'n>> {
        self.items
            .iter()
            .filter(|(c, _)| c.node.class == class)
            .map(|(c, u)| {
                u.set(true);
                *c
            })
            .collect()
    }

    /// The nested object in slot `slot`, not marked used.
    pub fn peek_slot(&self, slot: &str) -> Option<Child<'n>> {
        self.items.iter().find(|(c, _)| c.slot == Some(slot)).map(|(c, _)| *c)
    }

    /// The nested object in slot `slot`, marked used.
    pub fn take_slot(&self, slot: &str) -> Option<Child<'n>> {
        self.items.iter().find(|(c, _)| c.slot == Some(slot)).map(|(c, u)| {
            u.set(true);
            *c
        })
    }

    /// Errors for nested objects nobody used.
    pub fn finish(&self, lenient: bool, warnings: &mut Vec<SceneWarning>) -> SceneResult<()> {
        for (c, used) in &self.items {
            if used.get() {
                continue;
            }
            let what = match c.slot {
                Some(s) => format!("<{} name=\"{s}\">", c.node.class.tag()),
                None => format!("<{}>", c.node.class.tag()),
            };
            let msg = format!("{} '{}' does not take a nested {what}", self.owner.class.tag(), self.owner.plugin);
            if lenient {
                warnings.push(SceneWarning {
                    message: format!("{msg}; ignored (--lenient)"),
                    location: Some(c.loc.clone()),
                });
            } else {
                return Err(SceneError::at(ErrorKind::Unsupported, c.loc, msg));
            }
        }
        Ok(())
    }
}

pub(crate) struct Builder<'n> {
    pub opts: &'n LoadOptions,
    pub search_paths: Vec<PathBuf>,
    pub warnings: Vec<SceneWarning>,
    ids: HashMap<String, &'n ObjectNode>,
    referenced: HashSet<String>,
    bsdf_index: HashMap<String, u32>,
    bsdf_values: HashMap<String, Bsdf>,
    textures: HashMap<String, Texture>,
    pub bitmaps: HashMap<(PathBuf, bool, bool, u8), Arc<Bitmap>>,
    pub bsdfs: Vec<Bsdf>,
    pub shapes: Vec<Shape>,
    pub emitters: Vec<Emitter>,
    /// The medium each emitter sits in (for lights that are not on a shape).
    pub emitter_media: Vec<Option<u32>>,
    /// The keyframed motion of each emitter that moves.
    pub emitter_motion: Vec<Option<Arc<crate::math::Motion>>>,
    /// Each emitter's `sampling_weight`.
    pub emitter_weights: Vec<f32>,
    pub media: Vec<Medium>,
    medium_index: HashMap<String, u32>,
    /// The scene file's format version (major, minor): Mitsuba 0.x scenes follow some older rules.
    pub version: (u32, u32),
    default_bsdf: Option<u32>,
    default_emitter_bsdf: Option<u32>,
    /// Bytes of mesh data loaded so far (for the memory estimate).
    pub mesh_bytes: u64,
    /// Ids of the objects being built, outermost first: a `<ref>` to one of them is a cycle.
    building: Vec<String>,
    /// Per shape group, the indices of its shapes in `shapes`.
    pub groups: Vec<Vec<u32>>,
    group_index: HashMap<String, u32>,
    pub instances: Vec<crate::accel::Instance>,
    /// The `mesh_attribute` textures, bound to the meshes once every shape is loaded.
    pub mesh_attributes: Vec<(Arc<crate::texture::AttributeTexture>, SourceLocation)>,
    /// The files [`Builder::resolve`] found, in order.
    files_read: std::cell::RefCell<Vec<PathBuf>>,
}

impl<'n> Builder<'n> {
    fn new(opts: &'n LoadOptions, search_paths: Vec<PathBuf>, warnings: Vec<SceneWarning>) -> Builder<'n> {
        Builder {
            opts,
            search_paths,
            warnings,
            ids: HashMap::new(),
            referenced: HashSet::new(),
            bsdf_index: HashMap::new(),
            bsdf_values: HashMap::new(),
            textures: HashMap::new(),
            bitmaps: HashMap::new(),
            bsdfs: Vec::new(),
            shapes: Vec::new(),
            emitters: Vec::new(),
            emitter_media: Vec::new(),
            emitter_motion: Vec::new(),
            emitter_weights: Vec::new(),
            media: Vec::new(),
            medium_index: HashMap::new(),
            version: (3, 0),
            default_bsdf: None,
            default_emitter_bsdf: None,
            mesh_bytes: 0,
            building: Vec::new(),
            groups: Vec::new(),
            group_index: HashMap::new(),
            instances: Vec::new(),
            mesh_attributes: Vec::new(),
            files_read: Default::default(),
        }
    }

    pub fn warn(&mut self, loc: Option<&SourceLocation>, message: impl Into<String>) {
        self.warnings.push(SceneWarning { message: message.into(), location: loc.cloned() });
    }

    fn index_ids(&mut self, nodes: &'n [ChildNode]) -> SceneResult<()> {
        for n in nodes {
            match n {
                ChildNode::Object(o) => {
                    if let Some(id) = &o.id {
                        if let Some(prev) = self.ids.get(id.as_str()) {
                            return Err(SceneError::at(
                                ErrorKind::InvalidValue,
                                &o.loc,
                                format!(
                                    "id '{id}' is already used by the {} at line {}",
                                    prev.class.tag(),
                                    prev.loc.line
                                ),
                            ));
                        }
                        self.ids.insert(id.clone(), o);
                    }
                    self.index_ids(&o.children)?;
                }
                ChildNode::Ref { id, .. } => {
                    self.referenced.insert(id.clone());
                }
            }
        }
        Ok(())
    }

    /// Nested objects of `obj` with references resolved.
    pub fn children(&self, obj: &'n ObjectNode) -> SceneResult<Children<'n>> {
        let mut items = Vec::new();
        for c in &obj.children {
            let child = match c {
                ChildNode::Object(o) => Child { node: o, slot: o.slot.as_deref(), loc: &o.loc },
                ChildNode::Ref { id, slot, loc } => {
                    if let Some(start) = self.building.iter().position(|b| b == id) {
                        let cycle: Vec<&str> =
                            self.building[start..].iter().map(String::as_str).chain([id.as_str()]).collect();
                        return Err(SceneError::at(
                            ErrorKind::InvalidValue,
                            loc,
                            format!("reference cycle: {}", cycle.join(" → ")),
                        )
                        .with_hint("an object cannot contain itself, directly or through other references"));
                    }
                    let node = self.ids.get(id.as_str()).ok_or_else(|| {
                        SceneError::at(ErrorKind::Missing, loc, format!("no object has id '{id}'"))
                            .with_hint("references must name the id of an object declared in the scene")
                    })?;
                    Child { node, slot: slot.as_deref(), loc }
                }
            };
            items.push((child, Cell::new(false)));
        }
        Ok(Children { owner: obj, items })
    }

    /// Reports unread properties of an object.
    pub fn finish_props(&mut self, props: &Props) -> SceneResult<()> {
        props.finish(self.opts.lenient, &mut self.warnings)
    }

    /// Reports unused nested objects.
    pub fn finish_children(&mut self, c: &Children) -> SceneResult<()> {
        c.finish(self.opts.lenient, &mut self.warnings)
    }

    /// Resolves a file name of `obj` against its directory and the search paths.
    pub fn resolve(&self, obj: &ObjectNode, name: &str, loc: &SourceLocation) -> SceneResult<PathBuf> {
        let found = xml::resolve_file(&obj.dir, &self.search_paths, self.opts.file_root.as_deref(), name);
        if let Some(f) = &found {
            self.files_read.borrow_mut().push(f.clone());
        }
        found.ok_or_else(|| {
            let mut dirs: Vec<String> = std::iter::once(obj.dir.display().to_string())
                .chain(self.search_paths.iter().map(|p| p.display().to_string()))
                .collect();
            dirs.dedup();
            SceneError::at(ErrorKind::Missing, loc, format!("file '{name}' not found"))
                .with_hint(format!("looked in: {}", dirs.join(", ")))
        })
    }

    /// An unsupported plugin: an error, or with `--lenient` a warning (the caller substitutes).
    pub fn unsupported(&mut self, obj: &ObjectNode, supported: &str, hint: Option<&str>) -> SceneResult<()> {
        let msg = format!("{} plugin '{}' is not supported", obj.class.tag(), obj.plugin);
        if self.opts.lenient {
            self.warn(Some(&obj.plugin_loc), format!("{msg}; using a stand-in (--lenient)"));
            return Ok(());
        }
        let hint = match hint {
            Some(h) => format!(
                "{h}; supported {} plugins: {supported}; pass --lenient to render with a stand-in",
                obj.class.tag()
            ),
            None => {
                format!("supported {} plugins: {supported}; pass --lenient to render with a stand-in", obj.class.tag())
            }
        };
        Err(SceneError::at(ErrorKind::Unsupported, &obj.plugin_loc, msg).with_hint(hint))
    }

    /// The BSDF index for a shape's nested or referenced BSDF (shared by id).
    pub fn bsdf_index(&mut self, child: Child<'n>) -> SceneResult<u32> {
        if let Some(id) = &child.node.id {
            if let Some(&i) = self.bsdf_index.get(id) {
                return Ok(i);
            }
        }
        let b = self.bsdf_value(child.node)?;
        let i = self.bsdfs.len() as u32;
        self.bsdfs.push(b);
        if let Some(id) = &child.node.id {
            self.bsdf_index.insert(id.clone(), i);
        }
        Ok(i)
    }

    /// The medium index for a nested or referenced `<medium>` (shared by id).
    pub fn medium_index(&mut self, child: Child<'n>) -> SceneResult<u32> {
        if child.node.class != ObjectClass::Medium {
            return Err(SceneError::at(
                ErrorKind::InvalidValue,
                child.loc,
                format!("expected a <medium> here, not a <{}>", child.node.class.tag()),
            ));
        }
        if let Some(id) = &child.node.id {
            if let Some(&i) = self.medium_index.get(id) {
                return Ok(i);
            }
        }
        let m = media::build_medium(self, child.node)?;
        let i = self.media.len() as u32;
        self.media.push(m);
        if let Some(id) = &child.node.id {
            self.medium_index.insert(id.clone(), i);
        }
        Ok(i)
    }

    /// The one unnamed medium nested in (or referenced by) an object: a sensor's or an
    /// emitter's surroundings.
    pub fn surrounding_medium(&mut self, children: &Children<'n>) -> SceneResult<Option<u32>> {
        let media = children.take_class(ObjectClass::Medium);
        match media.as_slice() {
            [] => Ok(None),
            [c] => Ok(Some(self.medium_index(*c)?)),
            [_, second, ..] => {
                Err(SceneError::at(ErrorKind::InvalidValue, second.loc, "only one medium can surround it"))
            }
        }
    }

    /// A BSDF value (built once per id).
    pub fn bsdf_value(&mut self, node: &'n ObjectNode) -> SceneResult<Bsdf> {
        if let Some(id) = &node.id {
            if let Some(b) = self.bsdf_values.get(id) {
                return Ok(b.clone());
            }
        }
        let b = self.with_building(node, |s| bsdfs::build_bsdf(s, node))?;
        if let Some(id) = &node.id {
            self.bsdf_values.insert(id.clone(), b.clone());
        }
        Ok(b)
    }

    /// Runs `f` with `node`'s id on the stack of objects being built (for cycle detection).
    pub fn with_building<T>(
        &mut self,
        node: &ObjectNode,
        f: impl FnOnce(&mut Self) -> SceneResult<T>,
    ) -> SceneResult<T> {
        let pushed = node.id.as_ref().map(|id| self.building.push(id.clone())).is_some();
        let r = f(self);
        if pushed {
            self.building.pop();
        }
        r
    }

    /// A texture object (built once per id).
    pub fn texture_value(&mut self, node: &'n ObjectNode) -> SceneResult<Texture> {
        if let Some(id) = &node.id {
            if let Some(t) = self.textures.get(id) {
                return Ok(t.clone());
            }
        }
        let t = self.with_building(node, |s| textures::build_texture(s, node))?;
        if let Some(id) = &node.id {
            self.textures.insert(id.clone(), t.clone());
        }
        Ok(t)
    }

    /// The BSDF for shapes that have none, as in Mitsuba 3: diffuse with reflectance 0.5, or
    /// black for a shape that carries an area emitter (a light reflects nothing).
    pub fn default_bsdf(&mut self, emitter: bool) -> u32 {
        let (slot, reflectance) =
            if emitter { (&mut self.default_emitter_bsdf, 0.0) } else { (&mut self.default_bsdf, 0.5) };
        *slot.get_or_insert_with(|| {
            self.bsdfs.push(Bsdf::Diffuse(crate::bsdf::Diffuse {
                reflectance: Texture::Constant(crate::math::Rgb::splat(reflectance)),
            }));
            (self.bsdfs.len() - 1) as u32
        })
    }

    /// A `null` BSDF (for boundaries of media that have none).
    pub fn null_bsdf(&mut self) -> u32 {
        if let Some(i) = self.bsdfs.iter().position(|b| matches!(b, Bsdf::Null)) {
            return i as u32;
        }
        self.bsdfs.push(Bsdf::Null);
        (self.bsdfs.len() - 1) as u32
    }

    /// Builds everything; `source` and `files` (what parsing read) go into the result with the
    /// files the build reads.
    fn build_all(
        mut self,
        nodes: &'n [ChildNode],
        root_loc: &SourceLocation,
        source: Arc<crate::scene::error::SourceFile>,
        mut files: Vec<PathBuf>,
    ) -> SceneResult<LoadedScene> {
        let mut sensor: Option<Sensor> = None;
        let mut integrator: Option<&'n ObjectNode> = None;
        for n in nodes {
            let ChildNode::Object(o) = n else { continue };
            match o.class {
                ObjectClass::Shape => match o.plugin.as_str() {
                    "shapegroup" => instances::declare_group(&mut self, o)?,
                    "instance" => instances::build_instance(&mut self, o)?,
                    _ => shapes::build_shape(&mut self, o)?,
                },
                ObjectClass::Bsdf => {
                    if o.id.is_some() {
                        let _ = self.bsdf_value(o)?;
                    } else {
                        self.warn(Some(&o.loc), "a top-level <bsdf> without an id cannot be used by any shape");
                    }
                }
                ObjectClass::Texture => {
                    if o.id.is_some() {
                        let _ = self.texture_value(o)?;
                    } else {
                        self.warn(Some(&o.loc), "a top-level <texture> without an id cannot be used");
                    }
                }
                ObjectClass::Emitter => {
                    let referenced = o.id.as_ref().is_some_and(|id| self.referenced.contains(id));
                    if o.plugin == "area" {
                        if !referenced {
                            return Err(SceneError::at(
                                ErrorKind::Scene,
                                &o.loc,
                                "an area emitter must be attached to a shape",
                            )
                            .with_hint("nest it inside a <shape>, or give it an id and <ref> it from one"));
                        }
                    } else if let Some(e) = emitters::build_emitter(&mut self, o, None)? {
                        self.push_emitter(e);
                    }
                }
                ObjectClass::Sensor => {
                    if sensor.is_none() {
                        sensor = Some(sensor::build_sensor(&mut self, o)?);
                    } else {
                        self.warn(Some(&o.loc), "only the first sensor is rendered; this one is ignored");
                    }
                }
                ObjectClass::Integrator => {
                    if integrator.is_none() {
                        integrator = Some(o);
                    } else {
                        self.warn(Some(&o.loc), "only the first integrator is used; this one is ignored");
                    }
                }
                ObjectClass::Film | ObjectClass::Sampler | ObjectClass::RFilter => {
                    return Err(SceneError::at(
                        ErrorKind::Syntax,
                        &o.loc,
                        format!("<{}> belongs inside a <sensor>", o.class.tag()),
                    ));
                }
                ObjectClass::Medium => {
                    if o.id.is_some() {
                        let c = Child { node: o, slot: None, loc: &o.loc };
                        let _ = self.medium_index(c)?;
                    } else {
                        self.warn(Some(&o.loc), "a top-level <medium> without an id cannot be used by any shape");
                    }
                }
                ObjectClass::Phase | ObjectClass::Volume => {
                    if o.id.is_none() {
                        self.warn(
                            Some(&o.loc),
                            format!("a top-level <{}> without an id cannot be used", o.class.tag()),
                        );
                    }
                }
            }
        }
        let sensor = sensor.ok_or_else(|| {
            SceneError::at(ErrorKind::Scene, root_loc, "the scene has no <sensor>: there is nothing to render from")
                .with_hint("add e.g. <sensor type=\"perspective\"> with a <transform name=\"to_world\"> and a <film>")
        })?;
        if self.emitters.is_empty() {
            return Err(SceneError::at(
                ErrorKind::Scene,
                root_loc,
                "the scene has no emitters: the image would be black",
            )
            .with_hint(
                "add an <emitter type=\"area\"> to a shape, or a point, spot, directional, constant or envmap emitter",
            ));
        }
        // the integrator's parameters are read (and checked) by the integrator module, which may
        // still be told to use another plugin or other values
        let mut integrator = match integrator {
            Some(node) => IntegratorDesc::from_node(self.without_strict_normals(node)),
            None => IntegratorDesc::new("path"),
        };
        if let Some(plugin) = &self.opts.integrator {
            integrator.set_plugin(plugin);
        }
        for (k, v) in &self.opts.integrator_params {
            integrator.set_param(k, v)?;
        }
        // an instance is one primitive of the top level, whatever its group holds
        let primitives: u64 =
            self.shapes.iter().map(|s| s.primitive_count() as u64).sum::<u64>() + self.instances.len() as u64;
        let needed = crate::resources::bvh_memory_estimate(primitives) + self.mesh_bytes;
        if let Some(limit) = self.opts.max_memory.or_else(crate::resources::available_memory) {
            if needed > limit {
                return Err(SceneError::at(
                    ErrorKind::Scene,
                    root_loc,
                    format!(
                        "the scene's {primitives} primitives need about {} for meshes and BVH, more than {} ({})",
                        crate::resources::gib(needed),
                        if self.opts.max_memory.is_some() { "--max-memory" } else { "the memory available" },
                        crate::resources::gib(limit)
                    ),
                ));
            }
        }
        textures::bind_mesh_attributes(&self)?;
        let warnings = std::mem::take(&mut self.warnings);
        let instancing = crate::accel::Instancing { groups: self.groups, instances: self.instances };
        let mut scene = Scene::with_instancing(self.shapes, self.bsdfs, self.emitters, &instancing);
        // every emitter went in by `push_emitter`, so these lists run beside `emitters`
        scene.set_media(self.media, self.emitter_media);
        scene.set_emitter_motion(self.emitter_motion);
        scene.set_emitter_sampling_weights(&self.emitter_weights);
        scene.set_spectral(self.opts.spectral);
        let mut sensor = sensor;
        let shutter = sensor.camera.shutter;
        sensor.motion_blur = shutter.close > shutter.open && (scene.has_motion() || sensor.camera.motion.is_some());
        files.append(&mut self.files_read.take());
        let mut seen = HashSet::new();
        files.retain(|f| seen.insert(f.clone()));
        Ok(LoadedScene { scene, sensor, integrator, warnings, source, files })
    }
}

impl Builder<'_> {
    /// Mitsuba 0.6's `strictNormals` on integrators (and nested integrators), accepted and
    /// dropped, with a note when true: Caustica treats shading normals one way whatever it says.
    fn without_strict_normals(&mut self, node: &ObjectNode) -> ObjectNode {
        let mut node = node.clone();
        let mut notes = Vec::new();
        fn strip(n: &mut ObjectNode, notes: &mut Vec<SourceLocation>) {
            n.props.retain(|p| {
                if p.name != "strict_normals" {
                    return true;
                }
                if p.value == super::nodes::Value::Boolean(true) {
                    notes.push(p.loc.clone());
                }
                !matches!(p.value, super::nodes::Value::Boolean(_))
            });
            for c in &mut n.children {
                if let ChildNode::Object(o) = c {
                    strip(o, notes);
                }
            }
        }
        strip(&mut node, &mut notes);
        for loc in notes {
            self.warn(Some(&loc), "'strict_normals' is accepted but changes nothing: Caustica handles shading normals one way whatever it says");
        }
        node
    }
}

pub use registry::supported_plugins;

#[cfg(test)]
mod tests;
