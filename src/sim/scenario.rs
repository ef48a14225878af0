//! Scenario and suite files: what to drive, with what, how fast and for how long.
//!
//! A suite file is JSON: `defaults` (any scenario fields), then `scenarios`, each merged over the
//! defaults; a scenario may carry a `controllers` list that expands it into one scenario per
//! controller (`<name>_<label>`), then a `sweep` that expands each into one scenario per value of
//! one field (the tracking-point study sweeps the tracking point in 0.5 m steps).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::SimError;
use super::disturbance::Disturbances;
use crate::control::speed::SpeedProfile;
use crate::control::{ControllerConfig, SingleTrackModel, TrailerModel};
use crate::metrics::MetricsConfig;
use crate::vehicle::{PlantConfig, VehicleParams};

/// One closed-loop run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Unique within a suite; names the output files.
    pub name: String,
    /// A shipped road name (see `roads/`) or a path to any road file the road module reads
    /// (relative paths: see [`Scenario::base_dir`]).
    pub road: String,
    /// Vehicle parameter file (relative paths: see [`Scenario::base_dir`]).
    pub vehicle: String,
    /// Lateral controller and its parameters (tracking point included).
    pub controller: ControllerConfig,
    /// Display name of the controller variant in tables (e.g. "clothoid, no Fréchet").
    /// Default: the controller type.
    #[serde(default)]
    pub label: Option<String>,
    /// Runs that share a recording name go into one .rrd under separate entity paths, so their
    /// series overlay (the controllers suite). Default: the scenario name.
    #[serde(default)]
    pub recording: Option<String>,
    /// Curvature-to-steer table (`vehicles/<v>.lut.json`) for controllers that use one; without
    /// it the controller uses its kinematic/understeer map.
    #[serde(default)]
    pub lut: Option<String>,
    /// Target speed: constant, table over station, with an optional lateral-acceleration cap.
    pub speed: SpeedProfile,
    /// Start station of the steer axle, m. Default 0; the run starts at least far enough in for
    /// the whole vehicle to stand on the road (its rear extent + 5 m).
    #[serde(default)]
    pub start_station_m: f64,
    /// Initial lateral offset of the whole combination from the centreline (+ left), m,
    /// measured at the steer axle. Default 0.
    #[serde(default)]
    pub initial_offset_m: f64,
    /// Initial heading of the whole combination relative to the path tangent (+ counter-
    /// clockwise), rad; tractor and trailer start in line, rotated about the steer axle.
    /// Default 0. Together with `initial_offset_m` it gives recovery tests a real start error.
    #[serde(default)]
    pub initial_heading_offset_rad: f64,
    /// Stop when the tracking point passes this station, m. Default: road length − 20 m.
    #[serde(default)]
    pub end_station_m: Option<f64>,
    /// Stop after this much simulated time, s (> 0). Default: no limit (the station ends the run).
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Fail the run when it has not ended by this simulated time, s (> 0), so a vehicle that
    /// cannot reach the end station never runs forever. Default: 3× the time the speed profile
    /// takes from the start to the end station, plus 10 s.
    #[serde(default)]
    pub time_limit_s: Option<f64>,
    /// Physics settings (dt 1 ms by default, docs/design/vehicle-physics.md §2.3).
    #[serde(default)]
    pub physics: PlantConfig,
    /// Time constant of the low-pass on the tracking point's sideslip (course of its velocity −
    /// body heading), s; the controller's heading is body heading + filtered sideslip, so plans
    /// start along P's path in steady cornering (docs/design/controller.md §1) without feeding back
    /// the fast sideslip transients. Default 3 s [ENG], measured on the rapier plant: 0 (the raw
    /// course) leaves the lane on every paper road at 89 km/h; 1 s loses the FHWA lane change for
    /// tracking points ≥ 2.5 m; 3 s holds all 21 `paper` runs and halves the paper roads' SA RMS
    /// against the plain body heading (figure-eight at the steer axle 0.033 vs 0.116 m).
    #[serde(default = "default_course_filter_s")]
    pub course_filter_s: f64,
    /// Metric windows and lane width.
    #[serde(default)]
    pub metrics: MetricsConfig,
    /// Labels that place the run in report tables: `paper`, `tracking_point_study`, `ablation`, …
    #[serde(default)]
    pub tags: Vec<String>,
    /// Sensing and actuation disturbances (see [`Disturbances`]). Default: none, the ideal world.
    #[serde(default)]
    pub disturbances: Disturbances,
    /// Seed of every random draw (sensing noise); the same seed gives the same run.
    #[serde(default)]
    pub seed: u64,
    /// Directory that relative paths in this scenario (road, vehicle, lut, speed CSV) resolve
    /// against: the suite file's directory (the data directory for the shipped suites, whose
    /// `vehicles/` live there); empty = the working directory (`truckbench run`). Not part of
    /// the configuration as run, so results do not depend on where the files sit.
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// The sweep value this scenario was expanded with, so reports can plot a quantity against
    /// it (the robustness envelopes). Set by suite expansion; like `base_dir`, not part of the
    /// configuration as run (the value itself is already in the field it set).
    #[serde(skip)]
    pub sweep_point: Option<SweepPoint>,
}

