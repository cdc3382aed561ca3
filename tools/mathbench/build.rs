//! On the Cortex-M4F: link with cortex-m-rt's link.x and the firmware's memory.x
//! (fsw/firmware/memory.x, QEMU mps2-an386). Nothing on the host.
use std::{env, fs, path::PathBuf};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=../../fsw/firmware/memory.x");
    if env::var("TARGET").is_ok_and(|t| t.starts_with("thumb")) {
        let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
        fs::copy("../../fsw/firmware/memory.x", out.join("memory.x")).expect("copy memory.x");
        println!("cargo:rustc-link-search={}", out.display());
        println!("cargo:rustc-link-arg-bins=-Tlink.x");
    }
}
