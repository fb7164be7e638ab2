//! A leg's route: the A* path between the way out of a tight start and
//! the way into a tight goal, with its arc length, and where along it the
//! robot is.

use uvbot_core::Pose2;
use uvbot_map::Footprint;

use super::line_exit;
use crate::astar::{astar, NavGrid};

/// Where a leg goes: its parking waypoints (a pre-goal on a tight goal's
/// heading line, then the goal), the exit out of a tight start, and the
/// A* path between (from the exit or start to the first waypoint) with
/// its arc length at each point.
pub(super) struct Route {
    pub(super) waypoints: Vec<Pose2>,
    pub(super) exit: Option<Pose2>,
    pub(super) first: Pose2,
    pub(super) pts: Vec<[f64; 2]>,
    pub(super) arc: Vec<f64>,
    pub(super) total: f64,
}

/// The leg's [`Route`]; `None` when A* finds no path.
pub(super) fn route(
    grid: &NavGrid,
    footprint: &Footprint,
    start: Pose2,
    goal: Pose2,
    collides: &dyn Fn(&Pose2) -> bool,
    turnable: &dyn Fn(&Pose2) -> bool,
) -> Option<Route> {
    // where the goal is too tight to turn on, park through a pre-goal on
    // the goal's heading line where turning is possible, and drive the last
    // stretch straight; leave a tight start the same way
    let mut waypoints = vec![goal];
    if let Some(pre) = line_exit(&goal, collides, turnable) {
        if pre != goal {
            waypoints.insert(0, pre);
        }
    }
    let exit = line_exit(&start, collides, turnable).filter(|e| *e != start);
    // a stop close to furniture may sit where the inscribed circle does
    // not fit although the rectangle does: plan from the nearest cell that
    // fits and let the controller cover the last few centimetres
    let reach = footprint.circumscribed_radius_m();
    let first = waypoints[0];
    let from = exit.unwrap_or(start);
    let a = grid.nearest_traversable([from.x_m, from.y_m], reach)?;
    let b = grid.nearest_traversable([first.x_m, first.y_m], reach)?;
    let path = astar(grid, a, b).ok()?;
    let mut pts = vec![[from.x_m, from.y_m]];
    pts.extend_from_slice(&path.points_m);
    // the path ends where parking begins; the straight stretch to the goal
    // is parking's
    pts.push([first.x_m, first.y_m]);
    // arc length along the path
    let mut arc = vec![0.0];
    for w in pts.windows(2) {
        let l = arc[arc.len() - 1] + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        arc.push(l);
    }
    let total = arc[arc.len() - 1];
    Some(Route {
        waypoints,
        exit,
        first,
        pts,
        arc,
        total,
    })
}

/// Where on the path the robot is: the nearest of the 40 points from the
/// last one on.
pub(super) fn progress_along(pts: &[[f64; 2]], from: usize, pose: &Pose2) -> usize {
    let window_end = (from + 40).min(pts.len() - 1);
    let mut best = (from, f64::INFINITY);
    for (k, p) in pts.iter().enumerate().take(window_end + 1).skip(from) {
        let d = (p[0] - pose.x_m).hypot(p[1] - pose.y_m);
        if d < best.1 {
            best = (k, d);
        }
    }
    best.0
}
