//! Turning the scene tree's `<bsdf>` and `<texture>` objects into renderable BSDFs.
//!
//! A [`MaterialLoader`] builds each plugin from its properties, with Mitsuba 3's names and
//! defaults. A BSDF or texture referenced from several places (`<ref id="..."/>`) is built once:
//! objects are cached by identity, and image files by path. Unknown plugins and properties are
//! errors that name the file and line, or, when the loader is lenient, warnings with a
//! fallback (a grey diffuse BSDF, the property's default).

use crate::bsdfs::microfacet::{MicrofacetDistribution, MicrofacetType};
use crate::bsdfs::roughplastic::CoatingTables;
use crate::bsdfs::{
    BlendBsdf, Bsdf, BumpMap, Conductor, Dielectric, Diffuse, Mask, NormalMap, Plastic,
    RoughConductor, RoughDielectric, RoughPlastic, ThinDielectric, TwoSided,
};
use crate::image_io::{self, TexelImage};
use crate::math::{Spectrum, Vec3};
use crate::textures::{BitmapTexture, Checkerboard, ConstantTexture, Texture};
use skeltrace_scene::{resolve, Object, ObjectKind, SceneError, Value};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

/// The BSDF plugins the loader can build.
pub const SUPPORTED_BSDFS: &[&str] = &[
    "diffuse",
    "twosided",
    "conductor",
    "roughconductor",
    "dielectric",
    "roughdielectric",
    "thindielectric",
    "plastic",
    "roughplastic",
    "blendbsdf",
    "mask",
    "null",
    "bumpmap",
    "normalmap",
];

/// The texture plugins the loader can build.
pub const SUPPORTED_TEXTURES: &[&str] = &["bitmap", "checkerboard"];

/// Builds BSDFs and textures from scene objects, caching shared ones.
#[derive(Debug)]
pub struct MaterialLoader {
    base_dir: PathBuf,
    lenient: bool,
    /// Built BSDFs by object identity; the `Arc<Object>` keeps the address from being reused.
    bsdfs: HashMap<usize, (Arc<Object>, Arc<dyn Bsdf>)>,
    textures: HashMap<usize, (Arc<Object>, Arc<dyn Texture>)>,
    /// Images by path and `raw` flag, 8-bit ones as codes (see [`image_io::read_texels`]).
    bitmaps: HashMap<(PathBuf, bool), Arc<TexelImage>>,
    /// Rough coatings by (distribution, roughness bits, IOR bits).
    coatings: HashMap<(MicrofacetType, u32, u32), Arc<CoatingTables>>,
    /// Problems that were tolerated because the loader is lenient, in the order met.
    pub warnings: Vec<String>,
}

impl MaterialLoader {
    /// A loader resolving relative file names against `base_dir` (the scene file's folder).
    /// With `lenient`, unsupported plugins and unknown properties are warnings, not errors.
    pub fn new(base_dir: impl Into<PathBuf>, lenient: bool) -> Self {
        Self {
            base_dir: base_dir.into(),
            lenient,
            bsdfs: HashMap::new(),
            textures: HashMap::new(),
            bitmaps: HashMap::new(),
            coatings: HashMap::new(),
            warnings: Vec::new(),
        }
    }

