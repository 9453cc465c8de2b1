//! The guide cache: a stored guide loads back equal to the one built, renders the same
//! image bits, and is found again only under the same key; damaged files are errors that
//! lead to a rebuild; the folder stays under its bound.

use proptest::prelude::*;
use skeltrace_guide::cache::{build_cached, CacheError, CacheKey, CacheState, GuideCache};
use skeltrace_guide::grid::VoxelGrid;
use skeltrace_guide::importance::WorldGraph;
use skeltrace_guide::nearest::NO_NODE;
use skeltrace_guide::{GuideOptions, GuideReport, SkeletonGuide};
use skeltrace_render::integrators::{GuidedSampling, GuidingSettings};
use skeltrace_render::job::{load, Loaded};
use skeltrace_render::math::Vec3;
use skeltrace_render::render::{render, RenderBudget, RenderSettings, SceneRadiance};
use skeltrace_render::scene::{Scene, SceneOptions};
use skeltrace_render::sensors::Camera;
use skeltrace_skel::Variant;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "skeltrace-guide-cache-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn corridor() -> Loaded {
    let defines = [("res".to_string(), "12".to_string())];
    load("corridor", &defines, SceneOptions::default()).unwrap()
}

/// Every field of `a` and `b` but the timings, the graph compared node by node (positions
/// and neighbours in order).
fn assert_same_guide(a: &SkeletonGuide, b: &SkeletonGuide) {
    assert_eq!(a.grid, b.grid);
    assert_eq!(a.graph.positions, b.graph.positions);
    for n in 0..a.graph.len() as u32 {
        assert_eq!(a.graph.neighbours(n), b.graph.neighbours(n), "node {n}");
    }
    assert_eq!(a.importance, b.importance);
    assert_eq!(a.nearest, b.nearest);
    assert_same_report(&a.report, &b.report);
}

/// Every field but the timings, floats bit for bit (`Debug` prints them exactly).
fn assert_same_report(a: &GuideReport, b: &GuideReport) {
    let untimed = |r: &GuideReport| {
        format!(
            "{:?}",
            GuideReport {
                timings: Vec::new(),
                ..r.clone()
            }
        )
    };
    assert_eq!(untimed(a), untimed(b));
}

fn render_bits(loaded: &Loaded, guide: SkeletonGuide) -> Vec<u32> {
    let strategy = GuidedSampling::new(Arc::new(guide), GuidingSettings::default()).unwrap();
    let integrator = loaded.path.clone().with_strategy(strategy);
    let radiance = SceneRadiance {
        scene: &loaded.scene,
        integrator: &integrator,
    };
    let settings = RenderSettings::new(RenderBudget::Spp(4));
    let rendered = render(
        &loaded.camera,
        &radiance,
        &settings,
        &AtomicBool::new(false),
        &mut |_| ControlFlow::Continue(()),
    );
    let data = rendered.film.develop().data;
    data.iter().flatten().map(|c| c.to_bits()).collect()
}

#[test]
fn a_stored_guide_loads_equal_and_renders_the_same_bits() {
    let loaded = corridor();
    let (scene, sensor) = (&loaded.scene, &loaded.camera.sensor);
    let cache = GuideCache::new(scratch("roundtrip"), u64::MAX);
    let options = GuideOptions::default();
    let (built, first) = build_cached(scene, sensor, &options, Some(&cache)).unwrap();
    assert_eq!(first.state, CacheState::Miss);
    assert!(first.warnings.is_empty(), "{:?}", first.warnings);
    let path = first.path.clone().unwrap();
    assert!(path.starts_with(cache.dir()) && path.is_file());
    let stages: Vec<_> = built.report.timings.iter().map(|t| t.0).collect();
    assert!(stages.contains(&"skeleton") && stages.contains(&"cache store"));

    let (again, second) = build_cached(scene, sensor, &options, Some(&cache)).unwrap();
    assert_eq!(second.state, CacheState::Hit);
    assert_eq!(second.path.as_deref(), Some(path.as_path()));
    let stages: Vec<_> = again.report.timings.iter().map(|t| t.0).collect();
    assert_eq!(stages, ["cache key", "cache load"]);
    assert_same_guide(&built, &again);

    let fresh = SkeletonGuide::build(scene, sensor, &options).unwrap();
    assert_same_guide(&fresh, &again);
    assert!(built.report.nodes > 1 && built.report.guided_nodes > 0);
    assert_eq!(render_bits(&loaded, fresh), render_bits(&loaded, again));
}