/// One value of a [`Sweep`]: the dotted field it set and the value (its label when the sweep
/// gives labels for display).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepPoint {
    pub field: String,
    /// Position of the value in the sweep's list, from 0.
    pub index: usize,
    pub value: Value,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
}

impl Scenario {
    /// A path named in this scenario, resolved against [`Scenario::base_dir`].
    pub fn resolve(&self, p: &str) -> PathBuf {
        resolve_path(&self.base_dir, p)
    }
}

/// See [`Scenario::course_filter_s`].
pub const DEFAULT_COURSE_FILTER_S: f64 = 3.0;

fn default_course_filter_s() -> f64 {
    DEFAULT_COURSE_FILTER_S
}

/// Expand one scenario over values of one field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// Dotted path of the field to set, e.g. `controller.tracking_point.behind_steer_axle_m`.
    pub field: String,
    pub values: Vec<Value>,
    /// Appended to the scenario name; `{}` is replaced by the value (or its label).
    pub name_suffix: String,
    /// One display label per value, used in the name suffix. A sweep over `controller` or a
    /// field inside it also makes the label the run's `label` (the controller variant's name in
    /// tables); any other sweep leaves the controller's name alone.
    #[serde(default)]
    pub labels: Option<Vec<String>>,
}

/// One entry of a scenario's `controllers` list: the scenario runs once per entry, named
/// `<scenario>_<label>`, with the entry's label as the controller's name in tables. A list in
/// `defaults` applies to every scenario; a scenario's own list replaces it, `null` switches it off.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerVariant {
    /// Names the run and the controller in tables. Default: the controller type.
    #[serde(default)]
    pub label: Option<String>,
    /// A controller config. One of the scenario's own `controller` type is merged over that
    /// controller (so a scenario's tuning of it carries over); one of another type replaces it.
    /// An `lqr` or `mpc` without `model` gets the vehicle file's, as for any scenario.
    pub controller: Value,
}

/// What a suite asks the report to contain.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportSpec {
    /// Table of published vs simulated RMS figures (runs tagged `paper`).
    #[serde(default)]
    pub published_comparison: bool,
    /// Tracking-point study table and plot (runs tagged `tracking_point_study`).
    #[serde(default)]
    pub tracking_point_study: bool,
    /// Per-controller comparison table and bars (runs tagged `controllers`).
    #[serde(default)]
    pub controller_comparison: bool,
    /// Robustness pass-rate and worst-case tables, and one envelope plot per disturbance kind
    /// against its sweep value (runs tagged `robustness` and `kind:<kind>`).
    #[serde(default)]
    pub robustness: bool,
    /// Per-run plots (path, speed, lateral acceleration, CTE).
    #[serde(default = "yes")]
    pub run_plots: bool,
}

fn yes() -> bool {
    true
}

/// A suite as loaded and expanded.
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    pub name: String,
    pub description: String,
    pub scenarios: Vec<Scenario>,
    pub report: ReportSpec,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteFile {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    defaults: Value,
    scenarios: Vec<Value>,
    #[serde(default)]
    report: ReportSpec,
}

