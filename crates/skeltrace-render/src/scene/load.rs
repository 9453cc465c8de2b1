//! Building a [`Scene`] from a parsed Mitsuba scene tree, or from a bare OBJ file.
//!
//! Instancing (`shapegroup` + `instance`) is flattened at load: each instance adds its group's
//! shapes to the scene, transformed into world space by the instance's `to_world`, as if the
//! file had spelled them out. Both acceleration backends then see ordinary shapes. The
//! trade-off is memory: `n` instances of a mesh cost `n` copies of its triangles (a mesh
//! file is read and parsed once, its BSDF built once); Mitsuba instead shares one structure
//! per group. Scenes with many instances of large meshes need correspondingly more memory.

use super::{AreaLight, Scene, SceneBuilder};
use crate::accel::{AccelBackend, AccelError};
use crate::bsdfs::{Bsdf, Diffuse};
use crate::emitters::{
    ConstantEmitter, DirectionalEmitter, EnvironmentMap, PointEmitter, SpotEmitter, SpotFalloff,
};
use crate::geometry::{Cylinder, Disk, Geometry, Mesh, Sphere};
use crate::image_io;
use crate::materials::MaterialLoader;
use crate::math::{Mat4, Spectrum, Vec3};
use crate::textures::{ConstantTexture, TextureParam};
use skeltrace_scene::{
    load_mesh, mtl, obj, resolve, serialized, FileSource, Loc, Object, ObjectKind, Properties,
    SceneError, TriangleMesh, Value,
};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// How strictly a scene is read.
#[derive(Clone, Copy, Debug, Default)]
pub struct SceneOptions {
    /// Replace unsupported plugins and ignore unknown properties with a warning instead of
    /// failing.
    pub lenient: bool,
    /// The acceleration structure to build; `None` is [`SceneBuilder::build`]'s choice (the
    /// default backend, falling back to obvhs with a warning should it fail).
    pub accel: Option<AccelBackend>,
}

/// Shape plugins the loader builds.
pub const SUPPORTED_SHAPES: &[&str] = &[
    "obj",
    "ply",
    "serialized",
    "rectangle",
    "cube",
    "sphere",
    "disk",
    "cylinder",
    "shapegroup",
    "instance",
];
/// Emitter plugins the loader builds (`area` only nested in a shape).
pub const SUPPORTED_EMITTERS: &[&str] =
    &["area", "point", "spot", "directional", "constant", "envmap"];

/// State of one scene assembly.
struct Loader<'a> {
    base_dir: &'a Path,
    source: &'a dyn FileSource,
    options: SceneOptions,
    materials: MaterialLoader,
    builder: SceneBuilder,
    /// Mesh files read for shapes inside a `shapegroup`, by the shape's identity, so that
    /// each instance reads none.
    group_meshes: HashMap<usize, (Arc<Object>, TriangleMesh)>,
    warnings: Vec<String>,
}

impl<'a> Loader<'a> {
    /// A loader with nothing built yet.
    fn new(base_dir: &'a Path, source: &'a dyn FileSource, options: SceneOptions) -> Self {
        Loader {
            base_dir,
            source,
            options,
            materials: MaterialLoader::new(base_dir, options.lenient),
            builder: SceneBuilder::new(),
            group_meshes: HashMap::new(),
            warnings: Vec::new(),
        }
    }
}

impl Scene {
    /// Builds the scene described by `root` (a `<scene>` object): shapes with their BSDFs and
    /// area lights, the other emitters and the acceleration structure; keeps the sensor and
    /// integrator objects for the driver. Mesh files are read through `source`, relative to
    /// `base_dir` (the scene file's folder); image files are read from disk.
    pub fn from_object(
        root: &Object,
        base_dir: &Path,
        source: &dyn FileSource,
        options: SceneOptions,
    ) -> Result<Scene, SceneError> {
        if root.kind != ObjectKind::Scene {
            return Err(root.error("expected a <scene> at the root"));
        }
        let mut loader = Loader::new(base_dir, source, options);
        let (mut sensor, mut integrator) = (None, None);
        for child in &root.children {
            match child.kind {
                ObjectKind::Shape => loader.top_level_shape(child)?,
                ObjectKind::Emitter => loader.emitter(child)?,
                ObjectKind::Sensor if sensor.is_none() => sensor = Some(child.clone()),
                ObjectKind::Integrator if integrator.is_none() => integrator = Some(child.clone()),
                ObjectKind::Medium => {
                    loader.unsupported(child, "participating media are not rendered")?
                }
                // BSDFs and textures at the top level are built when a shape refers to them.
                _ => {}
            }
        }
        loader
            .finish(sensor, integrator)
            .map_err(|e| root.error(format!("cannot build the acceleration structure: {e}")))
    }

