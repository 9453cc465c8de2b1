//! A cache of the skeleton guide's preprocessing (issue 14 item 5): a [`SkeletonGuide`] is
//! stored in a file named after the digest of everything it depends on, and loaded instead
//! of rebuilt when the same scene is guided again with the same settings.
//!
//! The key ([`CacheKey::new`]) digests the scene's content (geometry and emitters,
//! [`Scene::content_digest`]), the sensor ([`Sensor::content_digest`]: the void is the part
//! the camera reaches), the [`GuideOptions`], the acceleration backend (whose occlusion
//! answers the visibility tests), the file format's version and the bytes of the running
//! code's file (the executable, or the Python extension module), so that a
//! rebuilt program never trusts a guide an older build computed. File names and dates play
//! no part.
//!
//! The folder ([`GuideCache::from_env`]) is `$SKELTRACE_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/skeltrace/guide`, else `~/.cache/skeltrace/guide`. It is kept under
//! [`DEFAULT_MAX_BYTES`]: after each store, the least recently used files (by modification
//! time, which a load renews) are removed until the rest fit; the file just written stays
//! even when it alone is larger.

mod format;

pub use format::{DecodeError, CRATE_VERSION, FORMAT_VERSION, MAGIC};

use crate::{GuideError, GuideOptions, SkeletonGuide};
use skeltrace_render::digest::ContentHasher;
use skeltrace_render::scene::Scene;
use skeltrace_render::sensors::Sensor;
use skeltrace_skel::Variant;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant, SystemTime};

/// Most bytes the cache folder keeps by default (1 GiB: a 2¹⁹-voxel guide takes about
/// 2 MiB, a 512³ one 512 MiB).
pub const DEFAULT_MAX_BYTES: u64 = 1 << 30;

/// Temporary files older than this are left over from a process that died while storing,
/// and are removed with the least recently used files.
const STALE_TEMPORARY: Duration = Duration::from_secs(3600);

/// The digest that names a guide's cache file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CacheKey(pub [u8; 32]);

impl CacheKey {
    /// The key of the guide [`SkeletonGuide::build`] makes for `scene`, `sensor` and
    /// `options` (see the [module docs](self) for what it digests). `None` when the running
    /// executable cannot be read, which leaves nothing to tell builds apart.
    pub fn new(scene: &Scene, sensor: &Sensor, options: &GuideOptions) -> Option<Self> {
        let mut h = ContentHasher::new("skeltrace guide cache key");
        h.u64(FORMAT_VERSION.into());
        h.str(CRATE_VERSION);
        h.bytes(executable_digest()?);
        h.bytes(&scene.content_digest());
        h.debug(&scene.accel_backend());
        h.bytes(&sensor.content_digest());
        h.u64(options.voxels.map_or(0, |n| n as u64 + 1));
        h.str(match options.variant {
            Variant::Paper => "paper",
            Variant::OnePass => "one-pass",
            Variant::Pruned => "pruned",
        });
        h.u64(options.unguided_where_lit.into());
        Some(Self(h.finish()))
    }

    /// The key in lower-case hexadecimal: the cache file's name.
    pub fn hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// The BLAKE3 digest of the file of the running code ([`code_file`]), computed once.
fn executable_digest() -> Option<&'static [u8; 32]> {
    static DIGEST: OnceLock<Option<[u8; 32]>> = OnceLock::new();
    DIGEST
        .get_or_init(|| {
            let bytes = std::fs::read(code_file()?).ok()?;
            // Tens of megabytes (with line tables): hashed on every core.
            Some(
                *blake3::Hasher::new()
                    .update_rayon(&bytes)
                    .finalize()
                    .as_bytes(),
            )
        })
        .as_ref()
}

/// The file this code was loaded from: the executable, or the shared library that holds it
/// when a program loads it as one (the Python package's extension module, in a Python
/// interpreter whose own executable says nothing of the skeltrace build).
///
/// On Linux, the file mapped at this function's address in `/proc/self/maps`; elsewhere, or
/// when the maps cannot be read, the executable.
fn code_file() -> Option<PathBuf> {
    let here = code_file as fn() -> Option<PathBuf> as usize;
    match std::fs::read_to_string("/proc/self/maps") {
        Ok(maps) => maps.lines().find_map(|line| mapped_file(line, here)),
        Err(_) => std::env::current_exe().ok(),
    }
}

/// The file a line of `/proc/self/maps` maps, when its address range holds `address`.
fn mapped_file(line: &str, address: usize) -> Option<PathBuf> {
    // `start-end perms offset device inode path`, the path (which may hold spaces) last.
    let (range, mut rest) = line.split_once(' ')?;
    let (start, end) = range.split_once('-')?;
    let start = usize::from_str_radix(start, 16).ok()?;
    let end = usize::from_str_radix(end, 16).ok()?;
    if !(start..end).contains(&address) {
        return None;
    }
    for _ in 0..4 {
        rest = rest.trim_start();
        rest = &rest[rest.find(' ')?..];
    }
    let path = rest.trim_start();
    path.starts_with('/').then(|| PathBuf::from(path))
}

