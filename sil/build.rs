//! Build script of the SIL harness.
//!
//! 1. `SIL_GIT_REVISION`: `git rev-parse HEAD`, with `-dirty` appended when
//!    `git status --porcelain` reports anything; `unknown` when git or the repository is
//!    unavailable (e.g. a source tarball). An explicit `SIL_GIT_REVISION` in the build
//!    environment wins (for builds from a tarball that know their revision).
//! 2. `$OUT_DIR/builtin_scenarios.rs`: the list of built-in scenarios, one per
//!    `scenarios/*.toml`, sorted by name and embedded with `include_str!`.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let manifest_dir =
        PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let out_dir = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    println!("cargo:rerun-if-changed=build.rs");
    git_revision(&manifest_dir);
    builtin_scenarios(&manifest_dir, &out_dir);
}

/// Run git in `dir`; `None` if git is missing or fails.
fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        // Never let `git status` refresh and rewrite the index: that would change a file
        // watched below and make this script rerun on every build.
        .arg("--no-optional-locks")
        .args(args)
        .current_dir(dir)
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    Some(String::from_utf8_lossy(&out.stdout).trim_end().to_owned())
}

fn git_revision(manifest_dir: &Path) {
    println!("cargo:rerun-if-env-changed=SIL_GIT_REVISION");
    if let Some(rev) = env::var("SIL_GIT_REVISION").ok().filter(|r| !r.is_empty()) {
        println!("cargo:rustc-env=SIL_GIT_REVISION={rev}");
        return;
    }
    let revision = match git(manifest_dir, &["rev-parse", "HEAD"]).filter(|r| !r.is_empty()) {
        Some(head) => {
            // Watch what moves HEAD: HEAD itself and the ref it points to (loose or
            // packed). Only existing paths are emitted: cargo treats a missing path as
            // always changed.
            let mut watched = vec!["HEAD".to_owned(), "packed-refs".to_owned()];
            if let Some(r) =
                git(manifest_dir, &["symbolic-ref", "-q", "HEAD"]).filter(|r| !r.is_empty())
            {
                watched.push(r);
            }
            for name in watched {
                if let Some(p) = git(manifest_dir, &["rev-parse", "--git-path", &name]) {
                    let p = manifest_dir.join(p);
                    if p.exists() {
                        println!("cargo:rerun-if-changed={}", p.display());
                    }
                }
            }
            // Rerun (and so refresh the dirty flag) whenever code built into sil changes;
            // those changes rebuild sil anyway. Edits elsewhere in the repository only
            // show up at the next such rerun.
            for p in [
                "Cargo.toml",
                "src",
                "scenarios",
                "../Cargo.toml",
                "../Cargo.lock",
                "../interfaces",
                "../fsw",
                "../plant",
            ] {
                let p = manifest_dir.join(p);
                if p.exists() {
                    println!("cargo:rerun-if-changed={}", p.display());
                }
            }
            let dirty =
                git(manifest_dir, &["status", "--porcelain"]).is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{head}-dirty")
            } else {
                head
            }
        }
        None => "unknown".to_owned(),
    };
    println!("cargo:rustc-env=SIL_GIT_REVISION={revision}");
}

fn builtin_scenarios(manifest_dir: &Path, out_dir: &Path) {
    let dir = manifest_dir.join("scenarios");
    // A directory: cargo rescans it, so adding, removing or editing a scenario reruns this.
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut entries: Vec<(String, PathBuf)> = Vec::new();
    if let Ok(read_dir) = fs::read_dir(&dir) {
        for entry in read_dir {
            let path = entry.expect("reading sil/scenarios").path();
            if path.extension().and_then(|e| e.to_str()) != Some("toml") {
                continue;
            }
            let name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_else(|| panic!("scenario file name is not UTF-8: {}", path.display()))
                .to_owned();
            assert!(
                !name.is_empty()
                    && name
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-'),
                "built-in scenario file {} must be named with [A-Za-z0-9_-] only",
                path.display()
            );
            entries.push((name, path));
        }
    }
    entries.sort();
    let mut code = String::from(
        "/// Built-in scenarios (generated by build.rs from `sil/scenarios/*.toml`), sorted by name.\n\
         static BUILTINS: &[(&str, &str)] = &[\n",
    );
    for (name, path) in &entries {
        code.push_str(&format!(
            "    ({name:?}, include_str!({:?})),\n",
            path.display().to_string()
        ));
    }
    code.push_str("];\n");
    fs::write(out_dir.join("builtin_scenarios.rs"), code).expect("writing builtin_scenarios.rs");
}