    /// A scene from a bare OBJ file: each group's MTL material becomes a two-sided BSDF (OBJ
    /// files follow no orientation convention): `Kd` (or `map_Kd`) a `diffuse` reflectance;
    /// a material with `Ks > 0` and no diffuse part a GGX `roughconductor` with
    /// `specular_reflectance = Ks`, no Fresnel darkening (`material = none`) and
    /// `alpha = sqrt(2 / (Ns + 2))` (the Phong–Beckmann correspondence; `Ns` 100 when
    /// absent); `Ks` on a material with a diffuse part is ignored with a warning. `Ke` is a
    /// two-sided area light. Groups without a material get Mitsuba's default diffuse (0.5).
    ///
    /// The camera is [`default_sensor`]: 40° field of view, looking at the centre of the
    /// bounding box along −z from outside it.
    pub fn from_obj_file(
        path: &Path,
        source: &dyn FileSource,
        options: SceneOptions,
    ) -> Result<Scene, SceneError> {
        let base_dir = skeltrace_scene::base_dir(path);
        let file = obj::parse(&source.read(path)?, path)?;
        let mut materials = Vec::new();
        for lib in &file.mtllibs {
            let lib_path = resolve(base_dir, lib);
            let parsed = mtl::parse(&source.read(&lib_path)?, &lib_path)?;
            materials.extend(parsed.into_iter().map(|m| (lib_path.clone(), m)));
        }
        let mut loader = Loader::new(base_dir, source, options);
        for group in file.groups {
            let material = group
                .material
                .as_ref()
                .and_then(|name| materials.iter().find(|(_, m)| &m.name == name));
            let (bsdf, light) = match material {
                Some((lib, m)) => loader.mtl_material(lib, m)?,
                None => (default_bsdf(false), None),
            };
            let mesh = Mesh::new(group.mesh, &Mat4::IDENTITY, false, false)
                .map_err(|e| mesh_error(path, &group.name, e))?;
            loader.builder.add_shape(Geometry::Mesh(mesh), bsdf, light);
        }
        let mut scene = loader.finish(None, None).map_err(|e| SceneError::Mesh {
            path: path.to_path_buf(),
            line: None,
            message: format!("cannot build the acceleration structure: {e}"),
        })?;
        scene.sensor = Some(Arc::new(default_sensor(scene.bounds(), path)));
        Ok(scene)
    }
}

