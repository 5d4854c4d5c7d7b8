//! A typed writer of text USD layers (.usda), the one every USD output of the
//! crate goes through.
//!
//! A [`Stage`] holds layer metadata and a tree of [`Prim`]s; each prim holds
//! [`Attribute`]s and [`Relationship`]s. [`Stage::to_usda`] turns it into
//! text that Pixar's parser reads back as the same values, or refuses with a
//! [`UsdWriteError`]: names that are not USD identifiers, NaN or infinite
//! numbers, values whose type differs from their attribute's, duplicate
//! names, a `defaultPrim` that is no root prim. The same stage always gives
//! the same bytes: everything is written in the order it was given, and
//! numbers in a fixed shortest form (`text`).
//!
//! Reading USD is `super::usd`'s job (through the `openusd` crate); this
//! module only writes.

pub(crate) mod mesh;
pub(crate) mod text;
pub mod weathered;
mod write;

use crate::mesh::UpAxis;
use std::path::{Path, PathBuf};

/// Why a stage could not be written.
#[derive(Debug, thiserror::Error)]
pub enum UsdWriteError {
    /// A prim or property name that is not a (namespaced) USD identifier.
    #[error("{name:?} is not a valid USD {kind} name")]
    InvalidName { kind: &'static str, name: String },
    /// A relationship target, connection or default prim that is not a
    /// valid absolute path.
    #[error("{path:?} is not a valid USD path")]
    InvalidPath { path: String },
    /// An asset path the format cannot carry.
    #[error(
        "{what}: asset path {path:?} cannot be written (it holds \"@@@\" or a control character)"
    )]
    InvalidAssetPath { what: String, path: String },
    /// A NaN or infinite number.
    #[error("{what}: {value} is not a finite number")]
    NonFinite { what: String, value: String },
    /// A value of another type than its attribute declares.
    #[error("{what}: a {found} value for an attribute of type {expected}")]
    TypeMismatch {
        what: String,
        expected: &'static str,
        found: &'static str,
    },
    /// Two siblings of one name, or two properties of one name on a prim.
    #[error("{what}: {name:?} is defined twice")]
    Duplicate { what: String, name: String },
    /// A stage that breaks a rule of its own (a default prim that is not a
    /// root prim, a description that does not fit together).
    #[error("{0}")]
    Invalid(String),
    /// The mesh of a surface epoch breaks an invariant of [`crate::mesh::Mesh`].
    #[error("epoch {epoch}: {source}")]
    Mesh {
        epoch: usize,
        #[source]
        source: crate::mesh::InvalidMesh,
    },
    /// The file could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// A USD layer as a stage: layer metadata and root prims.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    /// A documentation string for the layer (`doc`).
    pub doc: Option<String>,
    /// The name of the root prim that referencing the file brings in.
    pub default_prim: Option<String>,
    pub(crate) up_axis: UpAxis,
    pub(crate) meters_per_unit: f64,
    pub start_time_code: Option<f64>,
    pub end_time_code: Option<f64>,
    pub time_codes_per_second: Option<f64>,
    pub root_prims: Vec<Prim>,
}

impl Stage {
    /// An empty stage with the given axis and units, no default prim.
    pub fn new(up_axis: UpAxis, meters_per_unit: f64) -> Self {
        Stage {
            doc: None,
            default_prim: None,
            up_axis,
            meters_per_unit,
            start_time_code: None,
            end_time_code: None,
            time_codes_per_second: None,
            root_prims: Vec::new(),
        }
    }

    /// The .usda text of the stage.
    pub fn to_usda(&self) -> Result<String, UsdWriteError> {
        write::stage(self)
    }