/// Directory of the shipped suites: `suites/` in the data directory ([`crate::data`]).
pub fn suites_dir() -> Result<PathBuf, SimError> {
    Ok(crate::data::root()?.join("suites"))
}

/// `p` as is when absolute, else joined to `base` (no fallback elsewhere: a typo is an error,
/// never a file of the same name found somewhere else).
pub fn resolve_path(base: &Path, p: &str) -> PathBuf {
    let path = Path::new(p);
    if path.is_absolute() {
        path.to_path_buf()
    } else {
        base.join(path)
    }
}

/// A suite file's text before parsing, for tools that rewrite a suite before running it
/// (`truckbench tune` puts its candidates in).
pub struct SuiteSource {
    pub text: String,
    /// The file, for errors.
    pub path: PathBuf,
    /// Where the suite's relative paths resolve: the data directory for a shipped suite.
    pub base_dir: PathBuf,
}

impl SuiteSource {
    /// A shipped suite by name (`paper`, `controllers`, `quick`) or a suite file by path.
    pub fn read(name_or_path: &str) -> Result<Self, SimError> {
        let suites = suites_dir()?;
        let shipped = suites.join(format!("{name_or_path}.json"));
        let path = if shipped.exists() {
            shipped
        } else {
            PathBuf::from(name_or_path)
        };
        if !path.exists() {
            let mut names: Vec<String> = std::fs::read_dir(&suites)
                .map(|d| {
                    d.filter_map(|e| e.ok())
                        .filter_map(|e| {
                            let p = e.path();
                            (p.extension()? == "json")
                                .then(|| p.file_stem()?.to_str().map(String::from))?
                        })
                        .collect()
                })
                .unwrap_or_default();
            names.sort();
            return Err(SimError::Config(format!(
                "no suite named or at '{name_or_path}'; shipped suites: {} (in {})",
                names.join(", "),
                suites.display()
            )));
        }
        let text = std::fs::read_to_string(&path).map_err(|e| SimError::Io {
            path: path.clone(),
            source: e,
        })?;
        // Shipped suites name `roads/...` and `vehicles/...`: the data directory's.
        let base = if path.starts_with(&suites) {
            crate::data::root()?.to_path_buf()
        } else {
            path.parent().map(Path::to_path_buf).unwrap_or_default()
        };
        Ok(Self {
            text,
            path,
            base_dir: base,
        })
    }
}

impl Suite {
    /// Load a shipped suite by name (`paper`, `controllers`, `quick`) or a suite file by path.
    pub fn load(name_or_path: &str) -> Result<Self, SimError> {
        let src = SuiteSource::read(name_or_path)?;
        Self::parse(&src.text, &src.path, &src.base_dir)
    }

    /// Parse suite text; `origin` names the file in errors, relative paths in it resolve
    /// against `base_dir`.
    pub fn parse(text: &str, origin: &Path, base_dir: &Path) -> Result<Self, SimError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let file: SuiteFile = serde_json::from_str(text).map_err(|e| SimError::Json {
            path: origin.to_path_buf(),
            what: "suite".into(),
            source: e,
        })?;
        let mut scenarios = Vec::new();
        let mut models = HashMap::new();
        for (i, raw) in file.scenarios.into_iter().enumerate() {
            let entry = ScenarioEntry {
                index: i,
                origin,
                base_dir,
            };
            scenarios.extend(entry.expand(&file.defaults, raw, &mut models)?);
        }
        check_names(&file.name, &scenarios, origin)?;
        Ok(Self {
            name: file.name,
            description: file.description,
            scenarios,
            report: file.report,
        })
    }
}

/// One entry of a suite's `scenarios` list, where it is, for expanding and for errors.
struct ScenarioEntry<'a> {
    index: usize,
    origin: &'a Path,
    base_dir: &'a Path,
}

