//! Mitsuba 3 XML scene files -> a tree of [`Object`]s.
//!
//! Follows Mitsuba 3's scene format ("Scene file format" in its documentation, and its
//! parser): objects (`<bsdf type=...>`, ...) with properties (`<float name value>`, ...),
//! `<default>` parameters and `$name` substitution in any attribute, `id`s and `<ref>`s,
//! `<include>`, and `<transform>` built from elementary operations. Files of `version` < 2
//! have their property names upgraded from camelCase to snake_case, as Mitsuba 3 does.

mod transform;
mod values;

use crate::source::{base_dir, resolve, FileSource, FsSource};
use crate::{Loc, Object, ObjectKind, Properties, SceneError, Value};
use glam::{DMat4, DVec3};
use roxmltree::{Document, Node};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Reads the scene file at `path` from the file system, with `-D name=value` overrides.
///
/// Every `defines` name must be the name of a `<default>` of the scene, otherwise the result
/// is [`SceneError::UnusedDefine`] (as in Mitsuba).
pub fn load_file(path: &Path, defines: &[(String, String)]) -> Result<Object, SceneError> {
    let text = read_text(&FsSource, path)?;
    load_str(&text, path, defines, &FsSource)
}

/// Parses the scene `xml`, which was read from `path` (used in messages and to resolve
/// relative names); `<include>`d files are read through `source`.
pub fn load_str(
    xml: &str,
    path: &Path,
    defines: &[(String, String)],
    source: &dyn FileSource,
) -> Result<Object, SceneError> {
    let mut parser = Parser {
        source,
        params: defines.iter().cloned().collect(),
        defaults: HashSet::new(),
        ids: HashMap::new(),
        include_stack: vec![path.to_path_buf()],
    };
    let file = Arc::new(path.to_path_buf());
    let doc = parse_document(xml, &file)?;
    let root = doc.root_element();
    let loc = loc_of(&doc, &file, root);
    if root.tag_name().name() != "scene" {
        return Err(syntax(
            loc,
            format!(
                "the root element must be <scene>, found <{}>",
                root.tag_name().name()
            ),
        ));
    }
    let ctx = FileCtx {
        doc: &doc,
        file,
        old: parse_version(root, &loc, true)?.unwrap_or(false),
    };
    let mut scene = new_object(ObjectKind::Scene, "scene".into(), None, loc);
    parser.attrs(&ctx, root, &["version"])?;
    parser.parse_children(&ctx, root, &mut scene)?;
    for (name, _) in defines {
        if !parser.defaults.contains(name) {
            return Err(SceneError::UnusedDefine { name: name.clone() });
        }
    }
    Ok(scene)
}

fn read_text(source: &dyn FileSource, path: &Path) -> Result<String, SceneError> {
    String::from_utf8(source.read(path)?).map_err(|e| SceneError::Io {
        path: path.to_path_buf(),
        error: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
    })
}

fn parse_document<'a>(xml: &'a str, file: &Arc<PathBuf>) -> Result<Document<'a>, SceneError> {
    Document::parse(xml).map_err(|e| {
        syntax(
            Loc {
                file: file.clone(),
                line: e.pos().row,
            },
            // roxmltree quotes the offending character as is: a newline would break the
            // one-line message.
            format!("malformed XML: {}", one_line(&e.to_string())),
        )
    })
}

/// `text` with its line breaks and tabs written as `\n`, `\r`, `\t`.
fn one_line(text: &str) -> String {
    text.replace('\n', "\\n")
        .replace('\r', "\\r")
        .replace('\t', "\\t")
}

/// `Some(true)` for a file older than version 2, `None` when the attribute is absent and
/// not `required`.
fn parse_version(root: Node, loc: &Loc, required: bool) -> Result<Option<bool>, SceneError> {
    let Some(text) = root.attribute("version") else {
        return if required {
            Err(syntax(
                loc.clone(),
                "<scene> is missing the required attribute 'version' (e.g. version=\"3.0.0\")",
            ))
        } else {
            Ok(None)
        };
    };
    let major = text
        .trim()
        .split('.')
        .next()
        .and_then(|m| m.parse::<u32>().ok())
        .ok_or_else(|| {
            syntax(
                loc.clone(),
                format!("bad version '{text}': expected \"major.minor.patch\""),
            )
        })?;
    Ok(Some(major < 2))
}

