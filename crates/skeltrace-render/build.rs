//! With the cargo feature `embree`, links Intel Embree 3 (`libembree3`), looked for in
//! `EMBREE_DIR/lib` (or `EMBREE_DIR`) and the system library folders; without the feature,
//! does nothing, so machines without Embree build as before.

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
            eprintln!(
                "error: the `embree` feature needs Embree 3, but {LIBRARY} is not in any of: {}.\n\
                 Install it (Debian: `apt-get install libembree-dev`), or set EMBREE_DIR to \
                 its installation prefix, or build without `--features embree`.",
                searched.join(", ")
            );
            std::process::exit(1);
        }
    }
}