impl ScenarioEntry<'_> {
    /// The runs of one entry: the suite's defaults merged under it, then one run per
    /// controller variant and sweep point.
    fn expand(
        &self,
        defaults: &Value,
        raw: Value,
        models: &mut LinearModels,
    ) -> Result<Vec<Scenario>, SimError> {
        let (i, origin, base_dir) = (self.index, self.origin, self.base_dir);
        let mut scenarios = Vec::new();
        let at = |e: String| SimError::Config(format!("{}: scenario {i}: {e}", origin.display()));
        let mut merged = defaults.clone();
        if merged.is_null() {
            merged = Value::Object(Default::default());
        }
        merge(&mut merged, raw);
        let mut take = |key: &str| merged.as_object_mut().and_then(|o| o.remove(key));
        let sweep = match take("sweep") {
            Some(v) => {
                Some(serde_json::from_value::<Sweep>(v).map_err(|e| at(format!("sweep: {e}")))?)
            }
            None => None,
        };
        let controllers = match take("controllers") {
            None | Some(Value::Null) => None,
            Some(v) => Some(
                serde_json::from_value::<Vec<ControllerVariant>>(v)
                    .map_err(|e| at(format!("controllers: {e}")))?,
            ),
        };
        let by_controller: Vec<(Value, Option<usize>)> = match &controllers {
            None => vec![(merged, None)],
            Some(list) => {
                if let Some(sw) = sweep.as_ref().filter(|sw| sweeps_controller(&sw.field)) {
                    return Err(at(format!(
                        "controllers and a sweep over '{}' both set the controller; use one",
                        sw.field
                    )));
                }
                let runs = expand_controllers(&merged, list).map_err(at)?;
                runs.into_iter().zip((0..).map(Some)).collect()
            }
        };
        for (base, entry) in by_controller {
            let variants = match &sweep {
                None => vec![(base, None)],
                Some(sw) => expand(&base, sw).map_err(at)?,
            };
            for (mut v, sweep_point) in variants {
                let label = v
                    .get("name")
                    .and_then(Value::as_str)
                    .unwrap_or("?")
                    .to_string();
                let field = match entry {
                    Some(k) => format!("controllers[{k}].controller"),
                    None => "controller".into(),
                };
                let named = |e: String| {
                    SimError::Config(format!(
                        "{}: scenario {i} ('{label}'): {field}{e}",
                        origin.display()
                    ))
                };
                fill_linear_model(&mut v, base_dir, models).map_err(|e| named(format!(".{e}")))?;
                if let Some(c) = v.get("controller") {
                    serde_json::from_value::<ControllerConfig>(c.clone())
                        .map_err(|e| named(format!(": {e}")))?;
                }
                let mut scn: Scenario = serde_json::from_value(v).map_err(|e| {
                    SimError::Config(format!(
                        "{}: scenario {i} ('{label}'): {e}",
                        origin.display()
                    ))
                })?;
                scn.base_dir = base_dir.to_path_buf();
                scn.sweep_point = sweep_point;
                scn.controller.bind(&scn.name, base_dir);
                scenarios.push(scn);
            }
        }
        Ok(scenarios)
    }
}

/// The suite's, scenarios' and recordings' names are usable file names, scenario names unique.
fn check_names(suite_name: &str, scenarios: &[Scenario], origin: &Path) -> Result<(), SimError> {
    if let Err(why) = check_file_name(suite_name) {
        return Err(SimError::Config(format!(
            "{}: suite name '{}' {why}",
            origin.display(),
            suite_name
        )));
    }
    for s in scenarios {
        for (what, name) in [
            ("scenario name", Some(&s.name)),
            ("recording", s.recording.as_ref()),
        ] {
            if let Some(name) = name
                && let Err(why) = check_file_name(name)
            {
                return Err(SimError::Config(format!(
                    "{}: {what} '{name}' {why}",
                    origin.display()
                )));
            }
        }
    }
    let mut seen = std::collections::HashSet::new();
    for s in scenarios {
        if !seen.insert(s.name.as_str()) {
            return Err(SimError::Config(format!(
                "{}: two scenarios are named '{}'",
                origin.display(),
                s.name
            )));
        }
    }
    Ok(())
}

