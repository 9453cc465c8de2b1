//! With the cargo feature `embree`, links Intel Embree 3 (`libembree3`), looked for in
//! `EMBREE_DIR/lib` (or `EMBREE_DIR`) and the system library folders, and checks that the
//! installed `rtcore_config.h` has the configuration the hand-written declarations of
//! `src/accel/embree/ffi.rs` assume; without the feature, does nothing, so machines without
//! Embree build as before.

use std::path::PathBuf;

const LIBRARY: &str = "libembree3.so";

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=EMBREE_DIR");
    if std::env::var_os("CARGO_FEATURE_EMBREE").is_none() {
        return;
    }
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(root) = std::env::var_os("EMBREE_DIR") {
        let root = PathBuf::from(root);
        dirs.push(root.join("lib"));
        dirs.push(root);
    }
    let multiarch = format!(
        "/usr/lib/{}-linux-gnu",
        std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default()
    );
    for dir in [
        multiarch.as_str(),
        "/usr/lib",
        "/usr/local/lib",
        "/usr/lib64",
    ] {
        dirs.push(PathBuf::from(dir));
    }
    match dirs.iter().find(|d| d.join(LIBRARY).exists()) {
        Some(dir) => {
            println!("cargo:rustc-link-search=native={}", dir.display());
            println!("cargo:rustc-link-lib=dylib=embree3");
        }
        None => {
            let searched: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
            fail(&format!(
                "the `embree` feature needs Embree 3, but {LIBRARY} is not in any of: {}.\n\
                 Install it (Debian: `apt-get install libembree-dev`), or set EMBREE_DIR to \
                 its installation prefix, or build without `--features embree`.",
                searched.join(", ")
            ));
        }
    }
    check_config();
}

/// The layouts in `ffi.rs` (`RTCIntersectContext`, `RTCHit`) depend on two settings of
/// Embree's build: one instance level, no minimum curve width.
fn check_config() {
    let mut headers = vec![
        PathBuf::from("/usr/include"),
        PathBuf::from("/usr/local/include"),
    ];
    if let Some(root) = std::env::var_os("EMBREE_DIR") {
        headers.insert(0, PathBuf::from(root).join("include"));
    }
    let Some(path) = headers
        .iter()
        .map(|d| d.join("embree3/rtcore_config.h"))
        .find(|p| p.exists())
    else {
        println!(
            "cargo:warning=embree3/rtcore_config.h not found; assuming Debian's configuration"
        );
        return;
    };
    println!("cargo:rerun-if-changed={}", path.display());
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    let define = |name: &str| {
        text.lines().find_map(|l| {
            let mut words = l.split_whitespace();
            (words.next() == Some("#define") && words.next() == Some(name))
                .then(|| words.next().unwrap_or("").to_string())
        })
    };
    for (name, want) in [
        ("RTC_VERSION_MAJOR", "3"),
        ("RTC_MAX_INSTANCE_LEVEL_COUNT", "1"),
        ("EMBREE_MIN_WIDTH", "0"),
    ] {
        let found = define(name);
        if found.as_deref() != Some(want) {
            fail(&format!(
                "{}: {name} is {}, but skeltrace's Embree declarations need {want} \
                 (Debian's libembree-dev 3.13 has it)",
                path.display(),
                found.as_deref().unwrap_or("undefined")
            ));
        }
    }
}

fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    std::process::exit(1);
}