#[test]
fn without_a_cache_nothing_is_read_or_written() {
    let loaded = corridor();
    let options = GuideOptions {
        voxels: Some(24),
        ..Default::default()
    };
    let (_, used) = build_cached(&loaded.scene, &loaded.camera.sensor, &options, None).unwrap();
    assert_eq!(used.state, CacheState::Off);
    assert!(used.path.is_none() && used.warnings.is_empty());
}

/// A scene: a closed room, a box at `box_x`, a sphere light at height `light_y`, the camera
/// at `camera_z` with field of view `fov`.
fn room(box_x: &str, light_y: &str, camera_z: &str, fov: &str, file: &str) -> (Scene, Camera) {
    room_with(box_x, light_y, camera_z, fov, file, "")
}

/// [`room`] with more elements (`extra`).
fn room_with(
    box_x: &str,
    light_y: &str,
    camera_z: &str,
    fov: &str,
    file: &str,
    extra: &str,
) -> (Scene, Camera) {
    let xml = format!(
        r#"<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="{fov}"/>
        <transform name="to_world"><lookat origin="0, 0, {camera_z}" target="0, 0, 1" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
    </sensor>
    <shape type="cube"><transform name="to_world"><scale value="3"/></transform>
        <boolean name="flip_normals" value="true"/><bsdf type="diffuse"/></shape>
    <shape type="cube"><transform name="to_world"><scale value="0.5"/><translate x="{box_x}" y="-1" z="1"/></transform>
        <bsdf type="diffuse"/></shape>
    <shape type="sphere"><point name="center" x="0" y="{light_y}" z="0"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="5"/></emitter></shape>
    {extra}
</scene>"#
    );
    let source = skeltrace_scene::MemorySource::new();
    let root = skeltrace_scene::load_str(&xml, Path::new(file), &[], &source).unwrap();
    let scene = Scene::from_object(&root, Path::new(""), &source, SceneOptions::default()).unwrap();
    let camera = Camera::from_object(scene.sensor.as_ref().unwrap()).unwrap();
    (scene, camera)
}

#[test]
fn every_input_of_the_preprocessing_changes_the_key_and_file_names_do_not() {
    let options = GuideOptions::default();
    let key = |(scene, camera): (Scene, Camera), options: &GuideOptions| {
        CacheKey::new(&scene, &camera.sensor, options).unwrap()
    };
    let base = key(room("1", "2", "-2", "60", "a.xml"), &options);
    assert_eq!(
        base,
        key(room("1", "2", "-2", "60", "b/other.xml"), &options)
    );
    assert_eq!(base, key(room("1.0", "2", "-2", "60", "a.xml"), &options));
    let changed = [
        (
            "geometry moved",
            key(room("1.001", "2", "-2", "60", "a.xml"), &options),
        ),
        (
            "light moved",
            key(room("1", "2.5", "-2", "60", "a.xml"), &options),
        ),
        (
            "sensor moved",
            key(room("1", "2", "-1.9", "60", "a.xml"), &options),
        ),
        (
            "field of view",
            key(room("1", "2", "-2", "61", "a.xml"), &options),
        ),
    ];
    let point = |at: &str, power: &str| {
        let xml = format!(
            r#"<emitter type="point"><point name="position" value="{at}"/>
               <rgb name="intensity" value="{power}"/></emitter>"#
        );
        key(room_with("1", "2", "-2", "60", "a.xml", &xml), &options)
    };
    let lights = [
        ("point light", point("1, 1, 1", "3")),
        ("point light moved", point("1, 1, 1.5", "3")),
        ("point light brighter", point("1, 1, 1", "4")),
    ];
    let scene = || room("1", "2", "-2", "60", "a.xml");
    let variants = [
        (
            "voxels",
            GuideOptions {
                voxels: Some(64),
                ..options
            },
        ),
        (
            "other voxels",
            GuideOptions {
                voxels: Some(65),
                ..options
            },
        ),
        (
            "variant",
            GuideOptions {
                variant: Variant::Paper,
                ..options
            },
        ),
        (
            "pruned",
            GuideOptions {
                variant: Variant::Pruned,
                ..options
            },
        ),
        (
            "lit nodes guided",
            GuideOptions {
                unguided_where_lit: false,
                ..options
            },
        ),
    ];
    let mut all = vec![("base", base)];
    all.extend(changed);
    all.extend(lights);
    all.extend(variants.iter().map(|(what, o)| (*what, key(scene(), o))));
    for (i, (a, ka)) in all.iter().enumerate() {
        for (b, kb) in &all[i + 1..] {
            assert_ne!(ka, kb, "{a} and {b} share a key");
        }
    }
    assert_eq!(base.hex().len(), 64);
}