fn loc_of(doc: &Document, file: &Arc<PathBuf>, node: Node) -> Loc {
    Loc {
        file: file.clone(),
        line: doc.text_pos_at(node.range().start).row,
    }
}

fn syntax(loc: Loc, message: impl Into<String>) -> SceneError {
    SceneError::Syntax {
        loc,
        message: message.into(),
    }
}

fn new_object(kind: ObjectKind, plugin: String, id: Option<String>, loc: Loc) -> Object {
    Object {
        kind,
        plugin,
        id,
        props: Properties::default(),
        children: Vec::new(),
        loc,
    }
}

fn object_kind(tag: &str) -> Option<ObjectKind> {
    Some(match tag {
        "bsdf" => ObjectKind::Bsdf,
        "shape" => ObjectKind::Shape,
        "emitter" => ObjectKind::Emitter,
        "texture" => ObjectKind::Texture,
        "sensor" => ObjectKind::Sensor,
        "film" => ObjectKind::Film,
        "rfilter" => ObjectKind::ReconstructionFilter,
        "sampler" => ObjectKind::Sampler,
        "integrator" => ObjectKind::Integrator,
        "medium" => ObjectKind::Medium,
        _ => return None,
    })
}

/// One file being parsed.
struct FileCtx<'d, 'x> {
    doc: &'d Document<'x>,
    file: Arc<PathBuf>,
    /// Version < 2: property names are upgraded to snake_case.
    old: bool,
}

impl FileCtx<'_, '_> {
    fn loc(&self, node: Node) -> Loc {
        loc_of(self.doc, &self.file, node)
    }
}

/// The attributes of one element, after substitution, checked against the allowed names.
struct Attrs {
    tag: String,
    loc: Loc,
    values: Vec<(String, String)>,
}

impl Attrs {
    fn get(&self, name: &str) -> Option<&str> {
        self.values
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    fn required(&self, name: &str) -> Result<&str, SceneError> {
        self.get(name).ok_or_else(|| {
            syntax(
                self.loc.clone(),
                format!("<{}> is missing the required attribute '{name}'", self.tag),
            )
        })
    }
}

/// The parser state shared by a scene file and everything it includes.
struct Parser<'s> {
    source: &'s dyn FileSource,
    /// `-D` values, then `<default>` values not overridden.
    params: HashMap<String, String>,
    /// Names declared by a `<default>`.
    defaults: HashSet<String>,
    /// Objects by id (each knows where it was defined).
    ids: HashMap<String, Arc<Object>>,
    /// Files being read, outermost first, to report include cycles.
    include_stack: Vec<PathBuf>,
}

