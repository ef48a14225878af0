//! Inputs the scenarios of a suite share, so a suite's memory grows with the roads in use and
//! not with its length.
//!
//! A road (centreline and mesh: about 3.6 MB for I-84) is built when a worker starts the first
//! scenario that needs it and dropped when the last scenario that needs it has ended; the
//! scenarios on one road share that one build. Reference counts rather than a small bounded
//! cache: they never build a road twice (a bounded cache rebuilds whenever the scenarios of one
//! road are spread through the suite), and a suite's distinct roads are few. Curvature-to-steer
//! tables (one per vehicle, a few hundred kB) load once and stay for the suite.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use sha2::{Digest, Sha256};

use super::SimError;
use crate::lut::LutMap;
use crate::road::mesh::{MeshOptions, RoadMesh};
use crate::road::{Road, RoadError};

/// A road file as a suite knows it: where it is and what it held when the suite was checked.
/// Two scenarios that name the same file (by any relative path) share a key; a build from
/// bytes other than the checked ones is refused, so every run drives the road that was checked.
#[derive(Debug, Clone)]
pub struct RoadKey {
    /// The file as the scenario resolved it (names it in errors and in the road's provenance).
    path: PathBuf,
    /// The same file with symbolic links and `..` resolved: what identifies it.
    canonical: PathBuf,
    sha256: [u8; 32],
}

/// A road ready for runs: the centreline the controllers track and the mesh the wheels hit.
#[derive(Clone)]
pub struct BuiltRoad {
    pub road: Arc<Road>,
    pub mesh: Arc<RoadMesh>,
}

impl PartialEq for RoadKey {
    fn eq(&self, other: &Self) -> bool {
        (&self.canonical, self.sha256) == (&other.canonical, other.sha256)
    }
}

impl Eq for RoadKey {}

impl std::hash::Hash for RoadKey {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        (&self.canonical, self.sha256).hash(state)
    }
}

impl RoadKey {
    /// Key of the road file at `path` as it is now.
    pub fn of_file(path: &Path) -> Result<Self, SimError> {
        let canonical = path.canonicalize().map_err(|source| RoadError::Io {
            file: path.display().to_string(),
            source,
        })?;
        let (_, sha256) = read(path)?;
        Ok(Self {
            path: path.to_path_buf(),
            canonical,
            sha256,
        })
    }

    /// The road file as it was when keyed, parsed (no mesh).
    pub fn load(&self) -> Result<Road, SimError> {
        let (text, sha256) = read(&self.path)?;
        if sha256 != self.sha256 {
            return Err(SimError::Config(format!(
                "road file {} changed after the suite was checked; its runs would drive another road than the one checked (rerun the suite)",
                self.path.display()
            )));
        }
        Ok(Road::from_text(&self.path, &text)?)
    }

    /// [`RoadKey::load`], checked for meshing without building the mesh: every error
    /// [`RoadKey::build`] would report, for a suite's check before any run.
    pub fn check(&self) -> Result<Road, SimError> {
        let road = self.load()?;
        RoadMesh::check(&road, &MeshOptions::default()).map_err(|e| self.mesh_error(e))?;
        Ok(road)
    }

    /// [`RoadKey::load`] and the mesh.
    pub fn build(&self) -> Result<BuiltRoad, SimError> {
        let road = self.load()?;
        let mesh =
            RoadMesh::build(&road, &MeshOptions::default()).map_err(|e| self.mesh_error(e))?;
        Ok(BuiltRoad {
            road: Arc::new(road),
            mesh: Arc::new(mesh),
        })
    }

    /// A mesh error names the road by its name; this names its file too.
    fn mesh_error(&self, e: RoadError) -> SimError {
        RoadError::Invalid(format!("{}: {e}", self.path.display())).into()
    }
}

fn read(path: &Path) -> Result<(String, [u8; 32]), RoadError> {
    let text = std::fs::read_to_string(path).map_err(|source| RoadError::Io {
        file: path.display().to_string(),
        source,
    })?;
    let sha256 = Sha256::digest(text.as_bytes()).into();
    Ok((text, sha256))
}

/// A lock that a panicking holder cannot poison for the others: the data under these locks
/// (counts, a finished build) is consistent whenever a lock is released.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// One road's entry: how many scenarios still need it and its build, once made.
struct Slot {
    users_left: usize,
    built: Arc<Mutex<Option<BuiltRoad>>>,
}

/// Roads built on first use, shared, and dropped after their last use.
#[derive(Default)]
pub struct RoadCache {
    slots: Mutex<HashMap<RoadKey, Slot>>,
    builds: AtomicUsize,
}

impl RoadCache {
    /// Count one more scenario that will need `key`; call for every scenario before any runs.
    pub fn expect(&self, key: &RoadKey) {
        lock(&self.slots)
            .entry(key.clone())
            .or_insert_with(|| Slot {
                users_left: 0,
                built: Arc::default(),
            })
            .users_left += 1;
    }

    /// The road of a scenario that starts now; dropping the lease ends the scenario's use.
    /// A key never [`expect`](Self::expect)ed counts as one use.
    pub fn lease<'a>(&'a self, key: &'a RoadKey) -> RoadLease<'a> {
        let built = {
            let mut slots = lock(&self.slots);
            let slot = slots.entry(key.clone()).or_insert_with(|| Slot {
                users_left: 1,
                built: Arc::default(),
            });
            slot.built.clone()
        };
        RoadLease {
            cache: self,
            key,
            built,
        }
    }

    /// Roads built so far (one per distinct road that some run started on).
    pub fn builds(&self) -> usize {
        self.builds.load(Ordering::Relaxed)
    }
}

/// One scenario's use of a road (see [`RoadCache::lease`]).
pub struct RoadLease<'a> {
    cache: &'a RoadCache,
    key: &'a RoadKey,
    built: Arc<Mutex<Option<BuiltRoad>>>,
}

impl RoadLease<'_> {
    /// The built road, building it when no scenario has. Workers that need the same road wait
    /// for one build; a failed build is not kept, so each scenario on that road reports it.
    pub fn get(&self) -> Result<BuiltRoad, SimError> {
        let mut built = lock(&self.built);
        if let Some(b) = built.as_ref() {
            return Ok(b.clone());
        }
        let b = self.key.build()?;
        self.cache.builds.fetch_add(1, Ordering::Relaxed);
        *built = Some(b.clone());
        Ok(b)
    }
}

impl Drop for RoadLease<'_> {
    fn drop(&mut self) {
        let mut slots = lock(&self.cache.slots);
        if let Some(slot) = slots.get_mut(self.key) {
            slot.users_left = slot.users_left.saturating_sub(1);
            if slot.users_left == 0 {
                slots.remove(self.key);
            }
        }
    }
}

/// Curvature-to-steer tables by (table file, vehicle file), each loaded and checked once.
#[derive(Default)]
pub struct LutCache {
    maps: Mutex<HashMap<(PathBuf, PathBuf), Arc<LutMap>>>,
}

impl LutCache {
    /// The table at `table` for the vehicle file `vehicle`, loaded on first request.
    pub fn get(&self, table: &Path, vehicle: &Path) -> Result<Arc<LutMap>, SimError> {
        let key = (table.to_path_buf(), vehicle.to_path_buf());
        if let Some(m) = lock(&self.maps).get(&key) {
            return Ok(m.clone());
        }
        // Loaded outside the lock: only the suite check loads, so nothing loads twice.
        let map = Arc::new(LutMap::load(table, vehicle)?);
        lock(&self.maps).insert(key, map.clone());
        Ok(map)
    }
}
