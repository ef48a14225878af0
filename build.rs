//! Build-time facts the binary carries so it needs no source checkout at run time:
//! - `TRUCKBENCH_GIT_REVISION`: the commit built from, `-dirty` when tracked files differed;
//! - `$OUT_DIR/embedded_data.rs`: the shipped data files (`src/data.rs`, rule 4).

use std::path::{Path, PathBuf};
use std::process::Command;

/// Data directories and the file endings embedded from each (top level only).
const DATA: [(&str, &[&str]); 3] = [
    ("suites", &["json"]),
    ("roads", &["csv", "json"]),
    ("vehicles", &["json"]),
];
const DATA_FILES: [&str; 2] = ["published.json", "tuning.json"];

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("set by cargo"));
    write_embedded(&root, &out.join("embedded_data.rs"));
    for p in ["src", "build.rs", "Cargo.toml", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={p}");
    }
    println!(
        "cargo:rustc-env=TRUCKBENCH_GIT_REVISION={}",
        git_revision(&root)
    );
}

fn write_embedded(root: &Path, out: &Path) {
    let mut files: Vec<String> = DATA_FILES.iter().map(|f| f.to_string()).collect();
    for (dir, exts) in DATA {
        println!("cargo:rerun-if-changed={dir}");
        let entries = std::fs::read_dir(root.join(dir)).expect("shipped data directory");
        for entry in entries.flatten() {
            let p = entry.path();
            let wanted = p.is_file()
                && p.extension()
                    .and_then(|e| e.to_str())
                    .is_some_and(|e| exts.contains(&e));
            if wanted && let Some(name) = p.file_name().and_then(|n| n.to_str()) {
                files.push(format!("{dir}/{name}"));
            }
        }
    }
    files.sort();
    let mut code = String::from("pub(crate) const EMBEDDED: &[(&str, &[u8])] = &[\n");
    for f in &files {
        println!("cargo:rerun-if-changed={f}");
        let abs = root.join(f);
        code.push_str(&format!(
            "    ({f:?}, include_bytes!({:?})),\n",
            abs.display().to_string()
        ));
    }
    code.push_str("];\n");
    std::fs::write(out, code).expect("write embedded_data.rs");
}

/// `git rev-parse` at build time; "unknown" outside a git checkout (a crates.io build). Reruns
/// when HEAD, the branch it points at or the index moves.
fn git_revision(root: &Path) -> String {
    let git = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .current_dir(root)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .and_then(|o| String::from_utf8(o.stdout).ok())
            .map(|s| s.trim().to_string())
    };
    let Some(rev) = git(&["rev-parse", "--short=12", "HEAD"]) else {
        return "unknown".into();
    };
    let mut watched = vec!["HEAD".to_string(), "index".into(), "packed-refs".into()];
    watched.extend(git(&["symbolic-ref", "-q", "HEAD"]));
    for w in watched {
        if let Some(p) = git(&["rev-parse", "--git-path", &w]) {
            let p = root.join(p);
            if p.exists() {
                println!("cargo:rerun-if-changed={}", p.display());
            }
        }
    }
    // `git diff --quiet` exits 1 when tracked files differ from HEAD.
    let dirty = Command::new("git")
        .args(["diff", "--quiet", "HEAD"])
        .current_dir(root)
        .status()
        .is_ok_and(|s| s.code() == Some(1));
    if dirty { format!("{rev}-dirty") } else { rev }
}
