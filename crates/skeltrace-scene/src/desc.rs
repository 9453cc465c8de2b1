//! The parsed scene tree: objects, their properties, and where they came from.

use glam::Mat4;
use std::path::PathBuf;
use std::sync::Arc;

/// A place in a scene file: the file and the 1-based line of an element.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Loc {
    /// The file the element was read from.
    pub file: Arc<PathBuf>,
    /// 1-based line number of the element's start tag.
    pub line: u32,
}

impl std::fmt::Display for Loc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.file.display(), self.line)
    }
}

/// The kind of a plugin object, named by its XML tag.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ObjectKind {
    /// `<scene>`, the root.
    Scene,
    /// `<bsdf>`.
    Bsdf,
    /// `<shape>`.
    Shape,
    /// `<emitter>`.
    Emitter,
    /// `<texture>`.
    Texture,
    /// `<sensor>`.
    Sensor,
    /// `<film>`.
    Film,
    /// `<rfilter>`.
    ReconstructionFilter,
    /// `<sampler>`.
    Sampler,
    /// `<integrator>`.
    Integrator,
    /// `<medium>` (parsed so that errors can name it; not rendered).
    Medium,
}

/// A property value, after `$name` substitution.
#[derive(Clone, Debug)]
pub enum Value {
    /// `<float>`.
    Float(f64),
    /// `<integer>`.
    Integer(i64),
    /// `<boolean>`.
    Bool(bool),
    /// `<string>`.
    String(String),
    /// `<rgb>` (linear) or `<spectrum>` given as a single value or as RGB.
    Rgb([f32; 3]),
    /// `<vector>` or `<point>`.
    Vector([f64; 3]),
    /// `<transform>`: the product of its children, applied in file order.
    Transform(Mat4),
    /// A nested object or a `<ref>` with a `name` attribute.
    Object(Arc<Object>),
}

/// The named properties of an object, in file order, each with its location.
#[derive(Clone, Debug, Default)]
pub struct Properties {
    /// `(name, value, location)` triples in file order; names are unique.
    pub entries: Vec<(String, Value, Loc)>,
}

/// One plugin object of the scene tree.
#[derive(Clone, Debug)]
pub struct Object {
    /// The XML tag.
    pub kind: ObjectKind,
    /// The `type` attribute (`"diffuse"`, `"obj"`, `"path"`, ...).
    pub plugin: String,
    /// The `id` attribute, if any.
    pub id: Option<String>,
    /// Named properties, including named nested objects.
    pub props: Properties,
    /// Unnamed nested objects and `<ref id=.../>`s without a name, in file order.
    pub children: Vec<Arc<Object>>,
    /// Where the object's start tag is.
    pub loc: Loc,
}

