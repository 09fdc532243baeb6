//! Debian 12 ships `libshaderc_combined.a` without glslang and SPIRV-Tools inside
//! it (they are separate packages there). A build script's own `rustc-link-lib`
//! lines never reach the build-script binary that uses shaderc, so the main
//! crate's `build.rs` depends on this crate, and this crate names the archives.
//!
//! On systems whose `libshaderc_combined.a` is self-contained (upstream builds,
//! `build-from-source`), set `VKWAVE_SHADERC_SELF_CONTAINED=1` to skip this.

use std::path::{Path, PathBuf};

const ARCHIVES: &[&str] = &[
    "glslang",
    "MachineIndependent",
    "GenericCodeGen",
    "OSDependent",
    "OGLCompiler",
    "SPIRV",
    "SPIRV-Tools-opt",
    "SPIRV-Tools",
];

fn main() {
    println!("cargo:rerun-if-env-changed=VKWAVE_SHADERC_SELF_CONTAINED");
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    if std::env::var_os("VKWAVE_SHADERC_SELF_CONTAINED").is_some() {
        return;
    }
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(d) = std::env::var_os("SHADERC_LIB_DIR") {
        dirs.push(PathBuf::from(d));
    }
    dirs.push(PathBuf::from("/usr/lib/x86_64-linux-gnu"));
    dirs.push(PathBuf::from("/usr/lib/aarch64-linux-gnu"));
    dirs.push(PathBuf::from("/usr/lib64"));
    dirs.push(PathBuf::from("/usr/lib"));
    dirs.push(PathBuf::from("/usr/local/lib"));
    let found = dirs
        .iter()
        .find(|d| Path::new(d).join("libglslang.a").exists());
    let Some(dir) = found else {
        panic!(
            "static glslang archives not found (looked for libglslang.a in {dirs:?}). \
             On Debian/Ubuntu: apt-get install glslang-dev spirv-tools libshaderc-dev"
        );
    };
    println!("cargo:rustc-link-search=native={}", dir.display());
    for a in ARCHIVES {
        if dir.join(format!("lib{a}.a")).exists() {
            println!("cargo:rustc-link-lib=static={a}");
        }
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
}