impl Parser<'_> {
    /// The attributes of `node` after `$name` substitution; any name outside `allowed` is an
    /// error. For old files, `name` attributes are upgraded to snake_case.
    fn attrs(&self, ctx: &FileCtx, node: Node, allowed: &[&str]) -> Result<Attrs, SceneError> {
        let tag = node.tag_name().name().to_string();
        let loc = ctx.loc(node);
        let mut values = Vec::new();
        for attr in node.attributes() {
            if !allowed.contains(&attr.name()) {
                return Err(syntax(
                    loc,
                    format!(
                        "unexpected attribute '{}' in <{tag}> (allowed: {})",
                        attr.name(),
                        allowed.join(", ")
                    ),
                ));
            }
            let mut value = values::substitute(attr.value(), &self.params).map_err(|name| {
                syntax(
                    loc.clone(),
                    format!("undefined parameter ${name} (declare it with <default name=\"{name}\" value=...> before its first use)"),
                )
            })?;
            if ctx.old && attr.name() == "name" && tag != "default" {
                value = values::to_snake_case(&value);
            }
            values.push((attr.name().to_string(), value));
        }
        Ok(Attrs { tag, loc, values })
    }

    fn parse_children(
        &mut self,
        ctx: &FileCtx,
        node: Node,
        parent: &mut Object,
    ) -> Result<(), SceneError> {
        for child in node.children().filter(|n| n.is_element()) {
            self.parse_child(ctx, child, parent)?;
        }
        Ok(())
    }

    /// One element inside an object: a nested object, a reference, a property or a directive.
    fn parse_child(
        &mut self,
        ctx: &FileCtx,
        node: Node,
        parent: &mut Object,
    ) -> Result<(), SceneError> {
        let tag = node.tag_name().name();
        if let Some(kind) = object_kind(tag) {
            let (name, object) = self.parse_object(ctx, node, kind)?;
            return add_nested(parent, name, object, ctx.loc(node));
        }
        match tag {
            "ref" => {
                let a = self.attrs(ctx, node, &["id", "name"])?;
                let id = a.required("id")?;
                let object = self.ids.get(id).cloned().ok_or_else(|| {
                    syntax(
                        a.loc.clone(),
                        format!("<ref> to unknown id '{id}' (an id must be defined before it is referenced)"),
                    )
                })?;
                add_nested(parent, a.get("name").map(str::to_string), object, a.loc)
            }
            "default" => self.parse_default(ctx, node),
            "alias" => {
                let a = self.attrs(ctx, node, &["id", "as"])?;
                let id = a.required("id")?;
                let object = self.ids.get(id).cloned().ok_or_else(|| {
                    syntax(a.loc.clone(), format!("<alias> of unknown id '{id}'"))
                })?;
                self.register(a.required("as")?, object, &a.loc)
            }
            "include" => self.parse_include(ctx, node, parent),
            _ => {
                let (name, value, loc) = self.parse_property(ctx, node, &parent.plugin)?;
                add_property(parent, name, value, loc)
            }
        }
    }

    fn parse_object(
        &mut self,
        ctx: &FileCtx,
        node: Node,
        kind: ObjectKind,
    ) -> Result<(Option<String>, Arc<Object>), SceneError> {
        let a = self.attrs(ctx, node, &["type", "id", "name"])?;
        let plugin = a.required("type")?.to_string();
        let id = a.get("id").map(str::to_string);
        let mut object = new_object(kind, plugin, id.clone(), a.loc.clone());
        self.parse_children(ctx, node, &mut object)?;
        let object = Arc::new(object);
        if let Some(id) = id {
            self.register(&id, object.clone(), &a.loc)?;
        }
        Ok((a.get("name").map(str::to_string), object))
    }

    fn register(&mut self, id: &str, object: Arc<Object>, loc: &Loc) -> Result<(), SceneError> {
        if let Some(first) = self.ids.get(id) {
            return Err(syntax(
                loc.clone(),
                format!("duplicate id '{id}' (first defined at {})", first.loc),
            ));
        }
        self.ids.insert(id.to_string(), object);
        Ok(())
    }

    /// `<default name value>`: sets the parameter unless a `-D` (or an earlier default) did.
    fn parse_default(&mut self, ctx: &FileCtx, node: Node) -> Result<(), SceneError> {
        let a = self.attrs(ctx, node, &["name", "value"])?;
        let name = a.required("name")?.to_string();
        let value = a.required("value")?.to_string();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(syntax(
                a.loc,
                format!("<default> name '{name}' must consist of letters, digits and '_'"),
            ));
        }
        self.params.entry(name.clone()).or_insert(value);
        self.defaults.insert(name);
        Ok(())
    }

    /// `<include filename>`: the children of the included `<scene>` (or its root object)
    /// are added to `parent`, as if written in place.
    fn parse_include(
        &mut self,
        ctx: &FileCtx,
        node: Node,
        parent: &mut Object,
    ) -> Result<(), SceneError> {
        let a = self.attrs(ctx, node, &["filename"])?;
        let path = resolve(base_dir(&ctx.file), a.required("filename")?);
        if self.include_stack.contains(&path) {
            return Err(syntax(
                a.loc,
                format!("include cycle: {} includes itself", path.display()),
            ));
        }
        let text = read_text(self.source, &path).map_err(|e| {
            syntax(
                a.loc.clone(),
                format!("cannot read included file {}: {e}", path.display()),
            )
        })?;
        let file = Arc::new(path.clone());
        let doc = parse_document(&text, &file)?;
        let root = doc.root_element();
        let loc = loc_of(&doc, &file, root);
        let is_scene = root.tag_name().name() == "scene";
        let old = match is_scene {
            true => parse_version(root, &loc, false)?.unwrap_or(ctx.old),
            false => ctx.old,
        };
        let inner = FileCtx {
            doc: &doc,
            file,
            old,
        };
        self.include_stack.push(path);
        let result = if is_scene {
            self.attrs(&inner, root, &["version"])
                .and_then(|_| self.parse_children(&inner, root, parent))
        } else {
            self.parse_child(&inner, root, parent)
        };
        self.include_stack.pop();
        result
    }

    /// A property element: `(name, value, location)`.
    fn parse_property(
        &self,
        ctx: &FileCtx,
        node: Node,
        plugin: &str,
    ) -> Result<(String, Value, Loc), SceneError> {
        let tag = node.tag_name().name();
        let allowed: &[&str] = match tag {
            "float" | "integer" | "boolean" | "string" | "rgb" => &["name", "value"],
            "spectrum" => &["name", "value", "filename"],
            "point" | "vector" => &["name", "value", "x", "y", "z"],
            "transform" => &["name"],
            _ => {
                return Err(syntax(
                    ctx.loc(node),
                    format!(
                        "unknown tag <{tag}> (expected an object such as <bsdf> or <shape>, a \
                         property such as <float> or <rgb>, <ref>, <default> or <include>)"
                    ),
                ))
            }
        };
        let a = self.attrs(ctx, node, allowed)?;
        if tag != "transform" {
            if let Some(inner) = node.children().find(|n| n.is_element()) {
                return Err(syntax(
                    ctx.loc(inner),
                    format!(
                        "<{tag}> cannot contain elements, found <{}>",
                        inner.tag_name().name()
                    ),
                ));
            }
        }
        let name = a.required("name")?.to_string();
        let bad = |message: String| SceneError::Property {
            loc: a.loc.clone(),
            plugin: plugin.to_string(),
            name: name.clone(),
            message,
        };
        let value = match tag {
            "float" => Value::Float(values::float(a.required("value")?).map_err(bad)?),
            "integer" => Value::Integer(values::integer(a.required("value")?).map_err(bad)?),
            "boolean" => Value::Bool(values::boolean(a.required("value")?).map_err(bad)?),
            "string" => Value::String(a.required("value")?.to_string()),
            "rgb" => Value::Rgb(to_f32(
                values::scalar_or_vec3(a.required("value")?).map_err(bad)?,
            )),
            "spectrum" => Value::Rgb(spectrum(&a).map_err(bad)?),
            "point" | "vector" => Value::Vector(point(&a).map_err(bad)?),
            _ => Value::Transform(self.parse_transform(ctx, node, &bad)?.as_mat4()),
        };
        Ok((name, value, a.loc))
    }

    /// The product of a `<transform>`'s operations; each one is left-multiplied onto the
    /// product of those before it, as in Mitsuba.
    fn parse_transform(
        &self,
        ctx: &FileCtx,
        node: Node,
        bad: &dyn Fn(String) -> SceneError,
    ) -> Result<DMat4, SceneError> {
        let mut m = DMat4::IDENTITY;
        for op in node.children().filter(|n| n.is_element()) {
            let op_tag = match op.tag_name().name() {
                "lookAt" if ctx.old => "lookat",
                t => t,
            };
            let allowed: &[&str] = match op_tag {
                "translate" | "scale" => &["value", "x", "y", "z"],
                "rotate" => &["value", "x", "y", "z", "angle"],
                "matrix" => &["value"],
                "lookat" => &["origin", "target", "up"],
                other => {
                    return Err(syntax(
                        ctx.loc(op),
                        format!(
                            "unexpected <{other}> inside <transform> (expected translate, \
                             rotate, scale, matrix or lookat)"
                        ),
                    ))
                }
            };
            let a = self.attrs(ctx, op, allowed)?;
            let at = |message: String| bad(format!("<{op_tag}> at line {}: {message}", a.loc.line));
            m = transform_op(op_tag, &a).map_err(at)? * m;
        }
        Ok(m)
    }
}

