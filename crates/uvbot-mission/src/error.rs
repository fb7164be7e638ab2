//! What can stop a mission before it runs: its plan, its map, its start.

use super::*;

/// Errors of a mission.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// The plan could not be made.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The room could not be rasterized.
    #[error(transparent)]
    Map(#[from] uvbot_map::MapError),
    /// The room could not be prepared as listed (a piece that cannot be moved).
    #[error("preparing the room: {0}")]
    Prepare(String),
    /// An arm robot's mission was asked of a robot without an arm.
    #[error("{} has no arm: it does not plan", .0.name())]
    NotAnArmRobot(RobotKind),
    /// The scene's start pose puts the chassis into an obstacle.
    #[error("scene `{scene}`: the start pose ({x_m:.2} m, {y_m:.2} m, {yaw_deg:.0}°) puts the {length_m} × {width_m} m chassis into an object or a wall; move [room].start_pose")]
    StartOccupied {
        /// Scene name.
        scene: String,
        /// Chassis length, m.
        length_m: f64,
        /// Chassis width, m.
        width_m: f64,
        /// m.
        x_m: f64,
        /// m.
        y_m: f64,
        /// deg.
        yaw_deg: f64,
    },
    /// No free spot for the robot to start from.
    #[error("scene `{scene}`: the {length_m} × {width_m} m chassis (robot.chassis_size_m) cannot turn anywhere on the free floor: turning needs {turn_radius_m:.2} m of clearance around its centre, the most open spot of the map has {widest_m:.2} m; check the chassis size, the room's floor_polygon_m and the objects, or the map's resolution")]
    NoStart {
        /// Scene name.
        scene: String,
        /// Chassis length, m.
        length_m: f64,
        /// Chassis width, m.
        width_m: f64,
        /// Clearance the chassis needs to turn on the spot, m.
        turn_radius_m: f64,
        /// Largest clearance on the map, m.
        widest_m: f64,
    },
    /// A map given for the scene does not cover its floor.
    #[error("the map does not cover scene `{scene}`: its floor corner [{}, {}] lies outside the map's extent x {:.2} to {:.2} m, y {:.2} to {:.2} m; give the map recorded in this room (same frame as the scene)", corner[0], corner[1], extent[0], extent[2], extent[1], extent[3])]
    MapDoesNotCover {
        /// Scene name.
        scene: String,
        /// The first floor corner outside the map, m.
        corner: [f64; 2],
        /// The map's extent `[x0, y0, x1, y1]`, m.
        extent: [f64; 4],
    },
}

impl From<uvbot_arm::ArmError> for MissionError {
    fn from(e: uvbot_arm::ArmError) -> Self {
        MissionError::Plan(e.into())
    }
}

impl From<uvbot_dose::DoseError> for MissionError {
    fn from(e: uvbot_dose::DoseError) -> Self {
        MissionError::Plan(e.into())
    }
}

impl From<uvbot_optimize::OptimizeError> for MissionError {
    fn from(e: uvbot_optimize::OptimizeError) -> Self {
        MissionError::Plan(e.into())
    }
}
