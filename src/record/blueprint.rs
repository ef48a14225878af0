//! The viewer layout shipped inside every recording.
//!
//! The Rust SDK 0.36 expresses containers and views but has no setter for a 3D view's eye
//! (`EyeControls3D`: tracked entity, position, look target). We build the layout with the SDK,
//! then add the eye property to the *same* blueprint store before activating it, exactly where
//! the Python SDK writes it (`view/<id>/EyeControls3D`).

use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial3DView, Tabs, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
use rerun::external::re_sdk_types::blueprint::components::Eye3DKind;
use rerun::log::LogMsg;
use rerun::{EntityPath, RecordingStream, RecordingStreamBuilder, RecordingStreamResult};

use super::SIM_TIME;
use super::columns::QUANTITIES;
use crate::sim::Pose;

/// What the layout needs to know of a logged run.
pub struct LoggedRun {
    pub prefix: String,
    pub tractor: EntityPath,
    /// Tractor pose at the first sample (`None` for an empty trace).
    pub start: Option<Pose>,
}

/// Chase camera: this far behind and above the tractor at the start, in its heading.
const CHASE_BEHIND_M: f64 = 35.0;
const CHASE_ABOVE_M: f64 = 15.0;
/// Top view height above the tractor: about 100 m of road across a typical view.
const TOP_ABOVE_M: f64 = 120.0;
/// Quantities shown stacked; the rest share a tab group so every plot keeps a usable height.
const STACKED: usize = 4;

/// Layout: left, a chase view that follows the first run's tractor above a top (north-up) view
/// that follows it too; right, the main plots stacked (cross-track error, steer, speed,
/// lateral acceleration), the remaining plots as tabs, and the event log. Each plot view holds
/// `/plots/<quantity>/**`, so runs of several controllers overlay.
pub fn send(rec: &RecordingStream, runs: &[LoggedRun]) -> Result<(), String> {
    // The SDK builds blueprints on a stream that obeys the RERUN environment variable and
    // panics when that yields nothing; refuse here instead (the data is already recorded).
    if !rerun::decide_logging_enabled(true) {
        return Err("RERUN=off in the environment: the data is saved, its layout is not".into());
    }
    let scene = ["+ /road/**", "+ /runs/**"];
    let followed = runs.first();
    let chase_name = match followed {
        Some(run) => format!("Chase: {} tractor", run.prefix),
        None => "Road".to_owned(),
    };
    let chase: ContainerLike = Spatial3DView::new(chase_name).with_contents(scene).into();
    let top: ContainerLike = Spatial3DView::new("Top view (north up)")
        .with_contents(scene)
        .into();
    let eyes: Vec<(EntityPath, EyeControls3D)> = match followed.and_then(|r| Some((r, r.start?))) {
        Some((run, start)) => vec![
            (view_path(&chase), chase_eye(&run.tractor, &start)),
            (view_path(&top), top_eye(&run.tractor, &start)),
        ],
        None => Vec::new(),
    };

    let plot = |q: &super::columns::Quantity| -> ContainerLike {
        TimeSeriesView::new(q.title)
            .with_origin(format!("/plots/{}", q.key))
            .into()
    };
    let mut plots: Vec<ContainerLike> = QUANTITIES[..STACKED].iter().map(plot).collect();
    plots.push(Tabs::new(QUANTITIES[STACKED..].iter().map(plot)).into());
    plots.push(TextLogView::new("Events").with_origin("/runs").into());

    let layout = Horizontal::new([
        Vertical::new([chase, top]).into(),
        Vertical::new(plots).into(),
    ])
    .with_column_shares([0.55, 0.45]);
    let blueprint =
        Blueprint::new(layout).with_time_panel(TimePanel::new().with_timeline(SIM_TIME));
    send_with_eyes(rec, &blueprint, &eyes).map_err(|e| e.to_string())
}

fn view_path(view: &ContainerLike) -> EntityPath {
    match view {
        ContainerLike::View(v) => v.blueprint_path(),
        _ => EntityPath::root(),
    }
}

fn yaw_of(pose: &Pose) -> f64 {
    let [x, y, z, w] = pose.rotation_xyzw;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

fn chase_eye(tractor: &EntityPath, start: &Pose) -> EyeControls3D {
    let [x, y, z] = start.position;
    let yaw = yaw_of(start);
    let eye = [
        x - CHASE_BEHIND_M * yaw.cos(),
        y - CHASE_BEHIND_M * yaw.sin(),
        z + CHASE_ABOVE_M,
    ];
    EyeControls3D::new()
        .with_kind(Eye3DKind::Orbital)
        .with_tracking_entity(tractor)
        .with_position(eye.map(|c| c as f32))
        .with_look_target(start.position.map(|c| c as f32))
        .with_eye_up([0.0_f32, 0.0, 1.0])
}

fn top_eye(tractor: &EntityPath, start: &Pose) -> EyeControls3D {
    let [x, y, z] = start.position;
    EyeControls3D::new()
        .with_kind(Eye3DKind::Orbital)
        .with_tracking_entity(tractor)
        .with_position([x as f32, y as f32, (z + TOP_ABOVE_M) as f32])
        .with_look_target(start.position.map(|c| c as f32))
        // Looking straight down, "up" on screen is north.
        .with_eye_up([0.0_f32, 1.0, 0.0])
}

/// Serialises `blueprint` through an in-memory stream, appends the eye properties to the same
/// blueprint store, and sends everything to `rec` followed by the activation command.
fn send_with_eyes(
    rec: &RecordingStream,
    blueprint: &Blueprint,
    eyes: &[(EntityPath, EyeControls3D)],
) -> RecordingStreamResult<()> {
    let app_id = rec
        .store_info()
        .map(|info| info.application_id().clone())
        .unwrap_or_else(|| "truckbench".into());
    let (capture, captured) = RecordingStreamBuilder::new(app_id.clone())
        .enabled(true)
        .memory()?;
    let activation = BlueprintActivation {
        make_active: true,
        make_default: true,
    };
    blueprint.send(&capture, activation)?;
    let mut command = None;
    let mut messages = Vec::new();
    for msg in captured.take() {
        match msg {
            LogMsg::BlueprintActivationCommand(cmd) => command = Some(cmd),
            msg if msg.store_id().is_blueprint() => messages.push(msg),
            _ => {}
        }
    }
    let Some(command) = command else {
        // The SDK always ends a blueprint with its activation; without one there is nothing
        // to activate, so send nothing rather than a half blueprint.
        return Ok(());
    };
    let (eye_stream, eye_msgs) = RecordingStreamBuilder::new(app_id)
        .recording_id(command.blueprint_id.recording_id().clone())
        .blueprint()
        .enabled(true)
        .memory()?;
    eye_stream.set_time_sequence("blueprint", 0);
    for (view, eye) in eyes {
        eye_stream.log(view.join(&EntityPath::from("EyeControls3D")), eye)?;
    }
    messages.extend(
        eye_msgs
            .take()
            .into_iter()
            .filter(|msg| matches!(msg, LogMsg::ArrowMsg(id, _) if *id == command.blueprint_id)),
    );
    rec.send_blueprint(messages, command);
    Ok(())
}