/// One elementary transform from its attributes.
fn transform_op(tag: &str, a: &Attrs) -> Result<DMat4, String> {
    match tag {
        "translate" => Ok(transform::translate(xyz(a, 0.0, false)?)),
        "scale" => Ok(transform::scale(xyz(a, 1.0, true)?)),
        "rotate" => {
            let angle = values::float(a.get("angle").ok_or("missing attribute 'angle'")?)?;
            transform::rotate(xyz(a, 0.0, false)?, angle)
                .ok_or_else(|| "the rotation axis is zero".to_string())
        }
        "matrix" => {
            let v = values::floats(a.get("value").ok_or("missing attribute 'value'")?)?;
            transform::from_rows(&v)
                .ok_or_else(|| format!("expected 16 (or 9) values, found {}", v.len()))
        }
        _ => {
            let vector = |name: &str| -> Result<DVec3, String> {
                let text = a.get(name).ok_or(format!("missing attribute '{name}'"))?;
                Ok(DVec3::from_array(values::vec3(text)?))
            };
            let up = match a.get("up") {
                Some(_) => vector("up")?,
                None => DVec3::Y,
            };
            transform::look_at(vector("origin")?, vector("target")?, up).ok_or_else(|| {
                "degenerate look-at: target equals origin, or up is parallel to the view direction"
                    .to_string()
            })
        }
    }
}

