//! Stage one of loading: XML text → a tree of plain [`Element`]s that remember their source
//! positions, with `<include>` spliced in, `<default>` and `-D` parameters substituted into
//! `$name` references, and `<path>` search paths collected.
//!
//! Limits keep hostile input cheap: at most [`MAX_INCLUDE_DEPTH`] nested includes (cycles are
//! reported), [`MAX_ELEMENT_DEPTH`] nested elements and [`MAX_NODES`] XML nodes per file.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::error::{ErrorKind, SceneError, SceneResult, SceneWarning, SourceFile, SourceLocation};

/// Deepest `<include>` nesting accepted.
pub const MAX_INCLUDE_DEPTH: usize = 16;
/// Deepest element nesting accepted.
pub const MAX_ELEMENT_DEPTH: usize = 64;
/// Most XML nodes parsed from one file.
pub const MAX_NODES: u32 = 20_000_000;

/// An attribute after parameter substitution.
#[derive(Clone, Debug)]
pub struct Attr {
    pub name: String,
    pub value: String,
    /// Where the value is in the file.
    pub loc: SourceLocation,
}

/// A plain XML element.
#[derive(Clone, Debug)]
pub struct Element {
    pub tag: String,
    pub attrs: Vec<Attr>,
    pub children: Vec<Element>,
    pub loc: SourceLocation,
    /// Directory of the file the element came from: relative file names resolve against it.
    pub dir: Arc<PathBuf>,
}

impl Element {
    /// The attribute `name`, if present.
    pub fn attr(&self, name: &str) -> Option<&Attr> {
        self.attrs.iter().find(|a| a.name == name)
    }
}

/// The parsed scene file: its root `<scene>` element with includes expanded.
pub struct ParsedScene {
    pub root: Element,
    /// Directories to search for files, in order (the scene's own directory first).
    pub search_paths: Vec<PathBuf>,
    /// Mitsuba file format version from the root's `version` attribute (major, minor).
    pub version: (u32, u32),
    pub warnings: Vec<SceneWarning>,
    /// The files the text was read from: the scene file, then each `<include>`d one.
    pub files: Vec<PathBuf>,
    /// The scene file's own text.
    pub source: Arc<SourceFile>,
}

struct Parser {
    /// Where absolute file names are looked up (see [`resolve_file`]).
    root: Option<PathBuf>,
    files: Vec<PathBuf>,
    /// Parameter values: from `-D` first, then `<default>` in document order.
    params: HashMap<String, String>,
    cli: Vec<String>,
    search_paths: Vec<PathBuf>,
    include_stack: Vec<PathBuf>,
    warnings: Vec<SceneWarning>,
    used_params: std::collections::HashSet<String>,
}

/// Parses the scene file at `path`, with `-D name=value` overrides; absolute file names are
/// looked up under `root` when it is given ([`resolve_file`]).
pub fn parse_file(path: &Path, params: &[(String, String)], root: Option<&Path>) -> SceneResult<ParsedScene> {
    let text = read_text(path, None)?;
    parse_text(path, text, params, root)
}

/// Parses scene text as if read from `path` (relative references resolve against its
/// directory).
pub fn parse_text(
    path: &Path,
    text: String,
    params: &[(String, String)],
    root: Option<&Path>,
) -> SceneResult<ParsedScene> {
    let mut p = Parser {
        root: root.map(Path::to_path_buf),
        files: vec![path.to_path_buf()],
        params: params.iter().cloned().collect(),
        cli: params.iter().map(|(k, _)| k.clone()).collect(),
        search_paths: Vec::new(),
        include_stack: Vec::new(),
        warnings: Vec::new(),
        used_params: Default::default(),
    };
    let dir = path.parent().map(|d| d.to_path_buf()).unwrap_or_default();
    p.search_paths.push(dir);
    let file = Arc::new(SourceFile { path: path.to_path_buf(), text });
    p.include_stack.push(canonical(path));
    let (root, version) = p.parse_root(&file)?;
    for name in &p.cli {
        if !p.used_params.contains(name) {
            p.warnings.push(SceneWarning {
                message: format!("parameter '{name}' given with -D is not used by the scene"),
                location: None,
            });
        }
    }
    Ok(ParsedScene { root, search_paths: p.search_paths, version, warnings: p.warnings, files: p.files, source: file })
}

fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