impl Loader<'_> {
    /// The scene, with the acceleration structure of the options' backend.
    fn finish(
        self,
        sensor: Option<Arc<Object>>,
        integrator: Option<Arc<Object>>,
    ) -> Result<Scene, AccelError> {
        let mut scene = match self.options.accel {
            Some(backend) => self.builder.build_with(backend)?,
            None => self.builder.build(),
        };
        scene.sensor = sensor;
        scene.integrator = integrator;
        scene.warnings.splice(0..0, self.warnings);
        scene.warnings.extend(self.materials.warnings);
        Ok(scene)
    }

    /// An unsupported plugin: an error, or a warning and nothing when lenient.
    fn unsupported(&mut self, obj: &Object, message: &str) -> Result<(), SceneError> {
        if !self.options.lenient {
            return Err(obj.error(message.to_string()));
        }
        self.warnings
            .push(format!("{}: {}: {message}; skipped", obj.loc, obj.plugin));
        Ok(())
    }

    /// A shape of the `<scene>`: a group is checked and kept for its instances, an instance
    /// adds its group's shapes, anything else is added as is.
    fn top_level_shape(&mut self, obj: &Arc<Object>) -> Result<(), SceneError> {
        match obj.plugin.as_str() {
            "shapegroup" => self.shape_group_members(obj).map(drop),
            "instance" => self.instance(obj),
            _ => self.shape(obj, &Mat4::IDENTITY, false),
        }
    }

    /// The shapes of a `shapegroup`, after checking that it holds nothing else: no
    /// properties, no emitters on its shapes (Mitsuba does not instance emitters), no nested
    /// groups or instances.
    fn shape_group_members(&mut self, group: &Arc<Object>) -> Result<Vec<Arc<Object>>, SceneError> {
        self.check(group, &[])?;
        let named = group.props.entries.iter().filter_map(|(_, v, _)| match v {
            Value::Object(o) => Some(o),
            _ => None,
        });
        let mut members = Vec::new();
        for member in group.children.iter().chain(named) {
            if member.kind != ObjectKind::Shape {
                return Err(member.error(format!(
                    "a shapegroup holds only shapes, not a <{}>",
                    kind_tag(member.kind)
                )));
            }
            if matches!(member.plugin.as_str(), "shapegroup" | "instance") {
                return Err(member.error(format!(
                    "a shapegroup cannot hold a '{}' (nested instancing is not supported, \
                     as in Mitsuba)",
                    member.plugin
                )));
            }
            if let Some(e) = member.children_of(ObjectKind::Emitter).next() {
                return Err(e.error(
                    "a shape inside a shapegroup cannot carry an emitter (Mitsuba does not \
                     instance emitters)",
                ));
            }
            members.push(member.clone());
        }
        Ok(members)
    }

    /// An `instance`: the shapes of its referenced `shapegroup`, each mapped by the
    /// instance's `to_world` after its own.
    fn instance(&mut self, obj: &Arc<Object>) -> Result<(), SceneError> {
        self.check(obj, &["to_world"])?;
        let named = obj.props.entries.iter().filter_map(|(_, v, _)| match v {
            Value::Object(o) => Some(o),
            _ => None,
        });
        let referenced: Vec<_> = obj.children.iter().chain(named).collect();
        let group = match referenced.as_slice() {
            [g] if g.kind == ObjectKind::Shape && g.plugin == "shapegroup" => (*g).clone(),
            [other] => {
                return Err(obj.error(format!(
                    "an instance must reference a shapegroup, not a <{}> of type '{}'",
                    kind_tag(other.kind),
                    other.plugin
                )))
            }
            _ => {
                return Err(obj.error(format!(
                    "an instance must reference exactly one shapegroup (<ref id=\"...\"/>), \
                     found {} nested objects",
                    referenced.len()
                )))
            }
        };
        let to_world = obj.transform("to_world")?;
        for member in self.shape_group_members(&group)? {
            self.shape(&member, &to_world, true)?;
        }
        Ok(())
    }

    /// Adds the shape `obj`, mapped by `parent` (an instance's `to_world`) after its own
    /// `to_world`; `in_group` shapes read their mesh files once for all instances.
    fn shape(
        &mut self,
        obj: &Arc<Object>,
        parent: &Mat4,
        in_group: bool,
    ) -> Result<(), SceneError> {
        let to_world = *parent * obj.transform("to_world")?;
        let flip = obj.bool_or("flip_normals", false)?;
        let geometry = match obj.plugin.as_str() {
            "obj" | "ply" | "serialized" => {
                Geometry::Mesh(self.mesh_file(obj, &to_world, flip, in_group)?)
            }
            "rectangle" | "cube" => {
                self.check(obj, &["to_world", "flip_normals"])?;
                let mesh = if obj.plugin == "cube" {
                    Mesh::cube(&to_world, flip)
                } else {
                    Mesh::rectangle(&to_world, flip)
                };
                Geometry::Mesh(mesh.map_err(|e| obj.error(e))?)
            }
            "sphere" => {
                self.check(obj, &["to_world", "flip_normals", "center", "radius"])?;
                let center = point_or(obj, "center", Vec3::ZERO)?;
                let radius = obj.float_or("radius", 1.0)?;
                Geometry::Sphere(
                    Sphere::new(center, radius, &to_world, flip).map_err(|e| obj.error(e))?,
                )
            }
            "disk" => {
                self.check(obj, &["to_world", "flip_normals"])?;
                Geometry::Disk(Disk::new(&to_world, flip).map_err(|e| obj.error(e))?)
            }
            "cylinder" => {
                self.check(obj, &["to_world", "flip_normals", "p0", "p1", "radius"])?;
                let p0 = point_or(obj, "p0", Vec3::ZERO)?;
                let p1 = point_or(obj, "p1", Vec3::Z)?;
                let radius = obj.float_or("radius", 1.0)?;
                Geometry::Cylinder(
                    Cylinder::new(p0, p1, radius, &to_world, flip).map_err(|e| obj.error(e))?,
                )
            }
            other => {
                let message = format!(
                    "unsupported shape plugin '{other}' (supported: {})",
                    SUPPORTED_SHAPES.join(", ")
                );
                return self.unsupported(obj, &message);
            }
        };
        geometry.check_extent().map_err(|e| obj.error(e))?;
        let light = self.area_light(obj)?;
        let bsdf = self.shape_bsdf(obj, light.is_some())?;
        self.builder.add_shape(geometry, bsdf, light);
        Ok(())
    }

    /// The mesh of an `obj`, `ply` or `serialized` shape, in world space; with `in_group`,
    /// the file is read once per shape object and kept for the next instance.
    fn mesh_file(
        &mut self,
        obj: &Arc<Object>,
        to_world: &Mat4,
        flip: bool,
        in_group: bool,
    ) -> Result<Mesh, SceneError> {
        let mut known = vec!["filename", "to_world", "face_normals", "flip_normals"];
        match obj.plugin.as_str() {
            "obj" => known.push("flip_tex_coords"),
            "serialized" => known.push("shape_index"),
            _ => {}
        }
        self.check(obj, &known)?;
        let filename = obj
            .string("filename")?
            .ok_or_else(|| obj.error("missing required property 'filename'"))?;
        let path = resolve(self.base_dir, filename);
        let face_normals = obj.bool_or("face_normals", false)?;
        let key = Arc::as_ptr(obj) as usize;
        let data = match self.group_meshes.get(&key) {
            Some((_, data)) => data.clone(),
            None => {
                let data = self.read_mesh(obj, &path)?;
                if in_group {
                    self.group_meshes.insert(key, (obj.clone(), data.clone()));
                }
                data
            }
        };
        let mesh = Mesh::new(data, to_world, face_normals, flip)
            .map_err(|e| obj.error(format!("{}: {e}", path.display())))?;
        if mesh.dropped_degenerate > 0 {
            self.warnings.push(format!(
                "{}: {}: dropped {} zero-area triangles",
                obj.loc,
                path.display(),
                mesh.dropped_degenerate
            ));
        }
        Ok(mesh)
    }

    /// The triangles of the mesh file `path` of shape `obj`, texture coordinates flipped as
    /// its `flip_tex_coords` asks.
    fn read_mesh(&mut self, obj: &Object, path: &Path) -> Result<TriangleMesh, SceneError> {
        let mut data = if obj.plugin == "serialized" {
            let index = obj.int_or("shape_index", 0)?;
            let index = usize::try_from(index)
                .map_err(|_| obj.error(format!("shape_index must be >= 0, found {index}")))?;
            let bytes = self
                .source
                .read(path)
                .map_err(|e| obj.error(e.to_string()))?;
            serialized::parse(&bytes, path, index)
                .map_err(|e| obj.error(e.to_string()))?
                .mesh
        } else {
            load_mesh(path, self.source).map_err(|e| obj.error(e.to_string()))?
        };
        // The OBJ reader stores (u, 1 − v), Mitsuba's default `flip_tex_coords`.
        if obj.plugin == "obj" && !obj.bool_or("flip_tex_coords", true)? {
            for uv in data.uvs.iter_mut().flatten() {
                uv.y = 1.0 - uv.y;
            }
        }
        Ok(data)
    }

    /// Unknown properties of a shape or emitter: Mitsuba's strictness, lenient-aware. Nested
    /// objects (BSDFs, emitters given by name) are not properties.
    fn check(&mut self, obj: &Object, known: &[&str]) -> Result<(), SceneError> {
        let values = Object {
            props: Properties {
                entries: obj
                    .props
                    .entries
                    .iter()
                    .filter(|(_, v, _)| !matches!(v, Value::Object(_)))
                    .cloned()
                    .collect(),
            },
            children: Vec::new(),
            ..obj.clone()
        };
        self.materials.check_properties(&values, known)
    }

    /// The shape's BSDF: a nested or referenced `<bsdf>`, else Mitsuba's default diffuse.
    fn shape_bsdf(&mut self, obj: &Object, emits: bool) -> Result<Arc<dyn Bsdf>, SceneError> {
        let named = obj.props.entries.iter().find_map(|(_, v, _)| match v {
            Value::Object(o) if o.kind == ObjectKind::Bsdf => Some(o),
            _ => None,
        });
        match obj.children_of(ObjectKind::Bsdf).next().or(named) {
            Some(b) => self.materials.bsdf(b),
            None => Ok(default_bsdf(emits)),
        }
    }

    /// The shape's nested `area` emitter, if any.
    fn area_light(&mut self, obj: &Object) -> Result<Option<AreaLight>, SceneError> {
        let Some(e) = obj.children_of(ObjectKind::Emitter).next() else {
            return Ok(None);
        };
        if e.plugin != "area" {
            let message = format!(
                "a shape can only carry an 'area' emitter, not '{}'",
                e.plugin
            );
            self.unsupported(e, &message)?;
            return Ok(None);
        }
        self.check(e, &["radiance"])?;
        if e.value("radiance").is_none() {
            return Err(e.error("missing required property 'radiance'"));
        }
        let radiance = TextureParam::new(self.materials.texture(e, "radiance", Vec3::ONE)?);
        Ok(Some(AreaLight {
            radiance,
            two_sided: false,
        }))
    }

    fn emitter(&mut self, obj: &Arc<Object>) -> Result<(), SceneError> {
        let emitter: Arc<dyn crate::emitters::Emitter> = match obj.plugin.as_str() {
            "point" => {
                self.check(obj, &["intensity", "position", "to_world"])?;
                let intensity = obj.rgb("intensity")?.unwrap_or([1.0; 3]);
                let position = match obj.vector("position")? {
                    Some(p) => Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32),
                    None => obj.transform("to_world")?.transform_point3a(Vec3::ZERO),
                };
                Arc::new(PointEmitter::new(position, Vec3::from(intensity)))
            }
            "spot" => Arc::new(self.spot(obj)?),
            "directional" => Arc::new(self.directional(obj)?),
            "constant" => {
                self.check(obj, &["radiance"])?;
                let radiance = obj.rgb("radiance")?.unwrap_or([1.0; 3]);
                Arc::new(ConstantEmitter::new(Vec3::from(radiance)))
            }
            "envmap" => {
                self.check(obj, &["filename", "scale", "to_world"])?;
                Arc::new(self.envmap(obj)?)
            }
            "area" => return Err(obj.error("an 'area' emitter must be nested in a <shape>")),
            other => {
                let message = format!(
                    "unsupported emitter plugin '{other}' (supported: {})",
                    SUPPORTED_EMITTERS.join(", ")
                );
                return self.unsupported(obj, &message);
            }
        };
        self.builder.add_emitter(emitter).map_err(|e| obj.error(e))
    }

    /// A `spot` emitter; a projected `texture` is unsupported (a warning and ignored when
    /// lenient).
    fn spot(&mut self, obj: &Object) -> Result<SpotEmitter, SceneError> {
        self.check(
            obj,
            &[
                "intensity",
                "cutoff_angle",
                "beam_width",
                "to_world",
                "texture",
            ],
        )?;
        if obj.value("texture").is_some() {
            let err =
                obj.property_error("texture", "projected spot light textures are not supported");
            if !self.options.lenient {
                return Err(err);
            }
            self.warnings.push(format!("{err}; ignored"));
        }
        let intensity = obj.rgb("intensity")?.unwrap_or([1.0; 3]);
        let cutoff = obj.float_or("cutoff_angle", 20.0)?;
        let falloff =
            SpotFalloff::new(cutoff, obj.float("beam_width")?).map_err(|e| obj.error(e))?;
        SpotEmitter::new(&obj.transform("to_world")?, Vec3::from(intensity), falloff)
            .map_err(|e| obj.error(e))
    }

    /// A `directional` emitter, aimed by `direction` or by `to_world` (not both, as in
    /// Mitsuba).
    fn directional(&mut self, obj: &Object) -> Result<DirectionalEmitter, SceneError> {
        self.check(obj, &["irradiance", "direction", "to_world"])?;
        let irradiance = obj.rgb("irradiance")?.unwrap_or([1.0; 3]);
        let direction = if obj.value("direction").is_some() {
            if obj.value("to_world").is_some() {
                return Err(obj.error("only one of 'direction' and 'to_world' can be given"));
            }
            point_or(obj, "direction", Vec3::Z)?
        } else {
            obj.transform("to_world")?.transform_vector3a(Vec3::Z)
        };
        DirectionalEmitter::new(direction, Vec3::from(irradiance)).map_err(|e| obj.error(e))
    }

    fn envmap(&mut self, obj: &Object) -> Result<EnvironmentMap, SceneError> {
        let filename = obj
            .string("filename")?
            .ok_or_else(|| obj.error("missing required property 'filename'"))?;
        let path = resolve(self.base_dir, filename);
        let img = image_io::read_rgb(&path).map_err(|e| obj.error(e.to_string()))?;
        let scale = obj.float_or("scale", 1.0)?;
        EnvironmentMap::new(
            img.width as usize,
            img.height as usize,
            &img.data,
            scale,
            &obj.transform("to_world")?,
        )
        .map_err(|e| obj.error(format!("{}: {e}", path.display())))
    }

    /// The BSDF and light of an MTL material (mapping: see [`Scene::from_obj_file`]), built
    /// as synthetic scene objects so that textures go through the material loader.
    fn mtl_material(
        &mut self,
        lib: &Path,
        m: &mtl::MtlMaterial,
    ) -> Result<(Arc<dyn Bsdf>, Option<AreaLight>), SceneError> {
        let loc = Loc {
            file: Arc::new(lib.to_path_buf()),
            line: 0,
        };
        let positive = |c: Option<[f32; 3]>| c.is_some_and(|c| c.iter().any(|&x| x > 0.0));
        let has_diffuse = m.map_kd.is_some() || positive(m.kd) || !positive(m.ks);
        let inner = if has_diffuse {
            if positive(m.ks) {
                self.warnings.push(format!(
                    "{}: material '{}': Ks ignored on a diffuse material",
                    lib.display(),
                    m.name
                ));
            }
            let reflectance = match &m.map_kd {
                Some(file) => Value::Object(Arc::new(Object::synthetic(
                    ObjectKind::Texture,
                    "bitmap",
                    &loc,
                    vec![("filename", Value::String(file.clone()))],
                ))),
                None => Value::Rgb(m.kd.unwrap_or([0.5; 3])),
            };
            Object::synthetic(
                ObjectKind::Bsdf,
                "diffuse",
                &loc,
                vec![("reflectance", reflectance)],
            )
        } else {
            let alpha = (2.0 / (m.ns.unwrap_or(100.0).max(0.0) + 2.0)).sqrt();
            Object::synthetic(
                ObjectKind::Bsdf,
                "roughconductor",
                &loc,
                vec![
                    ("distribution", Value::String("ggx".into())),
                    ("alpha", Value::Float(alpha as f64)),
                    ("material", Value::String("none".into())),
                    ("specular_reflectance", Value::Rgb(m.ks.unwrap_or([0.0; 3]))),
                ],
            )
        };
        let mut two_sided = Object::synthetic(ObjectKind::Bsdf, "twosided", &loc, Vec::new());
        two_sided.children.push(Arc::new(inner));
        let bsdf = self.materials.bsdf(&Arc::new(two_sided))?;
        let light =
            m.ke.filter(|ke| ke.iter().any(|&k| k > 0.0))
                .map(|ke| AreaLight {
                    radiance: TextureParam::Constant(Spectrum::from(ke)),
                    two_sided: true,
                });
        Ok((bsdf, light))
    }
}