impl Object {
    /// The value of property `name`, if set.
    pub fn value(&self, name: &str) -> Option<&Value> {
        self.props
            .entries
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, v, _)| v)
    }

    fn located(&self, name: &str) -> Option<(&Value, &Loc)> {
        self.props
            .entries
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, v, l)| (v, l))
    }

    fn wrong_type(&self, name: &str, loc: &Loc, expected: &str, got: &Value) -> SceneError {
        SceneError::Property {
            loc: loc.clone(),
            plugin: self.plugin.clone(),
            name: name.to_string(),
            message: format!("expected {expected}, found {}", got.type_name()),
        }
    }

    /// An error about property `name`, located at the property (or at the object when the
    /// property is unset).
    pub fn property_error(&self, name: &str, message: impl Into<String>) -> SceneError {
        let loc = self.located(name).map_or(&self.loc, |(_, l)| l);
        SceneError::Property {
            loc: loc.clone(),
            plugin: self.plugin.clone(),
            name: name.to_string(),
            message: message.into(),
        }
    }

    /// An object that no file spelled out (made by a loader, or by a test), located at `loc`.
    pub fn synthetic(kind: ObjectKind, plugin: &str, loc: &Loc, props: Vec<(&str, Value)>) -> Self {
        let entries = props
            .into_iter()
            .map(|(n, v)| (n.to_string(), v, loc.clone()))
            .collect();
        Object {
            kind,
            plugin: plugin.to_string(),
            id: None,
            props: Properties { entries },
            children: Vec::new(),
            loc: loc.clone(),
        }
    }

    /// Property `name` as a float (an `<integer>` is accepted too).
    pub fn float(&self, name: &str) -> Result<Option<f32>, SceneError> {
        match self.located(name) {
            None => Ok(None),
            Some((Value::Float(v), _)) => Ok(Some(*v as f32)),
            Some((Value::Integer(v), _)) => Ok(Some(*v as f32)),
            Some((v, l)) => Err(self.wrong_type(name, l, "a float", v)),
        }
    }

    /// Property `name` as a float, or `default` when unset.
    pub fn float_or(&self, name: &str, default: f32) -> Result<f32, SceneError> {
        Ok(self.float(name)?.unwrap_or(default))
    }

    /// Property `name` as an integer, or `default` when unset.
    pub fn int_or(&self, name: &str, default: i64) -> Result<i64, SceneError> {
        match self.located(name) {
            None => Ok(default),
            Some((Value::Integer(v), _)) => Ok(*v),
            Some((v, l)) => Err(self.wrong_type(name, l, "an integer", v)),
        }
    }

    /// Property `name` as a boolean, or `default` when unset.
    pub fn bool_or(&self, name: &str, default: bool) -> Result<bool, SceneError> {
        match self.located(name) {
            None => Ok(default),
            Some((Value::Bool(v), _)) => Ok(*v),
            Some((v, l)) => Err(self.wrong_type(name, l, "a boolean", v)),
        }
    }

    /// Property `name` as a string.
    pub fn string(&self, name: &str) -> Result<Option<&str>, SceneError> {
        match self.located(name) {
            None => Ok(None),
            Some((Value::String(s), _)) => Ok(Some(s)),
            Some((v, l)) => Err(self.wrong_type(name, l, "a string", v)),
        }
    }

    /// Property `name` as linear RGB; a float `v` is the grey `(v, v, v)`.
    pub fn rgb(&self, name: &str) -> Result<Option<[f32; 3]>, SceneError> {
        match self.located(name) {
            None => Ok(None),
            Some((Value::Rgb(c), _)) => Ok(Some(*c)),
            Some((Value::Float(v), _)) => Ok(Some([*v as f32; 3])),
            Some((v, l)) => Err(self.wrong_type(name, l, "an rgb colour or a float", v)),
        }
    }

    /// Property `name` as a point or vector.
    pub fn vector(&self, name: &str) -> Result<Option<[f64; 3]>, SceneError> {
        match self.located(name) {
            None => Ok(None),
            Some((Value::Vector(p), _)) => Ok(Some(*p)),
            Some((v, l)) => Err(self.wrong_type(name, l, "a point or vector", v)),
        }
    }

    /// Property `name` as a transform, the identity when unset.
    pub fn transform(&self, name: &str) -> Result<Mat4, SceneError> {
        match self.located(name) {
            None => Ok(Mat4::IDENTITY),
            Some((Value::Transform(m), _)) => Ok(*m),
            Some((v, l)) => Err(self.wrong_type(name, l, "a transform", v)),
        }
    }

    /// Named nested object `name` (a nested element with `name=` or a named `<ref>`).
    pub fn object(&self, name: &str) -> Option<&Arc<Object>> {
        match self.value(name) {
            Some(Value::Object(o)) => Some(o),
            _ => None,
        }
    }

    /// Unnamed children of one kind, in file order.
    pub fn children_of(&self, kind: ObjectKind) -> impl Iterator<Item = &Arc<Object>> {
        self.children.iter().filter(move |c| c.kind == kind)
    }

    /// An error located at this object.
    pub fn error(&self, message: impl Into<String>) -> SceneError {
        SceneError::Object {
            loc: self.loc.clone(),
            plugin: self.plugin.clone(),
            message: message.into(),
        }
    }
}

impl Value {
    /// The XML tag that produces this kind of value, for error messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Float(_) => "<float>",
            Value::Integer(_) => "<integer>",
            Value::Bool(_) => "<boolean>",
            Value::String(_) => "<string>",
            Value::Rgb(_) => "<rgb>",
            Value::Vector(_) => "<point>/<vector>",
            Value::Transform(_) => "<transform>",
            Value::Object(_) => "a nested object",
        }
    }
}

/// Everything that can go wrong while reading a scene or a mesh.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A file that cannot be read.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error (not a `source`: the message already shows it).
        error: std::io::Error,
    },
    /// Malformed XML, or an element or attribute that is not allowed where it is.
    #[error("{loc}: {message}")]
    Syntax {
        /// Where.
        loc: Loc,
        /// What was expected.
        message: String,
    },
    /// A property of the wrong type or with a bad value.
    #[error("{loc}: {plugin}: property '{name}': {message}")]
    Property {
        /// Where the property is.
        loc: Loc,
        /// The plugin that reads it.
        plugin: String,
        /// The property's name.
        name: String,
        /// What was expected and what was found.
        message: String,
    },
    /// A plugin object that cannot be built: unsupported, or inconsistent.
    #[error("{loc}: {plugin}: {message}")]
    Object {
        /// Where the object is.
        loc: Loc,
        /// Its plugin name.
        plugin: String,
        /// What is wrong and what is supported.
        message: String,
    },
    /// A malformed mesh file (OBJ, MTL, PLY).
    #[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// 1-based line, for text formats.
        line: Option<u32>,
        /// What is wrong.
        message: String,
    },
    /// A `-D name=value` whose name is not a `<default>` of the scene (as in Mitsuba).
    #[error("-D {name}: the scene has no <default name=\"{name}\">")]
    UnusedDefine {
        /// The name given on the command line.
        name: String,
    },
}