/// Why a cache file could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CacheError {
    /// Reading, writing or renaming the file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The failure.
        source: std::io::Error,
    },
    /// The file's content is not a guide this build can use.
    #[error("{}: {}", path.display(), describe(reason))]
    Unusable {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: DecodeError,
    },
    /// The guide has what the format cannot hold (a loop edge, which no skeleton has).
    #[error("{}: cannot store the guide: {what}", path.display())]
    Unstorable {
        /// The file it was to be stored in.
        path: PathBuf,
        /// What the format cannot hold.
        what: String,
    },
}

fn describe(reason: &DecodeError) -> String {
    match reason {
        DecodeError::NotAGuide => "not a skeltrace guide cache file".into(),
        DecodeError::Version {
            format,
            crate_version,
        } => format!(
            "written in format {format} by skeltrace {crate_version}, expected format \
             {FORMAT_VERSION} of skeltrace {CRATE_VERSION}"
        ),
        DecodeError::Corrupt(what) => format!("damaged guide cache file: {what}"),
    }
}

/// A folder of cached guides, kept under a size bound.
#[derive(Clone, Debug)]
pub struct GuideCache {
    dir: PathBuf,
    max_bytes: u64,
}

impl GuideCache {
    /// The cache in `dir` (created when first stored to), keeping at most `max_bytes`.
    pub fn new(dir: impl Into<PathBuf>, max_bytes: u64) -> Self {
        Self {
            dir: dir.into(),
            max_bytes,
        }
    }

    /// The user's cache (see the [module docs](self)) with [`DEFAULT_MAX_BYTES`]; `None`
    /// when neither `SKELTRACE_CACHE_DIR`, `XDG_CACHE_HOME` nor `HOME` is set.
    pub fn from_env() -> Option<Self> {
        let var = |name| {
            std::env::var_os(name)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        let dir = var("SKELTRACE_CACHE_DIR").or_else(|| {
            let base = var("XDG_CACHE_HOME").or_else(|| var("HOME").map(|h| h.join(".cache")));
            base.map(|b| b.join("skeltrace").join("guide"))
        })?;
        Some(Self::new(dir, DEFAULT_MAX_BYTES))
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The file of `key`.
    pub fn path(&self, key: &CacheKey) -> PathBuf {
        self.dir.join(key.hex())
    }

    /// The guide stored under `key`, `None` if there is none. A load renews the file's
    /// modification time (its last use, for the eviction).
    pub fn load(&self, key: &CacheKey) -> Result<Option<SkeletonGuide>, CacheError> {
        let path = self.path(key);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(CacheError::Io { path, source }),
        };
        let guide = format::decode(&key.0, &bytes).map_err(|reason| CacheError::Unusable {
            path: path.clone(),
            reason,
        })?;
        // Only the eviction's order depends on it: a read-only cache still loads.
        let _ = std::fs::File::options()
            .write(true)
            .open(&path)
            .and_then(|f| f.set_modified(SystemTime::now()));
        Ok(Some(guide))
    }

    /// Stores `guide` under `key` (written to a temporary name, then renamed), then evicts
    /// the least recently used files beyond the size bound. Returns the file's path.
    pub fn store(&self, key: &CacheKey, guide: &SkeletonGuide) -> Result<PathBuf, CacheError> {
        let path = self.path(key);
        let bytes = format::encode(&key.0, guide).map_err(|what| CacheError::Unstorable {
            path: path.clone(),
            what,
        })?;
        static STORES: AtomicU64 = AtomicU64::new(0);
        let n = STORES.fetch_add(1, Ordering::Relaxed);
        let tmp = self
            .dir
            .join(format!(".{}.{}-{n}.tmp", key.hex(), std::process::id()));
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| CacheError::Io { path, source }
        };
        std::fs::create_dir_all(&self.dir).map_err(io(&self.dir))?;
        std::fs::write(&tmp, &bytes).map_err(io(&tmp))?;
        if let Err(e) = std::fs::rename(&tmp, &path) {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(&path)(e));
        }
        self.evict(&path);
        Ok(path)
    }

    /// Removes the least recently used cache files until the rest fit in the bound, and
    /// stale temporaries; never `keep`, nor files that are not the cache's. Best effort: a
    /// file that cannot be examined or removed stays.
    fn evict(&self, keep: &Path) {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return;
        };
        let now = SystemTime::now();
        let mut files = Vec::new();
        for entry in entries.flatten() {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            let Ok(meta) = entry.metadata() else { continue };
            let used = meta.modified().unwrap_or(SystemTime::UNIX_EPOCH);
            let path = entry.path();
            if is_temporary_name(&name) {
                if now
                    .duration_since(used)
                    .is_ok_and(|age| age > STALE_TEMPORARY)
                {
                    let _ = std::fs::remove_file(&path);
                }
            } else if is_key_name(&name) && meta.is_file() {
                files.push((used, meta.len(), path));
            }
        }
        files.sort();
        let mut total: u64 = files.iter().map(|f| f.1).sum();
        for (_, len, path) in files {
            if total <= self.max_bytes {
                break;
            }
            if path != keep && std::fs::remove_file(&path).is_ok() {
                total -= len;
            }
        }
    }
}