/// Point or vector property `name` of `obj`, `default` when unset.
fn point_or(obj: &Object, name: &str, default: Vec3) -> Result<Vec3, SceneError> {
    Ok(obj.vector(name)?.map_or(default, |p| {
        Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
    }))
}

/// The XML tag of an object kind, for error messages.
fn kind_tag(kind: ObjectKind) -> String {
    match kind {
        ObjectKind::ReconstructionFilter => "rfilter".into(),
        // Every other kind's tag is its name in lower case.
        other => format!("{other:?}").to_lowercase(),
    }
}

/// Mitsuba's default BSDF: `diffuse` with reflectance 0.5, or 0 on a shape that emits (as
/// Mitsuba 3's `Shape` does: an area light without a BSDF reflects nothing).
fn default_bsdf(emits: bool) -> Arc<dyn Bsdf> {
    let reflectance = if emits { 0.0 } else { 0.5 };
    Arc::new(Diffuse::new(Arc::new(ConstantTexture(Vec3::splat(
        reflectance,
    )))))
}

fn mesh_error(path: &Path, group: &str, message: String) -> SceneError {
    SceneError::Mesh {
        path: path.to_path_buf(),
        line: None,
        message: format!("group '{group}': {message}"),
    }
}

/// The camera of a bare OBJ scene: a `perspective` sensor with a 40° horizontal field of
/// view, on the `+z` side of the bounding box, looking along `−z` at its centre from the
/// distance at which the bounding sphere fills the view, with `+y` up; a 512×512 `hdrfilm`.
/// A scene without shapes (empty or non-finite bounds) is framed as the box `[−1, 1]³`.
pub fn default_sensor(bounds: (Vec3, Vec3), file: &Path) -> Object {
    let loc = Loc {
        file: Arc::new(PathBuf::from(file)),
        line: 0,
    };
    let (lo, hi) = bounds;
    let framed = lo.is_finite() && hi.is_finite() && lo.cmple(hi).all();
    let (lo, hi) = if framed {
        (lo, hi)
    } else {
        (-Vec3::ONE, Vec3::ONE)
    };
    let center = (lo + hi) * 0.5;
    let radius = ((hi - lo) * 0.5).length().max(1e-3);
    let fov = 40.0f32;
    let dist = radius / (fov.to_radians() * 0.5).sin();
    let origin = center + Vec3::Z * dist;
    let film = Object::synthetic(
        ObjectKind::Film,
        "hdrfilm",
        &loc,
        vec![
            ("width", Value::Integer(512)),
            ("height", Value::Integer(512)),
        ],
    );
    let mut sensor = Object::synthetic(
        ObjectKind::Sensor,
        "perspective",
        &loc,
        vec![
            ("fov", Value::Float(fov as f64)),
            (
                "to_world",
                Value::Transform(look_at(origin, center, Vec3::Y)),
            ),
        ],
    );
    sensor.children.push(Arc::new(film));
    sensor
}

/// Mitsuba's `look_at`: the camera's local `+z` looks from `origin` at `target`, local `+x`
/// is `up × dir` ("left" in Mitsuba's naming).
pub(crate) fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let dir = (target - origin).normalize();
    let left = up.cross(dir).normalize();
    let new_up = dir.cross(left);
    Mat4::from_cols(
        left.extend(0.0),
        new_up.extend(0.0),
        dir.extend(0.0),
        origin.extend(1.0),
    )
}

#[cfg(test)]
mod tests;