    /// The BSDF described by `obj` (a `<bsdf>` object), built once per object.
    pub fn bsdf(&mut self, obj: &Arc<Object>) -> Result<Arc<dyn Bsdf>, SceneError> {
        let key = Arc::as_ptr(obj) as usize;
        if let Some((_, bsdf)) = self.bsdfs.get(&key) {
            return Ok(bsdf.clone());
        }
        if obj.kind != ObjectKind::Bsdf {
            return Err(obj.error(format!("expected a <bsdf>, found a {:?}", obj.kind)));
        }
        let bsdf: Arc<dyn Bsdf> = match obj.plugin.as_str() {
            "diffuse" => Arc::new(Diffuse::from_object(obj, self)?),
            "twosided" => TwoSided::from_object(obj, self)?,
            "conductor" => Arc::new(Conductor::from_object(obj, self)?),
            "roughconductor" => Arc::new(RoughConductor::from_object(obj, self)?),
            "dielectric" => Arc::new(Dielectric::from_object(obj, self)?),
            "roughdielectric" => Arc::new(RoughDielectric::from_object(obj, self)?),
            "thindielectric" => Arc::new(ThinDielectric::from_object(obj, self)?),
            "blendbsdf" => Arc::new(BlendBsdf::from_object(obj, self)?),
            "mask" => Arc::new(Mask::from_object(obj, self)?),
            "null" => Arc::new(null_bsdf(obj, self)?),
            "plastic" => Arc::new(Plastic::from_object(obj, self)?),
            "roughplastic" => Arc::new(RoughPlastic::from_object(obj, self)?),
            "bumpmap" => Arc::new(BumpMap::from_object(obj, self)?),
            "normalmap" => Arc::new(NormalMap::from_object(obj, self)?),
            other => {
                let message = format!(
                    "unsupported BSDF plugin '{other}' (supported: {})",
                    SUPPORTED_BSDFS.join(", ")
                );
                if !self.lenient {
                    return Err(obj.error(message));
                }
                self.warn(obj, format!("{message}; using a grey diffuse BSDF"));
                Arc::new(Diffuse::new(Arc::new(ConstantTexture(Vec3::splat(0.5)))))
            }
        };
        self.bsdfs.insert(key, (obj.clone(), bsdf.clone()));
        Ok(bsdf)
    }

    /// Property `name` of `owner` as a texture: an `<rgb>`/`<spectrum>` or `<float>` becomes
    /// a constant, a nested or referenced `<texture>` is built (once); `default` when unset.
    pub fn texture(
        &mut self,
        owner: &Object,
        name: &str,
        default: Spectrum,
    ) -> Result<Arc<dyn Texture>, SceneError> {
        match owner.value(name) {
            None => Ok(Arc::new(ConstantTexture(default))),
            Some(Value::Object(tex)) if tex.kind == ObjectKind::Texture => {
                self.texture_object(tex, default)
            }
            Some(_) => {
                let c = owner.rgb(name)?.map_or(default, Vec3::from_array);
                Ok(Arc::new(ConstantTexture(c)))
            }
        }
    }

    /// The texture `obj` (a `<texture>` object), built once; `default` stands in for an
    /// unsupported plugin with a lenient loader.
    pub fn texture_object(
        &mut self,
        obj: &Arc<Object>,
        default: Spectrum,
    ) -> Result<Arc<dyn Texture>, SceneError> {
        let key = Arc::as_ptr(obj) as usize;
        if let Some((_, tex)) = self.textures.get(&key) {
            return Ok(tex.clone());
        }
        let tex: Arc<dyn Texture> = match obj.plugin.as_str() {
            "bitmap" => Arc::new(BitmapTexture::from_object(obj, self)?),
            "checkerboard" => Arc::new(Checkerboard::from_object(obj, self)?),
            other => {
                let message = format!(
                    "unsupported texture plugin '{other}' (supported: {})",
                    SUPPORTED_TEXTURES.join(", ")
                );
                if !self.lenient {
                    return Err(obj.error(message));
                }
                self.warn(obj, format!("{message}; using the constant {default}"));
                Arc::new(ConstantTexture(default))
            }
        };
        self.textures.insert(key, (obj.clone(), tex.clone()));
        Ok(tex)
    }

    /// The image `filename` (relative to the scene's folder), read once per path and mode.
    pub fn bitmap(
        &mut self,
        owner: &Object,
        filename: &str,
        raw: bool,
    ) -> Result<Arc<TexelImage>, SceneError> {
        let path = resolve(&self.base_dir, filename);
        if let Some(img) = self.bitmaps.get(&(path.clone(), raw)) {
            return Ok(img.clone());
        }
        let img = image_io::read_texels(&path, raw).map_err(|e| owner.error(e.to_string()))?;
        let img = Arc::new(img);
        self.bitmaps.insert((path, raw), img.clone());
        Ok(img)
    }