fn read_text(path: &Path, at: Option<&SourceLocation>) -> SceneResult<String> {
    let err = |m: String| match at {
        Some(l) => SceneError::at(ErrorKind::Io, l, m),
        None => SceneError::general(ErrorKind::Io, m),
    };
    let bytes = std::fs::read(path).map_err(|e| err(format!("cannot read '{}': {e}", path.display())))?;
    String::from_utf8(bytes)
        .map_err(|_| err(format!("'{}' is not UTF-8 text (is it really a scene file?)", path.display())))
}

/// Location of a roxmltree error position (1-based row and column).
fn location_of_pos(file: &Arc<SourceFile>, row: u32, col: u32) -> SourceLocation {
    let mut offset = 0usize;
    for (i, line) in file.text.split_inclusive('\n').enumerate() {
        if i + 1 == row as usize {
            offset += line.char_indices().nth(col.saturating_sub(1) as usize).map(|(b, _)| b).unwrap_or(line.len());
            break;
        }
        offset += line.len();
    }
    SourceLocation::new(file, offset, offset)
}

impl Parser {
    fn parse_root(&mut self, file: &Arc<SourceFile>) -> SceneResult<(Element, (u32, u32))> {
        let opts = roxmltree::ParsingOptions { allow_dtd: false, nodes_limit: MAX_NODES, ..Default::default() };
        let doc = roxmltree::Document::parse_with_options(&file.text, opts).map_err(|e| {
            let pos = e.pos();
            SceneError::at(ErrorKind::Syntax, &location_of_pos(file, pos.row, pos.col), format!("malformed XML: {e}"))
        })?;
        let root = doc.root_element();
        let loc = SourceLocation::new(file, root.range().start, root.range().start + 1 + root.tag_name().name().len());
        if root.tag_name().name() != "scene" {
            return Err(SceneError::at(
                ErrorKind::Syntax,
                &loc,
                format!("the root element is <{}>, but a scene file's root must be <scene>", root.tag_name().name()),
            ));
        }
        let version = match root.attribute("version") {
            None => (3, 0),
            Some(v) => parse_version(v).ok_or_else(|| {
                let a = root.attribute_node("version").expect("attribute exists");
                SceneError::at(
                    ErrorKind::InvalidValue,
                    &SourceLocation::new(file, a.range_value().start, a.range_value().end),
                    format!("bad version '{v}' (expected e.g. \"3.0.0\")"),
                )
            })?,
        };
        let dir = Arc::new(file.path.parent().map(|d| d.to_path_buf()).unwrap_or_default());
        let mut children = Vec::new();
        self.expand_children(file, &dir, root, &mut children)?;
        let el = Element { tag: "scene".into(), attrs: Vec::new(), children, loc, dir };
        Ok((el, version))
    }

    /// Converts the children of `node` (a `<scene>`), handling defaults, includes and paths.
    fn expand_children(
        &mut self,
        file: &Arc<SourceFile>,
        dir: &Arc<PathBuf>,
        node: roxmltree::Node,
        out: &mut Vec<Element>,
    ) -> SceneResult<()> {
        // defaults first, so that they apply to the whole file
        for c in node.children().filter(|c| c.is_element() && c.tag_name().name() == "default") {
            let name = required_attr(file, c, "name")?;
            let value = required_attr(file, c, "value")?;
            self.params.entry(name.0.to_string()).or_insert_with(|| value.0.to_string());
        }
        for c in node.children() {
            if !c.is_element() {
                continue;
            }
            match c.tag_name().name() {
                "default" => {}
                "include" => {
                    let (name, loc) = required_attr(file, c, "filename")?;
                    let name = self.substitute(name, &loc)?;
                    let path = self.resolve(dir, &name).ok_or_else(|| {
                        SceneError::at(ErrorKind::Missing, &loc, format!("included file '{name}' not found"))
                            .with_hint(format!("looked in {}", self.describe_search_paths(dir)))
                    })?;
                    let canon = canonical(&path);
                    if self.include_stack.contains(&canon) {
                        return Err(SceneError::at(
                            ErrorKind::Scene,
                            &loc,
                            format!("'{name}' includes itself (an include loop)"),
                        ));
                    }
                    if self.include_stack.len() > MAX_INCLUDE_DEPTH {
                        return Err(SceneError::at(
                            ErrorKind::Scene,
                            &loc,
                            format!("includes nest deeper than {MAX_INCLUDE_DEPTH} levels"),
                        ));
                    }
                    let text = read_text(&path, Some(&loc))?;
                    let inc = Arc::new(SourceFile { path: path.clone(), text });
                    self.include_stack.push(canon);
                    let opts =
                        roxmltree::ParsingOptions { allow_dtd: false, nodes_limit: MAX_NODES, ..Default::default() };
                    let doc = roxmltree::Document::parse_with_options(&inc.text, opts).map_err(|e| {
                        let pos = e.pos();
                        SceneError::at(
                            ErrorKind::Syntax,
                            &location_of_pos(&inc, pos.row, pos.col),
                            format!("malformed XML: {e}"),
                        )
                    })?;
                    let r = doc.root_element();
                    if r.tag_name().name() != "scene" {
                        let l = SourceLocation::new(&inc, r.range().start, r.range().start + 1);
                        return Err(SceneError::at(
                            ErrorKind::Syntax,
                            &l,
                            "an included file's root element must be <scene>",
                        ));
                    }
                    let inc_dir = Arc::new(path.parent().map(|d| d.to_path_buf()).unwrap_or_default());
                    self.expand_children(&inc, &inc_dir, r, out)?;
                    self.include_stack.pop();
                }
                "path" => {
                    let (value, loc) = required_attr(file, c, "value")?;
                    let value = self.substitute(value, &loc)?;
                    let p = match &self.root {
                        Some(root) if Path::new(&value).is_absolute() => under_root(root, Path::new(&value)),
                        _ => dir.join(value),
                    };
                    if !p.is_dir() {
                        self.warnings.push(SceneWarning {
                            message: format!("search path '{}' is not a directory", p.display()),
                            location: Some(loc),
                        });
                    }
                    self.search_paths.push(p);
                }
                _ => out.push(self.element(file, dir, c, 1)?),
            }
        }
        Ok(())
    }