/// A guide of a random graph, random importance points and a random nearest-node grid.
fn random_guide(nodes: usize, edges: Vec<(usize, usize)>, seed: u64) -> SkeletonGuide {
    let grid = VoxelGrid::over(Vec3::splat(-1.0), Vec3::new(2.0, 1.5, 1.0), 7).unwrap();
    let mut rng = seed;
    let mut next = move || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (rng >> 33) as u32
    };
    let positions: Vec<Vec3> = (0..nodes)
        .map(|_| Vec3::new(next() as f32, -(next() as f32), 1.0 / (1 + next()) as f32))
        .collect();
    let edges: Vec<[u32; 2]> = edges
        .into_iter()
        .map(|(a, b)| [(a % nodes) as u32, (b % nodes) as u32])
        .filter(|[a, b]| a != b)
        .collect();
    let graph = WorldGraph::new(positions, &edges);
    let importance = (0..nodes)
        .map(|_| (next() % 3 != 0).then(|| Vec3::new(next() as f32, 0.5, -0.0)))
        .collect();
    let nearest = (0..grid.len())
        .map(|_| match next() % (nodes as u32 + 1) {
            n if n == nodes as u32 => NO_NODE,
            n => n,
        })
        .collect();
    let report = GuideReport {
        grid: grid.dims,
        voxel_size: grid.voxel,
        nodes,
        edges: edges.len(),
        light_nodes: vec![(next() as usize, next() % nodes as u32)],
        unseen_emitters: vec![3, 1],
        ..Default::default()
    };
    SkeletonGuide {
        grid,
        graph,
        importance,
        nearest,
        report,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Any graph (edges in any order, so each node's neighbours in any order) comes back
    /// with the same neighbours in the same order, and everything else bit for bit.
    #[test]
    fn any_guide_round_trips(
        nodes in 1usize..40,
        edges in proptest::collection::vec((0usize..40, 0usize..40), 0..120),
        seed in any::<u64>(),
    ) {
        let guide = random_guide(nodes, edges, seed);
        let dir = scratch(&format!("prop-{seed}"));
        let cache = GuideCache::new(&dir, u64::MAX);
        let key = CacheKey([7; 32]);
        cache.store(&key, &guide).unwrap();
        let loaded = cache.load(&key).unwrap().unwrap();
        assert_same_guide(&guide, &loaded);
        std::fs::remove_dir_all(dir).unwrap();
    }
}

fn unusable(result: Result<Option<SkeletonGuide>, CacheError>) -> String {
    match result {
        Err(e @ CacheError::Unusable { .. }) => e.to_string(),
        other => panic!("expected an unusable file, got {other:?}"),
    }
}

#[test]
fn truncated_damaged_or_foreign_files_are_errors_never_guides() {
    let guide = random_guide(12, (0..30).map(|i| (i, i * 7 + 1)).collect(), 5);
    let dir = scratch("damaged");
    let cache = GuideCache::new(&dir, u64::MAX);
    let key = CacheKey([3; 32]);
    let path = cache.store(&key, &guide).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    for len in (0..bytes.len()).step_by(7).chain([bytes.len() - 1]) {
        std::fs::write(&path, &bytes[..len]).unwrap();
        unusable(cache.load(&key));
    }
    for i in (0..bytes.len()).step_by(3) {
        let mut damaged = bytes.clone();
        damaged[i] ^= 0x10;
        std::fs::write(&path, &damaged).unwrap();
        let msg = unusable(cache.load(&key));
        assert!(msg.contains(&path.display().to_string()), "{msg}");
    }
    let mut longer = bytes.clone();
    longer.push(0);
    std::fs::write(&path, &longer).unwrap();
    assert!(unusable(cache.load(&key)).contains("damaged"));
    let mut other_version = bytes.clone();
    other_version[8] += 1;
    std::fs::write(&path, &other_version).unwrap();
    assert!(unusable(cache.load(&key)).contains("expected format"));
    std::fs::write(&path, b"P6 an image").unwrap();
    assert!(unusable(cache.load(&key)).contains("not a skeltrace guide"));
    // The same bytes under another key's name are not that key's guide.
    std::fs::write(cache.path(&CacheKey([4; 32])), &bytes).unwrap();
    assert!(unusable(cache.load(&CacheKey([4; 32]))).contains("another key"));
    assert!(cache.load(&CacheKey([5; 32])).unwrap().is_none());
}

#[test]
fn a_damaged_file_warns_and_is_rebuilt() {
    let loaded = corridor();
    let (scene, sensor) = (&loaded.scene, &loaded.camera.sensor);
    let cache = GuideCache::new(scratch("rebuild"), u64::MAX);
    let options = GuideOptions {
        voxels: Some(48),
        ..Default::default()
    };
    let (built, used) = build_cached(scene, sensor, &options, Some(&cache)).unwrap();
    let path = used.path.unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let (rebuilt, used) = build_cached(scene, sensor, &options, Some(&cache)).unwrap();
    assert_eq!(used.state, CacheState::Miss);
    assert_eq!(used.warnings.len(), 1, "{:?}", used.warnings);
    assert!(
        used.warnings[0].contains("truncated"),
        "{:?}",
        used.warnings
    );
    assert_same_guide(&built, &rebuilt);
    assert_eq!(
        std::fs::read(&path).unwrap(),
        bytes,
        "the file is written again"
    );
    let (_, used) = build_cached(scene, sensor, &options, Some(&cache)).unwrap();
    assert_eq!(used.state, CacheState::Hit);
}

#[test]
fn the_folder_keeps_the_most_recently_used_files_within_its_bound() {
    let guide = random_guide(5, vec![(0, 1), (1, 2)], 1);
    let dir = scratch("evict");
    let size = {
        let probe = GuideCache::new(scratch("evict-probe"), u64::MAX);
        std::fs::metadata(probe.store(&CacheKey([0; 32]), &guide).unwrap())
            .unwrap()
            .len()
    };
    let cache = GuideCache::new(&dir, 3 * size);
    let foreign = dir.join("notes.txt");
    std::fs::write(&foreign, vec![0u8; 4 * size as usize]).unwrap();
    let keys: Vec<CacheKey> = (1..=5).map(|i| CacheKey([i; 32])).collect();
    let day = std::time::Duration::from_secs(86_400);
    let now = std::time::SystemTime::now();
    for (i, key) in keys[..3].iter().enumerate() {
        let path = cache.store(key, &guide).unwrap();
        let used = now - day * (10 - i as u32);
        std::fs::File::options()
            .write(true)
            .open(&path)
            .unwrap()
            .set_modified(used)
            .unwrap();
    }
    // Loading the oldest makes it the most recently used.
    assert!(cache.load(&keys[0]).unwrap().is_some());
    cache.store(&keys[3], &guide).unwrap();
    let present: Vec<bool> = keys.iter().map(|k| cache.path(k).exists()).collect();
    assert_eq!(present, [true, false, true, true, false]);
    assert!(foreign.exists(), "files that are not the cache's stay");
    // A file larger than the bound alone is still kept once written.
    let small = GuideCache::new(&dir, 1);
    let path = small.store(&keys[4], &guide).unwrap();
    assert!(path.exists());
    assert!(keys[..4].iter().all(|k| !cache.path(k).exists()));
}

#[test]
fn what_cannot_be_stored_is_an_error_and_leaves_no_file() {
    let mut guide = random_guide(3, vec![(0, 1)], 2);
    guide.graph = WorldGraph::new(guide.graph.positions.clone(), &[[0, 1], [2, 2]]);
    let dir = scratch("loop");
    let cache = GuideCache::new(&dir, u64::MAX);
    let err = cache.store(&CacheKey([9; 32]), &guide).unwrap_err();
    assert!(matches!(err, CacheError::Unstorable { .. }), "{err}");
    assert!(err.to_string().contains("loop edge"), "{err}");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn a_cache_folder_that_cannot_be_written_warns_and_still_guides() {
    let loaded = corridor();
    let dir = scratch("unwritable");
    let not_a_folder = dir.join("file");
    std::fs::write(&not_a_folder, b"").unwrap();
    let cache = GuideCache::new(&not_a_folder, u64::MAX);
    let options = GuideOptions {
        voxels: Some(24),
        ..Default::default()
    };
    let (guide, used) =
        build_cached(&loaded.scene, &loaded.camera.sensor, &options, Some(&cache)).unwrap();
    assert_eq!(used.state, CacheState::Miss);
    assert!(used.path.is_none());
    // Reading fails too (the file's folder is a file), then storing.
    let last = used.warnings.last().expect("a warning");
    assert!(last.contains("not cached"), "{:?}", used.warnings);
    assert!(guide.report.nodes > 0);
}
