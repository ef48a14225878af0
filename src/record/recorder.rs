//! The recorder: opens the sink up front, logs the road and finished runs, sends the blueprint.

use std::net::{TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::time::Duration;

use rerun::archetypes::{LineStrips3D, Mesh3D, SeriesLines, TextDocument, ViewCoordinates};
use rerun::components::LineStrip3D;
use rerun::{EntityPath, RecordingStream, RecordingStreamBuilder};

use super::blueprint::{self, LoggedRun};
use super::cameras;
use super::columns::{RunWriter, decimated_rows, f32x3, log_error};
use super::style::{ROAD_SURFACE_RGB, grade_colour};
use super::{RecordError, RerunMode};
use crate::metrics::LaneLines;
use crate::road::mesh::RoadMesh;
use crate::road::{Road, RoadPoint};
use crate::sim::{BodyBoxes, Trace};

/// Rate of body transforms, wheel contacts, tracking and lookahead points. 50 Hz is smooth at
/// playback speed and halves the largest per-step payload against the 100 Hz trace; the
/// scalar series keep the full trace rate.
pub const POSE_RATE_HZ: f64 = 50.0;
/// Rate of the plan (clothoid) strips, the biggest per-row payload (tens of points each).
/// Measured on a 46,000-sample run with 40-point plans: 29.2 MB at 10 Hz, 31.5 MB at 20 Hz
/// (tests/integration/record_size.rs), so 20 Hz costs little against the 100 MB budget.
pub const PLAN_RATE_HZ: f64 = 20.0;

/// Centreline and lane edges are sampled at least this densely (the 5 m survey spacing would
/// show chords on hairpins).
const ROAD_SAMPLE_M: f64 = 2.0;
/// The centreline is split into strips this long, each coloured by its grade.
const GRADE_STRIP_M: f64 = 20.0;
/// Grade colour saturates here: the I-84 main grade is 5.4 % (docs/design/roads.md §3.2).
const GRADE_FULL_SCALE: f64 = 0.06;
/// How long to wait for a TCP connection to a viewer before calling it unreachable.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(2);

/// One recording (.rrd file or viewer stream) of one scenario, possibly holding several runs.
pub struct Recorder {
    rec: RecordingStream,
    /// Human-readable sink, for errors.
    target: String,
    path: Option<PathBuf>,
    runs: Vec<LoggedRun>,
    /// Lowest point of the road surface, where the views draw their ground grid.
    ground_z_m: Option<f64>,
}

impl Recorder {
    /// Opens the sink for `scenario` now, before the simulation, so that an unwritable output
    /// directory, a missing `rerun` executable or an unreachable viewer is reported before any
    /// physics runs. `Ok(None)` for [`RerunMode::Off`]. In `save` mode the file is
    /// `<out_dir>/<scenario>.rrd` (characters other than `A-Za-z0-9._-` become `_`).
    pub fn open(
        mode: &RerunMode,
        out_dir: &Path,
        scenario: &str,
    ) -> Result<Option<Self>, RecordError> {
        // One application per scenario: the viewer keeps one layout per application, and the
        // layouts of two scenarios (their run names) differ.
        let app_id =
            rerun::ApplicationId::try_new(format!("truckbench_{scenario}")).map_err(|e| {
                RecordError::Open {
                    target: scenario.to_owned(),
                    message: e.to_string(),
                }
            })?;
        let builder = RecordingStreamBuilder::new(app_id)
            .recording_name(scenario)
            // The user asked for a recording: an inherited RERUN=off must not silently drop it.
            .enabled(true);
        let open_error = |target: &str, e: rerun::RecordingStreamError| RecordError::Open {
            target: target.to_owned(),
            message: e.to_string(),
        };
        let (rec, target, path) = match mode {
            RerunMode::Off => return Ok(None),
            RerunMode::Save => {
                std::fs::create_dir_all(out_dir).map_err(|source| RecordError::CreateDir {
                    path: out_dir.to_path_buf(),
                    source,
                })?;
                let path = out_dir.join(format!("{}.rrd", file_stem(scenario)));
                let target = path.display().to_string();
                let rec = builder.save(&path).map_err(|e| open_error(&target, e))?;
                (rec, target, Some(path))
            }
            RerunMode::Spawn => {
                let target = "a spawned viewer (`rerun` on PATH)".to_owned();
                let rec = builder.spawn().map_err(|e| open_error(&target, e))?;
                (rec, target, None)
            }
            RerunMode::Connect { url } => {
                check_reachable(url)?;
                let rec = builder
                    .connect_grpc_opts(url.clone())
                    .map_err(|e| open_error(url, e))?;
                (rec, url.clone(), None)
            }
        };
        rec.log_static("/", &ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(|e| open_error(&target, e))?;
        Ok(Some(Self {
            rec,
            target,
            path,
            runs: Vec::new(),
            ground_z_m: None,
        }))
    }

    /// The .rrd file, in `save` mode.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Static road geometry: the centreline (strips coloured by grade), the tracked lane's edges
    /// and the surface mesh (one neutral colour: height reads from the 3D view and the grid at
    /// road level), all in the world frame, plus a legend of the colours.
    pub fn log_road(&mut self, road: &Road, mesh: &RoadMesh) -> Result<(), RecordError> {
        let length = road.length_m();
        let n = (length / ROAD_SAMPLE_M).ceil().max(1.0) as usize;
        let points: Vec<_> = (0..=n)
            .map(|k| road.eval(length * k as f64 / n as f64))
            .collect();

        // Strips share their end points so the centreline stays continuous across colours.
        let per_strip = ((GRADE_STRIP_M / ROAD_SAMPLE_M).round() as usize).max(1);
        let pieces: Vec<&[RoadPoint]> = (0..n)
            .step_by(per_strip)
            .map(|start| &points[start..=(start + per_strip).min(n)])
            .collect();
        let strips = pieces
            .iter()
            .map(|piece| LineStrip3D::from_iter(piece.iter().map(|p| f32x3(p.position.into()))));
        let colours = pieces.iter().map(|piece| {
            let mean = piece.iter().map(|p| p.grade).sum::<f64>() / piece.len() as f64;
            grade_colour(mean, GRADE_FULL_SCALE)
        });
        self.log_static(
            "/road/centreline",
            &LineStrips3D::new(strips)
                .with_colors(colours)
                .with_radii([0.06_f32]),
        )?;

        // The lines the lane verdict scores against (fixed lines on a lane-change road).
        let lines = LaneLines::for_road(road, None);
        let edge = |left: bool| {
            LineStrip3D::from_iter(points.iter().map(|p| {
                let band = lines.band_at(p.s_m);
                let lateral = if left { band.left_m } else { band.right_m };
                let offset = p.left_normal() * lateral;
                let z = p.surface_z_at(lateral);
                [
                    (p.position.x + offset.x) as f32,
                    (p.position.y + offset.y) as f32,
                    z as f32,
                ]
            }))
        };
        self.log_static(
            "/road/lane_edges",
            &LineStrips3D::new([edge(true), edge(false)])
                .with_colors([[235, 235, 235]])
                .with_radii([0.08_f32]),
        )?;

        let vertices = mesh.vertices();
        let z_min = vertices.iter().map(|v| v.z).fold(f64::INFINITY, f64::min);
        self.ground_z_m = z_min.is_finite().then_some(z_min);
        self.log_static(
            "/road/mesh",
            &Mesh3D::new(vertices.iter().map(|v| f32x3(v.coords.into())))
                .with_triangle_indices(mesh.triangles().iter().copied())
                .with_albedo_factor(ROAD_SURFACE_RGB),
        )?;
        self.log_static("/road/legend", &TextDocument::new(LEGEND))?;

        // The attribution travels with the recording as it does with plots and tables.
        self.log_static(
            "/road/provenance",
            &TextDocument::new(provenance_text(road)),
        )
    }

    /// Logs one finished run under `/runs/<run_prefix>` and `/plots/*/<run_prefix>`. Several
    /// runs (controllers) of one scenario share a recording; their plots overlay. The road is
    /// used to put the plan and lookahead point (world x, y) onto the surface.
    pub fn log_run(
        &mut self,
        run_prefix: &str,
        trace: &Trace,
        boxes: &BodyBoxes,
        road: &Road,
    ) -> Result<(), RecordError> {
        let invalid = |reason: String| RecordError::InvalidRun {
            run: run_prefix.to_owned(),
            reason,
        };
        if run_prefix.is_empty() {
            return Err(invalid("the run prefix is empty".into()));
        }
        if self.runs.iter().any(|r| r.prefix == run_prefix) {
            return Err(invalid("already logged in this recording".into()));
        }
        if !(trace.sample_dt_s.is_finite() && trace.sample_dt_s > 0.0) {
            return Err(invalid(format!(
                "sample_dt_s = {} is not a positive time step",
                trace.sample_dt_s
            )));
        }
        let n = trace.samples.len();
        let writer = RunWriter {
            rec: &self.rec,
            run: run_prefix,
            run_index: self.runs.len(),
            trace,
            pose_rows: decimated_rows(n, trace.sample_dt_s, POSE_RATE_HZ),
            plan_rows: decimated_rows(n, trace.sample_dt_s, PLAN_RATE_HZ),
        };
        let series = writer.write_all(boxes, road)?;
        let has_cameras = !trace.samples.is_empty();
        self.runs.push(LoggedRun {
            prefix: run_prefix.to_owned(),
            chase_camera: has_cameras.then(|| cameras::chase_camera_path(run_prefix)),
            top_camera: has_cameras.then(|| cameras::top_camera_path(run_prefix)),
            start: trace.samples.first().map(|s| s.tractor.position),
            series,
        });
        Ok(())
    }

    /// Sends the blueprint (layout for the runs logged so far) and flushes the sink; in `save`
    /// mode the file is complete when this returns.
    pub fn finish(self) -> Result<Option<PathBuf>, RecordError> {
        let finish_error = |message: String| RecordError::Finish {
            target: self.target.clone(),
            message,
        };
        let named = self
            .name_runs_in_legends()
            .map_err(|e| finish_error(e.to_string()));
        let layout = blueprint::send(&self.rec, &self.runs, self.ground_z_m).map_err(finish_error);
        let flushed = self
            .rec
            .flush_blocking()
            .map_err(|e| finish_error(e.to_string()));
        // Dropping the last handle closes the sink (the file sink writes its footer then), so
        // the data is complete on disk even when the layout failed.
        let Self { rec, path, .. } = self;
        drop(rec);
        named?;
        layout?;
        flushed?;
        Ok(path)
    }

    /// Legends say "steer axle"; only when runs share the recording (their plots overlay) do
    /// they need the run too, so the names are rewritten once the last run is in.
    fn name_runs_in_legends(&self) -> Result<(), RecordError> {
        if self.runs.len() < 2 {
            return Ok(());
        }
        for run in &self.runs {
            for series in &run.series {
                let name = SeriesLines::update_fields()
                    .with_names([format!("{} {}", run.prefix, series.name)]);
                self.rec
                    .log_static(series.entity.clone(), &name)
                    .map_err(|e| log_error(&series.entity, e))?;
            }
        }
        Ok(())
    }

    fn log_static(
        &self,
        entity: &str,
        archetype: &dyn rerun::AsComponents,
    ) -> Result<(), RecordError> {
        let entity = EntityPath::from(entity);
        self.rec
            .log_static(entity.clone(), archetype)
            .map_err(|e| log_error(&entity, e))
    }
}

/// What the colours of the 3D views mean (shown beside the event log).
const LEGEND: &str = "Road: grey surface; white lines are the lane edges the lane verdict scores \
against; the centreline is coloured by grade (blue downhill, grey flat, red uphill, full colour \
at 6 %); the grid lies at the road's lowest point.\n\
Runs: boxes in the run's colour; the yellow ball is the tracking point, the larger magenta ball \
the lookahead point; dark dots are wheel contacts; the thin line in the run's colour is the \
controller's plan.";

fn file_stem(scenario: &str) -> String {
    let stem: String = scenario
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if stem.is_empty() {
        "recording".to_owned()
    } else {
        stem
    }
}

/// The gRPC sink connects lazily and would drop data silently; a TCP connect tells now.
fn check_reachable(url: &str) -> Result<(), RecordError> {
    let unreachable = |message: String| RecordError::Unreachable {
        url: url.to_owned(),
        message,
    };
    let parsed: rerun::external::re_uri::RedapUri = url
        .parse()
        .map_err(|e: rerun::external::re_uri::Error| unreachable(e.to_string()))?;
    let rerun::external::re_uri::RedapUri::Proxy(proxy) = parsed else {
        return Err(unreachable(
            "not a `/proxy` URL (expected rerun+http://HOST:PORT/proxy)".into(),
        ));
    };
    let host_port = format!("{}:{}", proxy.origin.host, proxy.origin.port);
    let addrs = host_port
        .to_socket_addrs()
        .map_err(|e| unreachable(format!("cannot resolve {host_port}: {e}")))?;
    let mut last = format!("{host_port} resolved to no address");
    for addr in addrs {
        match TcpStream::connect_timeout(&addr, CONNECT_TIMEOUT) {
            Ok(_) => return Ok(()),
            Err(e) => last = format!("{addr}: {e}"),
        }
    }
    Err(unreachable(last))
}

/// The road's label, parts, source, licence and attribution as plain text.
fn provenance_text(road: &Road) -> String {
    let p = &road.provenance;
    let mut lines = vec![format!("{}: {}", road.name, p.label())];
    if let Some(r) = &p.record {
        lines.push(r.parts_line());
        lines.push(format!("Source: {}", r.source));
        lines.push(format!("Licence: {}", r.licence));
    }
    lines.extend(p.attribution().map(String::from));
    lines.join("\n")
}