/// Suite, scenario and recording names become file and directory names under `--out`: one path
/// component, no leading dot, no control characters, at most 150 bytes.
pub fn check_file_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("is empty".into());
    }
    if name.len() > 150 {
        return Err(format!(
            "is {} bytes long (at most 150: it names files)",
            name.len()
        ));
    }
    if name.starts_with('.') {
        return Err("starts with '.' (it names files under --out)".into());
    }
    if let Some(c) = name
        .chars()
        .find(|c| matches!(c, '/' | '\\' | ':') || c.is_control())
    {
        return Err(format!(
            "contains {c:?}; names become file names under --out, so path separators and control characters are refused"
        ));
    }
    Ok(())
}

/// Deep-merge `over` into `base` (objects merge key by key; anything else replaces).
pub(crate) fn merge(base: &mut Value, over: Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            for (k, v) in o {
                merge(b.entry(k).or_insert(Value::Null), v);
            }
        }
        (b, o) => *b = o,
    }
}

/// The scenarios of a sweep, each with the point it was expanded at.
fn expand(base: &Value, sweep: &Sweep) -> Result<Vec<(Value, Option<SweepPoint>)>, String> {
    if sweep.values.is_empty() {
        return Err(format!("sweep over '{}' has no values", sweep.field));
    }
    if let Some(l) = &sweep.labels {
        if l.len() != sweep.values.len() {
            return Err(format!(
                "sweep over '{}': {} labels for {} values",
                sweep.field,
                l.len(),
                sweep.values.len()
            ));
        }
    }
    let keys: Vec<&str> = sweep.field.split('.').collect();
    sweep
        .values
        .iter()
        .enumerate()
        .map(|(i, val)| {
            let mut v = base.clone();
            let mut cur = &mut v;
            for k in &keys {
                cur = cur
                    .as_object_mut()
                    .ok_or_else(|| {
                        format!(
                            "sweep field '{}': '{k}' is not inside an object",
                            sweep.field
                        )
                    })?
                    .entry(k.to_string())
                    .or_insert(Value::Null);
            }
            *cur = val.clone();
            let label = sweep.labels.as_ref().map(|l| l[i].clone());
            let shown = match (&label, val) {
                (Some(l), _) => l.clone(),
                (None, Value::String(s)) => s.clone(),
                (None, other) => other.to_string(),
            };
            let name = v
                .get("name")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string();
            if let Some(o) = v.as_object_mut() {
                o.insert(
                    "name".into(),
                    Value::String(name + &sweep.name_suffix.replace("{}", &shown)),
                );
                if let (Some(l), true) = (&label, sweeps_controller(&sweep.field)) {
                    o.insert("label".into(), Value::String(l.clone()));
                }
            }
            let point = SweepPoint {
                field: sweep.field.clone(),
                index: i,
                value: val.clone(),
                label,
            };
            Ok((v, Some(point)))
        })
        .collect()
}

/// Whether a sweep over `field` changes the controller (its labels then name the controller).
fn sweeps_controller(field: &str) -> bool {
    field == "controller" || field.starts_with("controller.")
}

/// One scenario per [`ControllerVariant`], named `<name>_<label>`, labelled by it.
fn expand_controllers(base: &Value, list: &[ControllerVariant]) -> Result<Vec<Value>, String> {
    if list.is_empty() {
        return Err(
            "controllers: the list is empty (leave it out, or null, to run the scenario's own controller)"
                .into(),
        );
    }
    let type_of = |c: &Value| c.get("type").and_then(Value::as_str).map(String::from);
    let own = base.get("controller");
    let name = base.get("name").and_then(Value::as_str).unwrap_or("");
    let mut labels: Vec<String> = Vec::new();
    let mut runs = Vec::new();
    for (k, c) in list.iter().enumerate() {
        let ty = type_of(&c.controller)
            .ok_or_else(|| format!("controllers[{k}].controller: no \"type\""))?;
        let label = c.label.clone().unwrap_or_else(|| ty.clone());
        if let Some(j) = labels.iter().position(|l| *l == label) {
            return Err(format!(
                "controllers[{k}].label: '{label}' is controllers[{j}]'s too (labels name the runs)"
            ));
        }
        let controller = match own {
            Some(o) if type_of(o).as_deref() == Some(ty.as_str()) => {
                let mut m = o.clone();
                merge(&mut m, c.controller.clone());
                m
            }
            _ => c.controller.clone(),
        };
        let mut v = base.clone();
        if let Some(o) = v.as_object_mut() {
            o.insert("controller".into(), controller);
            o.insert("name".into(), Value::String(format!("{name}_{label}")));
            o.insert("label".into(), Value::String(label.clone()));
        }
        labels.push(label);
        runs.push(v);
    }
    Ok(runs)
}