    fn element(
        &mut self,
        file: &Arc<SourceFile>,
        dir: &Arc<PathBuf>,
        node: roxmltree::Node,
        depth: usize,
    ) -> SceneResult<Element> {
        let start = node.range().start;
        let tag_raw = node.tag_name().name();
        let loc = SourceLocation::new(file, start, start + 1 + tag_raw.len());
        if depth > MAX_ELEMENT_DEPTH {
            return Err(SceneError::at(
                ErrorKind::Scene,
                &loc,
                format!("elements nest deeper than {MAX_ELEMENT_DEPTH} levels"),
            ));
        }
        // Mitsuba 0.6 spelled some tags in camel case
        let tag = match tag_raw {
            "lookAt" => "lookat".to_string(),
            t => t.to_string(),
        };
        if matches!(tag.as_str(), "include" | "default" | "path") {
            return Err(SceneError::at(
                ErrorKind::Syntax,
                &loc,
                format!("<{tag}> is only allowed directly inside <scene>"),
            ));
        }
        let mut attrs = Vec::new();
        for a in node.attributes() {
            let r = a.range_value();
            let aloc = SourceLocation::new(file, r.start, r.end);
            let mut value = self.substitute(a.value(), &aloc)?;
            // a spectrum file is read by its element's own path: an absolute one is under the
            // root as every other absolute file name is
            if let (Some(root), "spectrum", "filename") = (&self.root, tag.as_str(), a.name()) {
                if Path::new(&value).is_absolute() {
                    value = under_root(root, Path::new(&value)).to_string_lossy().into_owned();
                }
            }
            attrs.push(Attr { name: a.name().to_string(), value, loc: aloc });
        }
        let mut children = Vec::new();
        for c in node.children() {
            if c.is_element() {
                children.push(self.element(file, dir, c, depth + 1)?);
            } else if c.is_text() && !c.text().unwrap_or("").trim().is_empty() {
                let r = c.range();
                return Err(SceneError::at(
                    ErrorKind::Syntax,
                    &SourceLocation::new(file, r.start, r.end),
                    format!("unexpected text inside <{tag}>"),
                ));
            }
        }
        Ok(Element { tag, attrs, children, loc, dir: dir.clone() })
    }