/// A vector from `value` (one value broadcast when `broadcast`, or three) or from `x`, `y`,
/// `z` (each defaulting to `default`).
fn xyz(a: &Attrs, default: f64, broadcast: bool) -> Result<DVec3, String> {
    if let Some(text) = a.get("value") {
        if a.get("x").or(a.get("y")).or(a.get("z")).is_some() {
            return Err("give either 'value' or 'x'/'y'/'z', not both".into());
        }
        let v = match broadcast {
            true => values::scalar_or_vec3(text)?,
            false => values::vec3(text)?,
        };
        return Ok(DVec3::from_array(v));
    }
    let c = |n: &str| a.get(n).map(values::float).unwrap_or(Ok(default));
    Ok(DVec3::new(c("x")?, c("y")?, c("z")?))
}

fn point(a: &Attrs) -> Result<[f64; 3], String> {
    if a.get("value").is_none() && a.get("x").or(a.get("y")).or(a.get("z")).is_none() {
        return Err("expected 'value' or 'x'/'y'/'z'".into());
    }
    Ok(xyz(a, 0.0, false)?.to_array())
}

/// `<spectrum>`: only a constant, read as grey RGB (skeltrace renders in RGB only).
fn spectrum(a: &Attrs) -> Result<[f32; 3], String> {
    if a.get("filename").is_some() {
        return Err("spectra from files are not supported (RGB rendering only); use <rgb>".into());
    }
    let text = a.get("value").ok_or("missing attribute 'value'")?;
    if text.contains(':') {
        return Err(format!(
            "wavelength:value spectra ('{}') are not supported (RGB rendering only); use <rgb>",
            text.trim()
        ));
    }
    match values::floats(text)?.as_slice() {
        [v] => Ok([*v as f32; 3]),
        v => Err(format!(
            "expected a single constant value, found {} values (RGB rendering only; use <rgb>)",
            v.len()
        )),
    }
}

fn to_f32(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

fn add_property(
    parent: &mut Object,
    name: String,
    value: Value,
    loc: Loc,
) -> Result<(), SceneError> {
    if let Some((_, _, first)) = parent.props.entries.iter().find(|(n, _, _)| *n == name) {
        return Err(SceneError::Property {
            loc,
            plugin: parent.plugin.clone(),
            name,
            message: format!("specified twice (first at {first})"),
        });
    }
    parent.props.entries.push((name, value, loc));
    Ok(())
}

fn add_nested(
    parent: &mut Object,
    name: Option<String>,
    object: Arc<Object>,
    loc: Loc,
) -> Result<(), SceneError> {
    match name {
        Some(name) => add_property(parent, name, Value::Object(object), loc),
        None => {
            parent.children.push(object);
            Ok(())
        }
    }
}
