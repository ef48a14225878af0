//! Where the files the binary needs at run time live: the shipped suites, roads, vehicles (with
//! their curvature-to-steer tables) and the published figures.
//!
//! A data directory has the layout of the repository root: `suites/`, `roads/`, `vehicles/` and
//! `published.json`. The first of these is used:
//! 1. `--data-dir DIR` on the command line ([`set_dir`]);
//! 2. the environment variable `TRUCKBENCH_DATA`;
//! 3. the executable's directory or one of its ancestors holding the layout, or such an
//!    ancestor's `share/truckbench/` (a checkout's `target/release/truckbench` finds the checkout,
//!    `/usr/local/bin/truckbench` finds `/usr/local/share/truckbench/`);
//! 4. the copy built into the binary, unpacked once into
//!    `<cache>/truckbench/data-<content hash>/` (`$XDG_CACHE_HOME`, else `$HOME/.cache`, else
//!    the temporary directory), so a copied or `cargo install`ed binary works from anywhere.
//!
//! A directory named by 1 or 2 that lacks the layout is an error, never skipped for the next.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The environment variable naming the data directory (rule 2).
pub const ENV_VAR: &str = "TRUCKBENCH_DATA";

/// What a data directory holds: (entry, is a directory).
const LAYOUT: [(&str, bool); 4] = [
    ("suites", true),
    ("roads", true),
    ("vehicles", true),
    ("published.json", false),
];

// `EMBEDDED: &[(&str, &[u8])]`: every shipped data file by its path in the data directory,
// listed by build.rs.
include!(concat!(env!("OUT_DIR"), "/embedded_data.rs"));

#[derive(Debug, Clone, thiserror::Error)]
pub enum DataError {
    #[error(
        "{dir} (from {origin}) is not a truckbench data directory: it has no `{missing}` (a data \
         directory holds suites/, roads/, vehicles/ and published.json)"
    )]
    NotDataDir {
        dir: PathBuf,
        origin: &'static str,
        missing: &'static str,
    },
    #[error("cannot unpack the built-in data into {dir}: {message}")]
    Unpack { dir: PathBuf, message: String },
}

static OVERRIDE: OnceLock<PathBuf> = OnceLock::new();
static ROOT: OnceLock<Result<PathBuf, DataError>> = OnceLock::new();

/// The `--data-dir` flag; takes effect only before the first [`root`] call (main sets it first).
pub fn set_dir(dir: PathBuf) {
    let _ = OVERRIDE.set(dir);
}

/// The data directory, resolved once per process (see the module doc for the order).
pub fn root() -> Result<&'static Path, DataError> {
    ROOT.get_or_init(resolve)
        .as_ref()
        .map(PathBuf::as_path)
        .map_err(Clone::clone)
}

fn resolve() -> Result<PathBuf, DataError> {
    if let Some(dir) = OVERRIDE.get() {
        return checked(dir, "--data-dir");
    }
    if let Some(dir) = std::env::var_os(ENV_VAR).filter(|v| !v.is_empty()) {
        return checked(Path::new(&dir), ENV_VAR);
    }
    if let Some(dir) = beside_executable() {
        return Ok(dir);
    }
    unpack_embedded(&cache_dir())
}

/// `dir` when it holds the layout; an error naming the first missing entry otherwise.
fn checked(dir: &Path, origin: &'static str) -> Result<PathBuf, DataError> {
    match missing_entry(dir) {
        None => Ok(dir.to_path_buf()),
        Some(missing) => Err(DataError::NotDataDir {
            dir: dir.to_path_buf(),
            origin,
            missing,
        }),
    }
}

fn missing_entry(dir: &Path) -> Option<&'static str> {
    LAYOUT.iter().find_map(|&(name, is_dir)| {
        let p = dir.join(name);
        let present = if is_dir { p.is_dir() } else { p.is_file() };
        (!present).then_some(name)
    })
}

fn beside_executable() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?.canonicalize().ok()?;
    exe.ancestors()
        .skip(1)
        .flat_map(|a| [a.to_path_buf(), a.join("share").join("truckbench")])
        .find(|d| missing_entry(d).is_none())
}

fn cache_dir() -> PathBuf {
    let non_empty = |var: &str| std::env::var_os(var).filter(|v| !v.is_empty());
    non_empty("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| non_empty("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
        .join("truckbench")
}

/// First 16 hex digits of the SHA-256 over the embedded paths and contents: a new build with
/// other data unpacks into a new directory, never over an old one.
fn embedded_hash() -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for (path, bytes) in EMBEDDED {
        h.update(path.as_bytes());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(bytes);
    }
    h.finalize()
        .iter()
        .take(8)
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The embedded data under `cache`, unpacked into a scratch directory first and renamed into
/// place, so a concurrent process (a cluster's shards) sees either nothing or all of it.
fn unpack_embedded(cache: &Path) -> Result<PathBuf, DataError> {
    let dir = cache.join(format!("data-{}", embedded_hash()));
    if missing_entry(&dir).is_none() {
        return Ok(dir);
    }
    let err = |message: String| DataError::Unpack {
        dir: dir.clone(),
        message,
    };
    let scratch = cache.join(format!(".unpack-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    for (rel, bytes) in EMBEDDED {
        let path = scratch.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| err(format!("{}: {e}", parent.display())))?;
        }
        std::fs::write(&path, bytes).map_err(|e| err(format!("{}: {e}", path.display())))?;
    }
    let renamed = std::fs::rename(&scratch, &dir);
    if renamed.is_err() {
        let _ = std::fs::remove_dir_all(&scratch);
    }
    // A failed rename is fine when another process put a complete copy there first.
    match (renamed, missing_entry(&dir)) {
        (_, None) => Ok(dir),
        (Err(e), Some(_)) => Err(err(e.to_string())),
        (Ok(()), Some(missing)) => Err(err(format!("the built-in data has no `{missing}`"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_data_holds_the_layout() {
        for (name, is_dir) in LAYOUT {
            let found = EMBEDDED.iter().any(|(p, _)| {
                if is_dir {
                    p.starts_with(&format!("{name}/"))
                } else {
                    *p == name
                }
            });
            assert!(found, "no embedded {name}");
        }
    }

    #[test]
    fn unpacked_copy_is_reused_and_complete() {
        let cache =
            std::env::temp_dir().join(format!("truckbench-data-test-{}", std::process::id()));
        let first = unpack_embedded(&cache).unwrap();
        let again = unpack_embedded(&cache).unwrap();
        assert_eq!(first, again);
        for (rel, bytes) in EMBEDDED {
            assert_eq!(&std::fs::read(first.join(rel)).unwrap(), bytes, "{rel}");
        }
        std::fs::remove_dir_all(&cache).unwrap();
    }

    #[test]
    fn named_directory_without_the_layout_is_an_error() {
        let e = checked(Path::new("/nonexistent-truckbench"), ENV_VAR).unwrap_err();
        assert!(e.to_string().contains("TRUCKBENCH_DATA"), "{e}");
        assert!(e.to_string().contains("suites"), "{e}");
    }
}