    /// Writes [`Stage::to_usda`]'s text to `path` atomically
    /// ([`crate::io::write_atomic`]); nothing is written when the stage is
    /// refused.
    pub fn write(&self, path: &Path) -> Result<(), UsdWriteError> {
        let text = self.to_usda()?;
        super::write_atomic(path, text.as_bytes()).map_err(|source| UsdWriteError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

/// How a prim is specified: `def` (defined here), `over` (opinions on a prim
/// defined elsewhere) or `class` (an abstract prim to inherit from).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Specifier {
    Def,
    Over,
    Class,
}

/// A prim: its specifier, type, name, applied API schemas, kind, properties
/// and children, each written in the order given.
#[derive(Clone, Debug, PartialEq)]
pub struct Prim {
    pub specifier: Specifier,
    /// The schema type (`Xform`, `Mesh`, `Material`, ...); `None` for a
    /// typeless prim.
    pub(crate) type_name: Option<String>,
    pub(crate) name: String,
    /// Applied API schemas, written `prepend apiSchemas = ["..."]`.
    pub(crate) api_schemas: Vec<String>,
    /// The model kind (`component`, `group`, `assembly`, ...).
    pub(crate) kind: Option<String>,
    pub(crate) properties: Vec<Property>,
    pub(crate) children: Vec<Prim>,
}

impl Prim {
    /// A `def` prim of type `type_name` (empty for a typeless prim).
    pub fn def(type_name: &str, name: &str) -> Self {
        Prim {
            specifier: Specifier::Def,
            type_name: (!type_name.is_empty()).then(|| type_name.to_string()),
            name: name.to_string(),
            api_schemas: Vec::new(),
            kind: None,
            properties: Vec::new(),
            children: Vec::new(),
        }
    }

    /// Adds an attribute.
    pub fn attr(mut self, a: Attribute) -> Self {
        self.properties.push(Property::Attribute(a));
        self
    }

    /// Adds a relationship.
    pub fn rel(mut self, r: Relationship) -> Self {
        self.properties.push(Property::Relationship(r));
        self
    }

    /// Adds a child prim.
    pub fn child(mut self, p: Prim) -> Self {
        self.children.push(p);
        self
    }

    /// Applies an API schema.
    pub fn api(mut self, schema: &str) -> Self {
        self.api_schemas.push(schema.to_string());
        self
    }

    /// Sets the kind.
    pub fn kind(mut self, kind: &str) -> Self {
        self.kind = Some(kind.to_string());
        self
    }
}

/// A property of a prim.
#[derive(Clone, Debug, PartialEq)]
pub enum Property {
    Attribute(Attribute),
    Relationship(Relationship),
}

impl Property {
    pub fn name(&self) -> &str {
        match self {
            Property::Attribute(a) => &a.name,
            Property::Relationship(r) => &r.name,
        }
    }
}

/// An attribute: a type, a (namespaced) name, optionally `uniform` or
/// `custom`, a default value and/or time samples, connection targets, and
/// metadata such as `interpolation` or `elementSize`.
#[derive(Clone, Debug, PartialEq)]
pub struct Attribute {
    pub(crate) value_type: ValueType,
    pub(crate) name: String,
    pub(crate) uniform: bool,
    pub(crate) custom: bool,
    pub(crate) default: Option<Value>,
    /// (time code, value), written in the order given.
    pub(crate) time_samples: Vec<(f64, Value)>,
    /// Paths of the properties this attribute is connected to
    /// (`/Looks/Stone/Surface.outputs:surface`).
    pub(crate) connections: Vec<String>,
    /// Metadata entries (`interpolation = "vertex"`, `elementSize = 2`).
    pub(crate) metadata: Vec<(String, Value)>,
}

impl Attribute {
    /// An attribute with a default value, its type taken from the value.
    pub fn new(name: &str, value: Value) -> Self {
        let mut a = Attribute::declared(name, value.value_type());
        a.default = Some(value);
        a
    }

    /// An attribute with a type and no value (for example an output that
    /// only declares itself, or one that is only connected).
    pub fn declared(name: &str, value_type: ValueType) -> Self {
        Attribute {
            value_type,
            name: name.to_string(),
            uniform: false,
            custom: false,
            default: None,
            time_samples: Vec::new(),
            connections: Vec::new(),
            metadata: Vec::new(),
        }
    }

    /// Marks it `uniform` (not animatable).
    pub fn uniform(mut self) -> Self {
        self.uniform = true;
        self
    }

    /// Adds a time sample.
    pub fn sample(mut self, time: f64, value: Value) -> Self {
        self.time_samples.push((time, value));
        self
    }

    /// Adds a connection target.
    pub fn connect(mut self, path: &str) -> Self {
        self.connections.push(path.to_string());
        self
    }

    /// Adds a metadata entry.
    pub fn meta(mut self, key: &str, value: Value) -> Self {
        self.metadata.push((key.to_string(), value));
        self
    }

    /// Adds `interpolation = "..."` (for primvars).
    pub fn interpolation(self, interpolation: &str) -> Self {
        self.meta("interpolation", Value::Token(interpolation.to_string()))
    }
}

/// A relationship (`rel material:binding = </Looks/Stone>`) with zero or
/// more target paths.
#[derive(Clone, Debug, PartialEq)]
pub struct Relationship {
    pub name: String,
    pub custom: bool,
    pub targets: Vec<String>,
}

impl Relationship {
    /// A relationship to one target.
    pub fn new(name: &str, target: &str) -> Self {
        Relationship {
            name: name.to_string(),
            custom: false,
            targets: vec![target.to_string()],
        }
    }
}

/// The value types the writer knows, by their USD type name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueType {
    Bool,
    Int,
    Float,
    Double,
    Token,
    String,
    Asset,
    Float2,
    Float3,
    Color3f,
    Vector3f,
    Normal3f,
    Point3f,
    IntArray,
    FloatArray,
    TokenArray,
    Float2Array,
    TexCoord2fArray,
    Float3Array,
    Point3fArray,
    Normal3fArray,
    Vector3fArray,
    Color3fArray,
}

impl ValueType {
    /// The USD type name (`point3f[]`, `token`, ...).
    pub fn as_str(self) -> &'static str {
        use ValueType::*;
        match self {
            Bool => "bool",
            Int => "int",
            Float => "float",
            Double => "double",
            Token => "token",
            String => "string",
            Asset => "asset",
            Float2 => "float2",
            Float3 => "float3",
            Color3f => "color3f",
            Vector3f => "vector3f",
            Normal3f => "normal3f",
            Point3f => "point3f",
            IntArray => "int[]",
            FloatArray => "float[]",
            TokenArray => "token[]",
            Float2Array => "float2[]",
            TexCoord2fArray => "texCoord2f[]",
            Float3Array => "float3[]",
            Point3fArray => "point3f[]",
            Normal3fArray => "normal3f[]",
            Vector3fArray => "vector3f[]",
            Color3fArray => "color3f[]",
        }
    }
}