    /// Replaces each `$name` by the parameter's value.
    fn substitute(&mut self, s: &str, loc: &SourceLocation) -> SceneResult<String> {
        if !s.contains('$') {
            return Ok(s.to_string());
        }
        let mut out = String::with_capacity(s.len());
        let mut rest = s;
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let after = &rest[i + 1..];
            let len = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
            let name = &after[..len];
            if name.is_empty() {
                out.push('$');
                rest = after;
                continue;
            }
            match self.params.get(name) {
                Some(v) => {
                    out.push_str(v);
                    self.used_params.insert(name.to_string());
                }
                None => {
                    return Err(SceneError::at(ErrorKind::Missing, loc, format!("undefined parameter '${name}'"))
                        .with_hint(format!(
                            "declare it with <default name=\"{name}\" value=\"...\"/> or pass -D {name}=VALUE"
                        )));
                }
            }
            rest = &after[len..];
        }
        out.push_str(rest);
        Ok(out)
    }

    fn resolve(&mut self, dir: &Path, name: &str) -> Option<PathBuf> {
        let found = resolve_file(dir, &self.search_paths, self.root.as_deref(), name);
        self.files.extend(found.clone());
        found
    }

    fn describe_search_paths(&self, dir: &Path) -> String {
        let mut v = vec![dir.display().to_string()];
        v.extend(self.search_paths.iter().map(|p| p.display().to_string()));
        v.dedup();
        v.join(", ")
    }
}

/// Finds `name` relative to `dir`, then in each search path. Absolute names are used as given,
/// or under `root` when it is set ([`under_root`]).
pub fn resolve_file(dir: &Path, search_paths: &[PathBuf], root: Option<&Path>, name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_absolute() {
        let p = match root {
            Some(root) => under_root(root, p),
            None => p.to_path_buf(),
        };
        return p.is_file().then_some(p);
    }
    std::iter::once(dir.to_path_buf()).chain(search_paths.iter().cloned()).map(|d| d.join(p)).find(|c| c.is_file())
}

/// The absolute path `p` inside the folder `root`: `root/p` (a machine that was sent a scene's
/// files keeps them there under their original absolute paths).
pub fn under_root(root: &Path, p: &Path) -> PathBuf {
    let mut out = root.to_path_buf();
    out.extend(
        p.components().filter(|c| !matches!(c, std::path::Component::RootDir | std::path::Component::Prefix(_))),
    );
    out
}

fn required_attr<'a>(
    file: &Arc<SourceFile>,
    node: roxmltree::Node<'a, 'a>,
    name: &str,
) -> SceneResult<(&'a str, SourceLocation)> {
    match node.attribute_node(name) {
        Some(a) => Ok((a.value(), SourceLocation::new(file, a.range_value().start, a.range_value().end))),
        None => {
            let start = node.range().start;
            Err(SceneError::at(
                ErrorKind::Syntax,
                &SourceLocation::new(file, start, start + 1 + node.tag_name().name().len()),
                format!("<{}> needs a '{name}' attribute", node.tag_name().name()),
            ))
        }
    }
}

fn parse_version(v: &str) -> Option<(u32, u32)> {
    let mut it = v.trim().split('.');
    let major = it.next()?.parse().ok()?;
    let minor = it.next().map(|m| m.parse().ok()).unwrap_or(Some(0))?;
    Some((major, minor))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str, params: &[(&str, &str)]) -> SceneResult<ParsedScene> {
        let params: Vec<(String, String)> = params.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect();
        parse_text(Path::new("/tmp/test.xml"), text.to_string(), &params, None)
    }

    #[test]
    fn parameters_substitute_longest_names() {
        let s = parse(
            r#"<scene version="3.0.0"><default name="res" value="64"/><default name="resx" value="32"/>
               <film type="hdrfilm"><integer name="w" value="$resx"/><integer name="h" value="$res"/></film></scene>"#,
            &[("res", "128")],
        )
        .unwrap();
        let film = &s.root.children[0];
        assert_eq!(film.children[0].attr("value").unwrap().value, "32");
        assert_eq!(film.children[1].attr("value").unwrap().value, "128");
    }

    #[test]
    fn undefined_parameter_is_located() {
        let e = parse("<scene>\n  <integer name=\"a\" value=\"$nope\"/>\n</scene>", &[]).err().unwrap();
        assert_eq!(e.kind, ErrorKind::Missing);
        let l = e.location.unwrap();
        assert_eq!((l.line, l.col), (2, 28));
        assert!(e.message.contains("$nope"));
    }

    #[test]
    fn malformed_xml_is_located() {
        let e = parse("<scene>\n<shape type=\"cube\">\n</scene>", &[]).err().unwrap();
        assert_eq!(e.kind, ErrorKind::Syntax);
        assert_eq!(e.location.unwrap().line, 3);
        let e = parse("<sceen/>", &[]).err().unwrap();
        assert!(e.message.contains("<scene>"));
    }
}