/// The linear models read off each vehicle file, by path, so a suite reads each file once.
pub(crate) type LinearModels = HashMap<PathBuf, (SingleTrackModel, Option<TrailerModel>)>;

/// A scenario's controller completed from its vehicle file and table
/// ([`complete_model_controller`]); errors start with the field.
fn fill_linear_model(
    v: &mut Value,
    base_dir: &Path,
    models: &mut LinearModels,
) -> Result<(), String> {
    let vehicle = v
        .get("vehicle")
        .and_then(Value::as_str)
        .map(|p| resolve_path(base_dir, p));
    let has_lut = v.get("lut").is_some_and(|l| !l.is_null());
    match v.get_mut("controller") {
        Some(c) => complete_model_controller(c, vehicle.as_deref(), has_lut, models),
        None => Ok(()),
    }
}

/// The model-based controllers' scenario defaults, written into the controller's config so the
/// run's config says what ran: an `lqr` or `mpc` without `model` gets the vehicle file's
/// ([`SingleTrackModel::from_vehicle`]: the file as the controllers know it, before any
/// disturbance). One without `articulated` designs with the articulated model when the
/// vehicle has a trailer, and one without `steady_state` regulates about the table's steady
/// state when the scenario has a table: the combination the leaderboard measured best (README,
/// "Baselines"). An articulated one without `trailer` gets the file's
/// ([`TrailerModel::from_vehicle`]). Each file is read once; errors start with the field.
pub(crate) fn complete_model_controller(
    c: &mut Value,
    vehicle: Option<&Path>,
    has_lut: bool,
    models: &mut LinearModels,
) -> Result<(), String> {
    let kind = c.get("type").and_then(Value::as_str);
    let model_based = matches!(kind, Some("lqr" | "mpc"));
    let needs_model = model_based && c.get("model").is_none();
    let open_articulated = model_based && c.get("articulated").is_none();
    let needs_trailer = model_based
        && c.get("articulated").and_then(Value::as_bool) == Some(true)
        && c.get("trailer").is_none();
    if model_based && has_lut && c.get("steady_state").is_none() {
        insert(c, "steady_state", Value::from("lut"));
    }
    if !(needs_model || needs_trailer || open_articulated) {
        return Ok(());
    }
    let field = if needs_model {
        "model"
    } else if needs_trailer {
        "trailer"
    } else {
        "articulated"
    };
    let Some(path) = vehicle else {
        if needs_model || needs_trailer {
            return Err(format!(
                "{field}: absent, and the scenario names no vehicle to take it from"
            ));
        }
        return Ok(());
    };
    let (model, trailer) = match models.get(path) {
        Some(m) => *m,
        None => {
            let made = VehicleParams::from_file(path).and_then(|p| {
                Ok((
                    SingleTrackModel::from_vehicle(&p)?,
                    TrailerModel::from_vehicle(&p)?,
                ))
            });
            let m = made.map_err(|e| {
                format!("{field}: absent, and the vehicle file's could not be made: {e}")
            })?;
            *models.entry(path.to_path_buf()).or_insert(m)
        }
    };
    if needs_model {
        insert(
            c,
            "model",
            serde_json::to_value(model).map_err(|e| e.to_string())?,
        );
    }
    if needs_trailer || (open_articulated && trailer.is_some()) {
        let trailer = trailer.ok_or(format!(
            "trailer: absent, and the vehicle file {} has no trailer (`articulated` needs one)",
            path.display()
        ))?;
        insert(c, "articulated", Value::from(true));
        if c.get("trailer").is_none() {
            insert(
                c,
                "trailer",
                serde_json::to_value(trailer).map_err(|e| e.to_string())?,
            );
        }
    }
    Ok(())
}

fn insert(c: &mut Value, key: &str, value: Value) {
    if let Some(c) = c.as_object_mut() {
        c.insert(key.into(), value);
    }
}
