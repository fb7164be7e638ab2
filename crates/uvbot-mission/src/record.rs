//! `compare.json`'s record of a mission: an output type of its own, so
//! the file keeps every key it has had while [`Mission`] holds each figure
//! once (the time's parts are also written at the top level, as
//! `uv_time_s`, `drive_time_s`, `arm_transit_s` and `execution_time_s`).

use serde::{Serialize, Serializer};
use uvbot_core::Pose2;

use crate::outcome::{CardNote, Coverage, Energy, LegSummary, MissionStatus, ObjectVerdict};
use crate::{Access, Mission, RobotKind, Safety, TimeBreakdown, TruthOutcome};

/// One mission as `compare.json` writes it (every field of [`Mission`]
/// but its dose cloud, in this order).
#[derive(Serialize)]
pub struct MissionRecord<'a> {
    robot: &'a RobotKind,
    start: &'a Pose2,
    stops: &'a [Pose2],
    stop_uv_s: &'a [f64],
    tour_exact: bool,
    missed_stops: usize,
    legs: &'a [LegSummary],
    uv_time_s: f64,
    drive_time_s: f64,
    arm_transit_s: f64,
    execution_time_s: f64,
    time: &'a TimeBreakdown,
    energy: &'a Energy,
    object_time_s: &'a [(String, f64)],
    card_dose_j_per_m2: &'a [f64],
    coverage: &'a Coverage,
    objects: &'a [ObjectVerdict],
    status: &'a MissionStatus,
    unreachable_points: usize,
    unreachable_by_object: &'a [(String, usize)],
    short_by_object: &'a [(String, usize)],
    unswept: &'a [(String, String, usize)],
    inaccessible_hotspots: &'a [(String, Access)],
    points: usize,
    card_notes: &'a [CardNote],
    truth: &'a Option<TruthOutcome>,
    safety: &'a Option<Safety>,
}

impl<'a> MissionRecord<'a> {
    /// The record of `m`.
    pub fn of(m: &'a Mission) -> MissionRecord<'a> {
        MissionRecord {
            robot: &m.robot,
            start: &m.start,
            stops: &m.stops,
            stop_uv_s: &m.stop_uv_s,
            tour_exact: m.tour_exact,
            missed_stops: m.missed_stops,
            legs: &m.legs,
            uv_time_s: m.uv_time_s(),
            drive_time_s: m.drive_time_s(),
            arm_transit_s: m.arm_transit_s(),
            execution_time_s: m.execution_time_s(),
            time: &m.time,
            energy: &m.energy,
            object_time_s: &m.object_time_s,
            card_dose_j_per_m2: &m.card_dose_j_per_m2,
            coverage: &m.coverage,
            objects: &m.objects,
            status: &m.status,
            unreachable_points: m.unreachable_points,
            unreachable_by_object: &m.unreachable_by_object,
            short_by_object: &m.short_by_object,
            unswept: &m.unswept,
            inaccessible_hotspots: &m.inaccessible_hotspots,
            points: m.points,
            card_notes: &m.card_notes,
            truth: &m.truth,
            safety: &m.safety,
        }
    }
}

impl Serialize for Mission {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        MissionRecord::of(self).serialize(s)
    }
}
