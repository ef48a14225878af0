//! The viewer layout shipped inside every recording.
//!
//! The Rust SDK 0.36 expresses containers and views but has no setter for a view's properties
//! (a 3D view's eye and grid, a plot's time axis). We build the layout with the SDK, then add the
//! properties to the *same* blueprint store before activating it, exactly where the Python SDK
//! writes them (`view/<id>/<Archetype>`).

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView,
    Tabs, TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::{EyeControls3D, LineGrid3D, TimeAxis};
use rerun::external::re_sdk_types::datatypes::TimeRange;
use rerun::log::LogMsg;
use rerun::{
    AsComponents, EntityPath, RecordingStream, RecordingStreamBuilder, RecordingStreamResult,
};

use super::SIM_TIME;
use super::columns::{LoggedSeries, QUANTITIES};

/// What the layout needs to know of a logged run.
pub struct LoggedRun {
    pub prefix: String,
    /// The pinholes the chase and top views look through (`None` for an empty trace).
    pub chase_camera: Option<EntityPath>,
    pub top_camera: Option<EntityPath>,
    /// Tractor position at the first sample.
    pub start: Option<[f64; 3]>,
    pub series: Vec<LoggedSeries>,
}

/// Quantities shown stacked (cross-track error, steer); the rest share a tab group so every plot
/// is tall enough for its whole legend at 1600×1000.
const STACKED: usize = 2;
/// The grid is drawn this far below the road's lowest point so it never shows through the road.
const GRID_BELOW_ROAD_M: f64 = 0.05;

/// A property of one view: the view's blueprint path, the property archetype's name, its value.
type ViewProperty = (EntityPath, &'static str, Box<dyn AsComponents>);

/// Layout: left, a chase view through the first run's chase camera above a top (north-up)
/// view through its top camera; right, cross-track error and steer stacked, the other plots as
/// tabs, and the event log beside the colour legend. Each plot view holds `/plots/<quantity>/**`
/// (runs of several controllers overlay) and shows the whole run. The side panels start
/// collapsed so the views get the window. `ground_z_m` puts the 3D grid at road level.
pub fn send(
    rec: &RecordingStream,
    runs: &[LoggedRun],
    ground_z_m: Option<f64>,
) -> Result<(), String> {
    // The SDK builds blueprints on a stream that obeys the RERUN environment variable and
    // panics when that yields nothing; refuse here instead (the data is already recorded).
    if !rerun::decide_logging_enabled(true) {
        return Err("RERUN=off in the environment: the data is saved, its layout is not".into());
    }
    let followed = runs.first();
    let chase_name = match followed {
        Some(run) => format!("Chase: {}", run.prefix),
        None => "Road".to_owned(),
    };
    // Each view sees the road, the runs and its own camera, not the other view's.
    let contents = |hidden: fn(&LoggedRun) -> &Option<EntityPath>| {
        let mut queries = vec!["+ /road/**".to_owned(), "+ /runs/**".to_owned()];
        queries.extend(
            runs.iter()
                .filter_map(|r| hidden(r).as_ref())
                .map(|camera| format!("- {camera}")),
        );
        queries
    };
    let chase: ContainerLike = Spatial3DView::new(chase_name)
        .with_contents(contents(|r| &r.top_camera))
        .into();
    let top: ContainerLike = Spatial3DView::new("Top view (north up)")
        .with_contents(contents(|r| &r.chase_camera))
        .into();

    let mut properties: Vec<ViewProperty> = Vec::new();
    for (view, camera) in [
        (&chase, followed.and_then(|r| r.chase_camera.as_ref())),
        (&top, followed.and_then(|r| r.top_camera.as_ref())),
    ] {
        if let (Some(camera), Some(start)) = (camera, followed.and_then(|r| r.start)) {
            properties.push((
                view_path(view),
                "EyeControls3D",
                Box::new(eye(camera, start)),
            ));
        }
        if let Some(z) = ground_z_m {
            let plane =
                rerun::components::Plane3D::new([0.0, 0.0, 1.0], (z - GRID_BELOW_ROAD_M) as f32);
            let grid = LineGrid3D::new().with_plane(plane);
            properties.push((view_path(view), "LineGrid3D", Box::new(grid)));
        }
    }

    let mut plot = |q: &super::columns::Quantity| -> ContainerLike {
        let view: ContainerLike = TimeSeriesView::new(q.title)
            .with_origin(format!("/plots/{}", q.key))
            .into();
        let whole_run = TimeAxis::new().with_view_range(TimeRange::EVERYTHING);
        properties.push((view_path(&view), "TimeAxis", Box::new(whole_run)));
        view
    };
    let mut right: Vec<ContainerLike> = QUANTITIES[..STACKED].iter().map(&mut plot).collect();
    right.push(Tabs::new(QUANTITIES[STACKED..].iter().map(&mut plot)).into());
    right.push(
        Tabs::new([
            TextLogView::new("Events").with_origin("/runs").into(),
            TextDocumentView::new("Legend")
                .with_origin("/road/legend")
                .into(),
        ])
        .into(),
    );

    let layout = Horizontal::new([
        Vertical::new([chase, top])
            .with_row_shares([0.58, 0.42])
            .into(),
        Vertical::new(right)
            .with_row_shares([0.3, 0.26, 0.26, 0.18])
            .into(),
    ])
    .with_column_shares([0.55, 0.45]);
    let blueprint = rerun::blueprint::Blueprint::new(layout)
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_timeline(SIM_TIME)
                .with_state(PanelState::Collapsed),
        );
    send_with_properties(rec, &blueprint, &properties).map_err(|e| e.to_string())
}

/// An eye that looks through `camera`. Position and look target are set only because the viewer
/// keeps easing towards its default eye while they are unset, which makes a tracked camera lag.
fn eye(camera: &EntityPath, start: [f64; 3]) -> EyeControls3D {
    let target = start.map(|c| c as f32);
    EyeControls3D::new()
        .with_tracking_entity(camera)
        .with_position([target[0], target[1] - 30.0, target[2] + 10.0])
        .with_look_target(target)
        .with_eye_up([0.0_f32, 0.0, 1.0])
}

fn view_path(view: &ContainerLike) -> EntityPath {
    match view {
        ContainerLike::View(v) => v.blueprint_path(),
        _ => EntityPath::root(),
    }
}

/// Serialises `blueprint` through an in-memory stream, appends the view properties to the same
/// blueprint store, and sends everything to `rec` followed by the activation command.
fn send_with_properties(
    rec: &RecordingStream,
    blueprint: &rerun::blueprint::Blueprint,
    properties: &[ViewProperty],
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
    let (property_stream, property_msgs) = RecordingStreamBuilder::new(app_id)
        .recording_id(command.blueprint_id.recording_id().clone())
        .blueprint()
        .enabled(true)
        .memory()?;
    property_stream.set_time_sequence("blueprint", 0);
    for (view, name, property) in properties {
        property_stream.log(view.join(&EntityPath::from(*name)), property.as_ref())?;
    }
    messages.extend(
        property_msgs
            .take()
            .into_iter()
            .filter(|msg| matches!(msg, LogMsg::ArrowMsg(id, _) if *id == command.blueprint_id)),
    );
    rec.send_blueprint(messages, command);
    Ok(())
}