/// Whether `name` is a cache file's: 64 lower-case hexadecimal digits.
fn is_key_name(name: &str) -> bool {
    name.len() == 64 && name.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f'))
}

/// Whether `name` is one of [`GuideCache::store`]'s temporaries.
fn is_temporary_name(name: &str) -> bool {
    name.strip_prefix('.')
        .and_then(|n| n.get(..64))
        .is_some_and(is_key_name)
        && name.ends_with(".tmp")
}

/// Whether a guide came from the cache.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CacheState {
    /// Loaded from the cache.
    Hit,
    /// Built (and stored, unless storing failed).
    Miss,
    /// Built without the cache.
    Off,
}

impl CacheState {
    /// `hit`, `miss` or `off`, as the sidecar records it.
    pub fn name(self) -> &'static str {
        match self {
            CacheState::Hit => "hit",
            CacheState::Miss => "miss",
            CacheState::Off => "off",
        }
    }
}

/// How [`build_cached`] used the cache.
#[derive(Clone, Debug)]
pub struct CacheUse {
    /// Whether the guide was loaded.
    pub state: CacheState,
    /// The cache file loaded or stored, if any.
    pub path: Option<PathBuf>,
    /// What went wrong with the cache (a damaged file, a folder that cannot be written);
    /// the guide is right all the same, built instead of loaded.
    pub warnings: Vec<String>,
}

/// [`SkeletonGuide::build`] through `cache`: the stored guide of the same key if there is a
/// usable one, else a fresh build, which is then stored. `None` builds without the cache.
///
/// The report's timings are the build's stages on a miss, plus the key's digest and the
/// store; on a hit, the key's digest and the load (what the preprocessing cost this run).
pub fn build_cached(
    scene: &Scene,
    sensor: &Sensor,
    options: &GuideOptions,
    cache: Option<&GuideCache>,
) -> Result<(SkeletonGuide, CacheUse), GuideError> {
    let mut used = CacheUse {
        state: CacheState::Off,
        path: None,
        warnings: Vec::new(),
    };
    let Some(cache) = cache else {
        return SkeletonGuide::build(scene, sensor, options).map(|g| (g, used));
    };
    let t = Instant::now();
    let Some(key) = CacheKey::new(scene, sensor, options) else {
        used.warnings.push(
            "cannot read the running executable to key the guide cache; building without it".into(),
        );
        return SkeletonGuide::build(scene, sensor, options).map(|g| (g, used));
    };
    let key_time = ("cache key", t.elapsed().as_secs_f64());
    let t = Instant::now();
    match cache.load(&key) {
        Ok(Some(mut guide)) => {
            guide.report.timings = vec![key_time, ("cache load", t.elapsed().as_secs_f64())];
            used.state = CacheState::Hit;
            used.path = Some(cache.path(&key));
            return Ok((guide, used));
        }
        Ok(None) => {}
        Err(e) => used.warnings.push(format!("{e}; building the guide again")),
    }
    let mut guide = SkeletonGuide::build(scene, sensor, options)?;
    used.state = CacheState::Miss;
    let t = Instant::now();
    match cache.store(&key, &guide) {
        Ok(path) => used.path = Some(path),
        Err(e) => used.warnings.push(format!("{e}; the guide is not cached")),
    }
    guide.report.timings.push(key_time);
    guide
        .report
        .timings
        .push(("cache store", t.elapsed().as_secs_f64()));
    Ok((guide, used))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_code_file_of_a_test_program_is_its_executable() {
        let exe = std::env::current_exe().unwrap().canonicalize().unwrap();
        assert_eq!(code_file().unwrap().canonicalize().unwrap(), exe);
    }

    #[test]
    fn maps_lines_give_their_file_only_for_their_addresses() {
        let line = "7f00a000-7f00b000 r-xp 00001000 fd:01 4242      /opt/a dir/_skeltrace.abi3.so";
        let file = Some(PathBuf::from("/opt/a dir/_skeltrace.abi3.so"));
        assert_eq!(mapped_file(line, 0x7f00a000), file);
        assert_eq!(mapped_file(line, 0x7f00afff), file);
        assert_eq!(mapped_file(line, 0x7f00b000), None);
        assert_eq!(mapped_file(line, 0x7f009fff), None);
        let anonymous = "7ffd0000-7ffd1000 rw-p 00000000 00:00 0                          [stack]";
        assert_eq!(mapped_file(anonymous, 0x7ffd0000), None);
        assert_eq!(
            mapped_file("7ffd0000-7ffd1000 rw-p 00000000 00:00 0", 0x7ffd0000),
            None
        );
    }
}