    /// The precomputed scattering of a rough dielectric coating, computed once per
    /// distribution, roughness and IOR (it takes a noticeable fraction of a second).
    pub(crate) fn coating_tables(
        &mut self,
        distr: &MicrofacetDistribution,
        eta: f32,
    ) -> Arc<CoatingTables> {
        let key = (distr.kind, distr.alpha_u.to_bits(), eta.to_bits());
        self.coatings
            .entry(key)
            .or_insert_with(|| Arc::new(CoatingTables::compute(distr, eta)))
            .clone()
    }

    /// The `count` BSDFs nested in the wrapper `obj` (see [`nested_bsdf_objects`]), built,
    /// after checking that `obj` sets no property outside `known` and those BSDFs.
    pub fn nested_bsdfs(
        &mut self,
        obj: &Object,
        known: &[&str],
        count: usize,
    ) -> Result<Vec<Arc<dyn Bsdf>>, SceneError> {
        let nested = nested_bsdf_objects(obj);
        let mut names = known.to_vec();
        names.extend(nested.iter().filter_map(|(name, _)| *name));
        self.check_properties(obj, &names)?;
        if nested.len() != count {
            return Err(obj.error(format!(
                "expected {count} nested BSDF{}, found {}",
                if count == 1 { "" } else { "s" },
                nested.len()
            )));
        }
        nested.iter().map(|(_, o)| self.bsdf(o)).collect()
    }

    /// Checks that `obj` sets no property outside `known` (Mitsuba rejects unused ones, which
    /// are usually misspellings); with a lenient loader, a warning instead.
    pub fn check_properties(&mut self, obj: &Object, known: &[&str]) -> Result<(), SceneError> {
        for (name, _, _) in &obj.props.entries {
            if known.contains(&name.as_str()) {
                continue;
            }
            let message = if known.is_empty() {
                "this plugin takes no properties".to_string()
            } else {
                format!("unknown property (expected one of: {})", known.join(", "))
            };
            // Property names are unique, so the error is located at this entry.
            let err = obj.property_error(name, message);
            if !self.lenient {
                return Err(err);
            }
            self.warnings.push(format!("{err}; ignored"));
        }
        Ok(())
    }

    fn warn(&mut self, obj: &Object, message: String) {
        self.warnings
            .push(format!("{}: {}: {message}", obj.loc, obj.plugin));
    }
}

/// Mitsuba's `null` BSDF (`obj`, which takes no properties), a surface that is not there:
/// rays pass straight through it with weight 1 (a delta event along `-wo`), it reflects
/// nothing and lets everything through ([`Bsdf::null_transmission`] 1). It is a [`Mask`] of
/// opacity 0. Its masked BSDF is never reached; a smooth conductor is chosen because it has
/// no lobe with a density, so that the mask's flags are a delta lobe only and the integrator
/// does no next-event estimation there, as Mitsuba's. As in Mitsuba, a null surface stops
/// shadow rays and each crossing counts as a bounce toward `max_depth`.
fn null_bsdf(obj: &Object, loader: &mut MaterialLoader) -> Result<Mask, SceneError> {
    loader.check_properties(obj, &[])?;
    let never_reached = Object::synthetic(ObjectKind::Bsdf, "conductor", &obj.loc, Vec::new());
    let nested = Conductor::from_object(&never_reached, loader)?;
    Ok(Mask::new(
        Arc::new(ConstantTexture(Vec3::ZERO)),
        Arc::new(nested),
    ))
}