/// A value, carrying its USD type.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i32),
    Float(f32),
    Double(f64),
    Token(String),
    String(String),
    /// An asset path (`@./weathered.vdb@`).
    Asset(String),
    Float2([f32; 2]),
    Float3([f32; 3]),
    Color3f([f32; 3]),
    Vector3f([f32; 3]),
    Normal3f([f32; 3]),
    Point3f([f32; 3]),
    IntArray(Vec<i32>),
    FloatArray(Vec<f32>),
    TokenArray(Vec<String>),
    Float2Array(Vec<[f32; 2]>),
    TexCoord2fArray(Vec<[f32; 2]>),
    Float3Array(Vec<[f32; 3]>),
    Point3fArray(Vec<[f32; 3]>),
    Normal3fArray(Vec<[f32; 3]>),
    Vector3fArray(Vec<[f32; 3]>),
    Color3fArray(Vec<[f32; 3]>),
}

impl Value {
    /// The type of the value.
    pub fn value_type(&self) -> ValueType {
        use Value as V;
        use ValueType as T;
        match self {
            V::Bool(_) => T::Bool,
            V::Int(_) => T::Int,
            V::Float(_) => T::Float,
            V::Double(_) => T::Double,
            V::Token(_) => T::Token,
            V::String(_) => T::String,
            V::Asset(_) => T::Asset,
            V::Float2(_) => T::Float2,
            V::Float3(_) => T::Float3,
            V::Color3f(_) => T::Color3f,
            V::Vector3f(_) => T::Vector3f,
            V::Normal3f(_) => T::Normal3f,
            V::Point3f(_) => T::Point3f,
            V::IntArray(_) => T::IntArray,
            V::FloatArray(_) => T::FloatArray,
            V::TokenArray(_) => T::TokenArray,
            V::Float2Array(_) => T::Float2Array,
            V::TexCoord2fArray(_) => T::TexCoord2fArray,
            V::Float3Array(_) => T::Float3Array,
            V::Point3fArray(_) => T::Point3fArray,
            V::Normal3fArray(_) => T::Normal3fArray,
            V::Vector3fArray(_) => T::Vector3fArray,
            V::Color3fArray(_) => T::Color3fArray,
        }
    }
}

#[cfg(test)]
mod tests;
