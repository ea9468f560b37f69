//! The default layout, sent from Rust with the SDK's blueprint API (`rerun::blueprint`).
//!
//! ```text
//! ┌ Tracking ───────────────┬ Actuator ─────────┬ Controller ─────────┐
//! │ Position [mm]           │ Pressures [bar]   │ s1 [mm]             │
//! │  x_ref, x meas., x true │ Valve commands [V]│ s2 [m/s]            │
//! │ Velocity [m/s]          │ Friction [N]      │ s3 [N]              │
//! │ Tracking error [mm]     │                   │ Latency | Missed    │
//! │ Events (new reference)  │                   │                     │
//! └─────────────────────────┴───────────────────┴─────────────────────┘
//! ```

use std::time::Duration;

use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, TextLogView, TimePanel,
    TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::VisibleTimeRanges;
use rerun::external::re_sdk_types::blueprint::components::VisibleTimeRange;
use rerun::external::re_sdk_types::datatypes::{self, TimeInt, TimeRange, TimeRangeBoundary};
use rerun::log::LogMsg;
use rerun::{EntityPath, RecordingStream, RecordingStreamBuilder};

use crate::recorder::{APPLICATION_ID, TIMELINE_TIME};
use crate::ViewerError;

/// The default layout plus the blueprint paths of its time-series views.
#[derive(Debug)]
pub struct Layout {
    pub blueprint: Blueprint,
    /// `view/<uuid>` of every time-series view (where view properties go).
    pub time_series_views: Vec<EntityPath>,
}

fn view(name: &str, origin: &str, views: &mut Vec<EntityPath>) -> ContainerLike {
    let view: ContainerLike = TimeSeriesView::new(name).with_origin(origin).into();
    if let ContainerLike::View(v) = &view {
        views.push(v.blueprint_path());
    }
    view
}

/// The servo-loop layout: tracking on the left (position + reference over velocity and the
/// tracking error),
/// the actuator in the middle (pressures, valve commands, friction, adaptation), the controller on the right
/// (sliding surfaces, loop timing). Time panel on cycle time.
///
/// `live`: the time panel follows the newest data; otherwise (a file) it starts paused, showing
/// the whole run.
pub fn default_layout(live: bool) -> Layout {
    let mut views = Vec::new();
    let v = &mut views;
    let tracking = Vertical::new([
        view("Position [mm]", "/position", v),
        view("Velocity [m/s]", "/velocity", v),
        view("Tracking error x - x_ref [mm]", "/error", v),
        TextLogView::new("Events").with_origin("/events").into(),
    ])
    .with_name("Tracking")
    .with_row_shares([2.0, 1.0, 1.0, 0.4]);

    let actuator = Vertical::new([
        view("Chamber pressures [bar abs]", "/pressure", v),
        view("Valve commands [V]", "/valve", v),
        view("Friction [N]", "/friction", v),
        view("Adaptation: supply p_s for B [bar abs]", "/adaptation/supply_hat", v),
        view("Adaptation: mass M of the law [kg]", "/adaptation/mass_hat", v),
        view("Adaptation: friction scale of F_st, F_cl", "/adaptation/friction_scale", v),
    ])
    .with_name("Actuator");

    let timing = Horizontal::new([view("Loop latency [us]", "/timing/latency", v), view("Missed cycles", "/timing/missed_cycles", v)])
        .with_name("Loop timing");
    let controller = Vertical::new([
        view("Sliding surface s1 [mm]", "/surface/s1", v),
        view("Sliding surface s2 [m/s]", "/surface/s2", v),
        view("Sliding surface s3 [N]", "/surface/s3", v),
        timing.into(),
    ])
    .with_name("Controller");

    let root = Horizontal::new([tracking.into(), actuator.into(), controller.into()]).with_column_shares([1.4, 1.0, 1.0]);

    let blueprint = Blueprint::new(root)
        .with_auto_views(false)
        .with_auto_layout(false)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_timeline(TIMELINE_TIME)
                .with_play_state(if live { PlayState::Following } else { PlayState::Paused }),
        );
    Layout { blueprint, time_series_views: views }
}

/// The default layout's [`Blueprint`] alone (see [`default_layout`]).
pub fn default_blueprint(live: bool) -> Blueprint {
    default_layout(live).blueprint
}

/// The scrolling window of a live view: the last `window` of cycle time before the time cursor.
pub fn trailing_window(window: Duration) -> VisibleTimeRange {
    let ns = i64::try_from(window.as_nanos()).unwrap_or(i64::MAX);
    VisibleTimeRange(datatypes::VisibleTimeRange {
        timeline: TIMELINE_TIME.into(),
        range: TimeRange { start: TimeRangeBoundary::CursorRelative(TimeInt(-ns)), end: TimeRangeBoundary::CursorRelative(TimeInt(0)) },
    })
}

/// Sends the default layout to `stream`. With `window`, every time-series view shows only the
/// last `window` of cycle time before the cursor (which follows the newest data when `live`).
///
/// The SDK's `TimeSeriesView` (0.36.3) cannot set view properties (axis range, legend, visible
/// time range: `View::add_property` is crate-private), so the layout is rendered through the
/// SDK into memory, the `VisibleTimeRanges` properties are appended to the very same blueprint
/// store, and the whole is sent with `RecordingStream::send_blueprint` and the SDK's own
/// activation command.
pub fn send_default_blueprint(
    stream: &RecordingStream,
    live: bool,
    window: Option<Duration>,
    activation: BlueprintActivation,
) -> Result<(), ViewerError> {
    let layout = default_layout(live);
    let (capture, storage) = RecordingStreamBuilder::new(APPLICATION_ID).memory()?;
    layout.blueprint.send(&capture, activation)?;
    let mut messages = Vec::new();
    let mut command = None;
    for msg in storage.take() {
        match msg {
            LogMsg::BlueprintActivationCommand(cmd) => command = Some(cmd),
            msg if msg.store_id().is_blueprint() => messages.push(msg),
            _ => {}
        }
    }
    let Some(command) = command else {
        return Err(ViewerError::Blueprint("the SDK produced no blueprint activation command".to_owned()));
    };
    if let Some(window) = window {
        let (extra, extra_storage) = RecordingStreamBuilder::from_store_id(&command.blueprint_id).memory()?;
        extra.set_time_sequence("blueprint", 0);
        for path in &layout.time_series_views {
            extra.log(path.join(&EntityPath::from_single_string("VisibleTimeRanges")), &VisibleTimeRanges::new([trailing_window(window)]))?;
        }
        messages.extend(extra_storage.take().into_iter().filter(|m| matches!(m, LogMsg::ArrowMsg(..))));
    }
    stream.send_blueprint(messages, command);
    Ok(())
}