/// The BSDFs nested in `obj`, in file order, each with its property name if it has one: Mitsuba
/// takes a wrapper's nested BSDFs whether they are unnamed children (or `<ref>`s) or named
/// properties.
pub fn nested_bsdf_objects(obj: &Object) -> Vec<(Option<&str>, &Arc<Object>)> {
    nested_objects(obj, ObjectKind::Bsdf)
}

/// The objects of `kind` nested in `obj`, named (with their property name) or not, in file
/// order.
pub fn nested_objects(obj: &Object, kind: ObjectKind) -> Vec<(Option<&str>, &Arc<Object>)> {
    let named = obj
        .props
        .entries
        .iter()
        .filter_map(|(name, value, loc)| match value {
            Value::Object(o) if o.kind == kind => Some((loc.line, Some(name.as_str()), o)),
            _ => None,
        });
    let unnamed = obj.children_of(kind).map(|o| (o.loc.line, None, o));
    let mut all: Vec<_> = named.chain(unnamed).collect();
    all.sort_by_key(|(line, _, _)| *line);
    all.into_iter().map(|(_, name, o)| (name, o)).collect()
}

/// String property `name` of `obj` as one of `options`, `default` when unset; an error listing
/// the options otherwise.
pub fn choice<T: Copy>(
    obj: &Object,
    name: &str,
    options: &[(&str, T)],
    default: T,
) -> Result<T, SceneError> {
    let Some(value) = obj.string(name)? else {
        return Ok(default);
    };
    options
        .iter()
        .find(|(n, _)| *n == value)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            let names: Vec<_> = options.iter().map(|(n, _)| *n).collect();
            obj.property_error(
                name,
                format!("'{value}' is not one of: {}", names.join(", ")),
            )
        })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::interaction::SurfaceInteraction;
    use crate::math::Vec2;
    use skeltrace_scene::Loc;

    /// A scene object built in code, as the XML parser would produce it.
    pub(crate) fn object(kind: ObjectKind, plugin: &str, props: Vec<(&str, Value)>) -> Object {
        let loc = Loc {
            file: Arc::new(PathBuf::from("test.xml")),
            line: 7,
        };
        Object::synthetic(kind, plugin, &loc, props)
    }

    /// A surface interaction at texture coordinates `uv`.
    pub(crate) fn si_at(uv: Vec2) -> SurfaceInteraction {
        SurfaceInteraction::at_uv(uv)
    }

    #[test]
    fn referenced_bsdfs_are_built_once() {
        let mut loader = MaterialLoader::new(".", false);
        let shared = Arc::new(object(ObjectKind::Bsdf, "diffuse", vec![]));
        let mut outer = object(ObjectKind::Bsdf, "twosided", vec![]);
        outer.children = vec![shared.clone()];
        let outer = Arc::new(outer);
        let a = loader.bsdf(&outer).unwrap();
        let b = loader.bsdf(&outer).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        let inner1 = loader.bsdf(&shared).unwrap();
        let inner2 = loader.bsdf(&shared).unwrap();
        assert!(Arc::ptr_eq(&inner1, &inner2));
        assert_eq!(loader.bsdfs.len(), 2);
    }

    #[test]
    fn rough_coatings_are_computed_once_per_parameters() {
        let mut loader = MaterialLoader::new(".", false);
        let plastic = |alpha: f64, rgb: [f32; 3]| {
            Arc::new(object(
                ObjectKind::Bsdf,
                "roughplastic",
                vec![
                    ("distribution", Value::String("ggx".into())),
                    ("alpha", Value::Float(alpha)),
                    ("diffuse_reflectance", Value::Rgb(rgb)),
                ],
            ))
        };
        let (a, b) = (plastic(0.2, [0.1; 3]), plastic(0.2, [0.9; 3]));
        let (fa, fb) = (loader.bsdf(&a).unwrap(), loader.bsdf(&b).unwrap());
        assert_eq!(loader.coatings.len(), 1);
        loader.bsdf(&plastic(0.3, [0.1; 3])).unwrap();
        assert_eq!(loader.coatings.len(), 2);
        // Shared tables, distinct materials.
        let (wo, wi) = (Vec3::Z, Vec3::new(0.6, 0.0, 0.8));
        let si = si_at(Vec2::ZERO);
        assert!(fa.eval(&si, wo, wi).x < fb.eval(&si, wo, wi).x);
    }

    #[test]
    fn unsupported_plugins_are_errors_or_lenient_fallbacks() {
        let obj = Arc::new(object(ObjectKind::Bsdf, "hair", vec![]));
        let err = MaterialLoader::new(".", false)
            .bsdf(&obj)
            .unwrap_err()
            .to_string();
        assert!(err.contains("test.xml:7"), "{err}");
        assert!(err.contains("'hair'") && err.contains("diffuse"), "{err}");
        let mut lenient = MaterialLoader::new(".", true);
        let bsdf = lenient.bsdf(&obj).unwrap();
        assert_eq!(lenient.warnings.len(), 1);
        let (wo, wi) = (Vec3::Z, Vec3::new(0.6, 0.0, 0.8));
        let f = bsdf.eval(&si_at(Vec2::ZERO), wo, wi);
        assert!(
            (f - Vec3::splat(0.5 * 0.8 / std::f32::consts::PI))
                .abs()
                .max_element()
                < 1e-6
        );
    }

    #[test]
    fn null_surfaces_let_every_ray_through_untouched() {
        let obj = Arc::new(object(ObjectKind::Bsdf, "null", vec![]));
        let bsdf = MaterialLoader::new(".", false).bsdf(&obj).unwrap();
        let flags = bsdf.flags();
        assert!(flags.delta && !flags.smooth, "{flags:?}");
        let mut rng = crate::chi2::Pcg32::new(9);
        for _ in 0..200 {
            use crate::sampler::Sampler;
            let si = si_at(rng.next_2d());
            let wo = crate::emitters::uniform_sphere(rng.next_2d());
            let s = bsdf.sample(&si, wo, rng.next_1d(), rng.next_2d()).unwrap();
            assert!(s.delta && (s.wi + wo).length() < 1e-6 && s.weight == Spectrum::ONE);
            let wi = crate::emitters::uniform_sphere(rng.next_2d());
            assert_eq!(bsdf.eval(&si, wo, wi), Spectrum::ZERO);
            assert_eq!(bsdf.pdf(&si, wo, wi), 0.0);
            assert_eq!(bsdf.null_transmission(&si, wo), Spectrum::ONE);
        }
        let with_prop = object(
            ObjectKind::Bsdf,
            "null",
            vec![("opacity", Value::Float(1.0))],
        );
        let err = MaterialLoader::new(".", false).bsdf(&Arc::new(with_prop));
        assert!(err.unwrap_err().to_string().contains("no properties"));
    }

    #[test]
    fn unknown_properties_and_bad_choices_are_located() {
        let obj = Arc::new(object(
            ObjectKind::Bsdf,
            "diffuse",
            vec![("reflectanse", Value::Float(0.3))],
        ));
        let err = MaterialLoader::new(".", false)
            .bsdf(&obj)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("test.xml:7")
                && err.contains("reflectanse")
                && err.contains("reflectance"),
            "{err}"
        );
        let mut lenient = MaterialLoader::new(".", true);
        lenient.bsdf(&obj).unwrap();
        assert_eq!(lenient.warnings.len(), 1);

        let tex = object(
            ObjectKind::Texture,
            "bitmap",
            vec![("filter_type", Value::String("cubic".into()))],
        );
        let err = choice(&tex, "filter_type", &[("bilinear", 0), ("nearest", 1)], 0)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("'cubic'") && err.contains("bilinear, nearest"),
            "{err}"
        );
    }

    #[test]
    fn textures_from_values_and_objects() {
        let mut loader = MaterialLoader::new(".", false);
        let checker = Arc::new(object(
            ObjectKind::Texture,
            "checkerboard",
            vec![("color1", Value::Rgb([0.9, 0.1, 0.2]))],
        ));
        let owner = object(
            ObjectKind::Bsdf,
            "diffuse",
            vec![
                ("a", Value::Float(0.25)),
                ("b", Value::Rgb([0.1, 0.2, 0.3])),
                ("c", Value::Object(checker.clone())),
                ("d", Value::Bool(true)),
            ],
        );
        let si = si_at(Vec2::new(0.7, 0.2));
        let t = |l: &mut MaterialLoader, n| l.texture(&owner, n, Vec3::splat(0.5)).unwrap();
        assert_eq!(t(&mut loader, "a").eval(&si), Vec3::splat(0.25));
        assert_eq!(t(&mut loader, "b").eval(&si), Vec3::new(0.1, 0.2, 0.3));
        assert_eq!(t(&mut loader, "c").eval(&si), Vec3::new(0.9, 0.1, 0.2));
        assert_eq!(t(&mut loader, "unset").eval(&si), Vec3::splat(0.5));
        assert!(Arc::ptr_eq(&t(&mut loader, "c"), &t(&mut loader, "c")));
        let err = loader
            .texture(&owner, "d", Vec3::ZERO)
            .unwrap_err()
            .to_string();
        assert!(err.contains("property 'd'"), "{err}");
    }

    #[test]
    fn missing_bitmaps_name_the_file() {
        let tex = Arc::new(object(
            ObjectKind::Texture,
            "bitmap",
            vec![("filename", Value::String("nope/missing.png".into()))],
        ));
        let owner = object(
            ObjectKind::Bsdf,
            "diffuse",
            vec![("reflectance", Value::Object(tex))],
        );
        let err = MaterialLoader::new("/scenes", false)
            .texture(&owner, "reflectance", Vec3::ZERO)
            .unwrap_err()
            .to_string();
        assert!(err.contains("/scenes/nope/missing.png"), "{err}");
    }

    /// Every BSDF object of a scene tree: top-level, nested in shapes or in other BSDFs.
    fn bsdf_objects(obj: &Arc<Object>, out: &mut Vec<Arc<Object>>) {
        if obj.kind == ObjectKind::Bsdf {
            out.push(obj.clone());
        }
        let named = obj.props.entries.iter().filter_map(|(_, v, _)| match v {
            Value::Object(o) => Some(o),
            _ => None,
        });
        for child in obj.children.iter().chain(named) {
            bsdf_objects(child, out);
        }
    }

    #[test]
    fn veach_ajar_materials_load() {
        let path = &skeltrace_testdata::require_shared!("scenes/veach-ajar/scene.xml");
        let scene = Arc::new(skeltrace_scene::load_file(path, &[]).unwrap());
        let mut objects = Vec::new();
        bsdf_objects(&scene, &mut objects);
        let mut loader = MaterialLoader::new(skeltrace_scene::base_dir(path), false);
        let mut plugins = std::collections::BTreeSet::new();
        for obj in &objects {
            loader.bsdf(obj).unwrap_or_else(|e| panic!("{e}"));
            plugins.insert(obj.plugin.as_str());
        }
        assert!(loader.warnings.is_empty(), "{:?}", loader.warnings);
        let want = ["dielectric", "diffuse", "roughconductor", "twosided"];
        assert_eq!(plugins.into_iter().collect::<Vec<_>>(), want);
        // Three distinct JPEG textures, each read once as 8-bit codes, sRGB-decoded into
        // [0, 1].
        assert_eq!(loader.bitmaps.len(), 3);
        for img in loader.bitmaps.values() {
            let TexelImage::Paletted(img) = &**img else {
                panic!("an 8-bit JPEG held as floats");
            };
            let flat = || {
                img.codes
                    .iter()
                    .flatten()
                    .map(|&c| img.table[usize::from(c)])
            };
            assert!(flat().all(|v| (0.0..=1.0).contains(&v)));
            assert!(flat().any(|v| v > 0.05) && flat().any(|v| v < 0.95));
        }
    }

    /// An image is read once per path and `raw` flag, however many textures use it, and
    /// the flag gives the raw or the sRGB-decoded values.
    #[test]
    fn bitmaps_are_read_once_per_path_and_mode() {
        let dir = std::env::temp_dir().join(format!("skeltrace-bitmaps-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let rgb = image::RgbImage::from_fn(4, 2, |x, y| {
            image::Rgb([60 * x + 30 * y, 255 - 20 * x, 7 * y].map(|c| c as u8))
        });
        rgb.save(dir.join("c.png")).unwrap();
        let owner = object(ObjectKind::Texture, "bitmap", vec![]);
        let mut loader = MaterialLoader::new(&dir, false);
        let mut load = |raw| loader.bitmap(&owner, "c.png", raw).unwrap();
        let (srgb, raw) = (load(false), load(true));
        assert!(Arc::ptr_eq(&srgb, &load(false)) && Arc::ptr_eq(&raw, &load(true)));
        for (i, codes) in rgb.pixels().enumerate() {
            let v = codes.0.map(|c| f32::from(c) / 255.0);
            assert_eq!(raw.get(i), v);
            assert_eq!(srgb.get(i), v.map(image_io::srgb_to_linear));
        }
        assert_eq!(loader.bitmaps.len(), 2);
    }

    /// The XML snippets in the plugins' documentation are valid scenes that the loader builds
    /// (the bitmap example's image does not exist, so it must fail by naming that file).
    #[test]
    fn documentation_snippets_load() {
        let sources = [
            include_str!("bsdfs/diffuse.rs"),
            include_str!("bsdfs/twosided.rs"),
            include_str!("bsdfs/conductor.rs"),
            include_str!("bsdfs/roughconductor.rs"),
            include_str!("bsdfs/dielectric.rs"),
            include_str!("bsdfs/plastic.rs"),
            include_str!("bsdfs/roughplastic.rs"),
            include_str!("bsdfs/roughdielectric.rs"),
            include_str!("bsdfs/thindielectric.rs"),
            include_str!("bsdfs/blendbsdf.rs"),
            include_str!("bsdfs/mask.rs"),
            include_str!("textures/checkerboard.rs"),
            include_str!("textures/bitmap.rs"),
        ];
        for src in sources {
            let doc: String = src
                .lines()
                .take_while(|l| l.starts_with("//!"))
                .map(|l| l.trim_start_matches("//!").trim_start())
                .collect::<Vec<_>>()
                .join("\n");
            let start = doc.find("```xml").expect("an XML example") + "```xml".len();
            let snippet = &doc[start..start + doc[start..].find("```").unwrap()];
            let snippet = if snippet.trim_start().starts_with("<texture") {
                format!("<bsdf type=\"diffuse\">{snippet}</bsdf>")
            } else {
                snippet.to_string()
            };
            let xml = format!("<scene version=\"3.0.0\">{snippet}</scene>");
            let path = std::path::Path::new("/nowhere/doc.xml");
            let scene = skeltrace_scene::load_str(&xml, path, &[], &skeltrace_scene::FsSource)
                .unwrap_or_else(|e| panic!("{e}\n{xml}"));
            let bsdf = scene.children_of(ObjectKind::Bsdf).next().unwrap().clone();
            let mut loader = MaterialLoader::new("/nowhere", false);
            match loader.bsdf(&bsdf) {
                Ok(_) => assert!(!xml.contains("bitmap"), "{xml}"),
                Err(e) => {
                    let e = e.to_string();
                    assert!(
                        xml.contains("bitmap") && e.contains("wood.jpg"),
                        "{e}\n{xml}"
                    );
                }
            }
        }
    }
}
