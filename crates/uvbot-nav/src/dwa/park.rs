//! Parking: the last stretch onto a goal (point at it, drive onto it, turn
//! to its heading) within the acceleration limits, alone or after the
//! dynamic window has brought the robot near.

use super::{brake, step, stops_safely, turns_crowded, window_command, DwaSettings, PoseTests};
use crate::wrap_angle;
use uvbot_core::Pose2;

/// Turning on the spot at `start` to face the path's first point 0.3 m
/// or more away, when the path leaves more than 100° off the heading and
/// the turn is clear: its poses, `start` first.
pub(super) fn face_the_path(
    start: Pose2,
    pts: &[[f64; 2]],
    s: &DwaSettings,
    tests: &PoseTests,
) -> Option<Vec<Pose2>> {
    let ahead = pts
        .iter()
        .find(|p| (p[0] - start.x_m).hypot(p[1] - start.y_m) >= 0.3)?;
    let yaw = (ahead[1] - start.y_m).atan2(ahead[0] - start.x_m);
    if wrap_angle(yaw - start.yaw_rad).abs() <= 100f64.to_radians() || !(tests.turnable)(&start) {
        return None;
    }
    park_directly(start, Pose2::new(start.x_m, start.y_m, yaw), s, tests)
}

/// The parking manoeuvre alone from `start` to `goal`, simulated on the
/// true state; `None` if any step (or braking from it) would collide, a
/// turn on the spot would not keep the clearance, or it does not arrive
/// within tolerance in time.
pub(super) fn park_directly(
    start: Pose2,
    goal: Pose2,
    s: &DwaSettings,
    tests: &PoseTests,
) -> Option<Vec<Pose2>> {
    let collides = tests.collides;
    let dt = 1.0 / s.control_rate_hz;
    let limit = 20.0 + 4.0 * start.distance(&goal) / s.max_reverse_m_per_s.min(s.max_speed_m_per_s);
    let (mut pose, mut v, mut w, mut t) = (start, 0.0f64, 0.0f64, 0.0);
    let mut out = vec![start];
    loop {
        if pose.distance(&goal) <= s.goal_tolerance_m
            && wrap_angle(goal.yaw_rad - pose.yaw_rad).abs() <= s.goal_tolerance_rad
            && v.abs() < 1e-9
            && w.abs() < 1e-9
        {
            return Some(out);
        }
        if t > limit {
            return None;
        }
        let cmd = park(&pose, &goal, s.goal_tolerance_m, v, w, dt, s);
        if !stops_safely(&pose, cmd, dt, s, collides) {
            return None;
        }
        let next = step(pose, cmd.0, cmd.1, dt);
        if collides(&next) || turns_crowded(cmd.0, cmd.1, &next, tests) {
            return None;
        }
        (pose, v, w) = (next, cmd.0, cmd.1);
        t += dt;
        out.push(pose);
    }
}

/// A command toward `target` within the acceleration limits.
fn limited(v: f64, w: f64, tv: f64, tw: f64, dt: f64, s: &DwaSettings) -> (f64, f64) {
    let dv = s.max_accel_m_per_s2 * dt;
    let dw = s.max_turn_accel_rad_per_s2 * dt;
    (
        tv.clamp(v - dv, v + dv)
            .clamp(-s.max_reverse_m_per_s, s.max_speed_m_per_s),
        tw.clamp(w - dw, w + dw)
            .clamp(-s.max_turn_rad_per_s, s.max_turn_rad_per_s),
    )
}

/// The fastest turn rate that can still stop within `err` rad.
fn braking_rate(err: f64, s: &DwaSettings) -> f64 {
    err.signum()
        * (2.0 * s.max_turn_accel_rad_per_s2 * err.abs())
            .sqrt()
            .min(s.max_turn_rad_per_s)
}

/// Position tolerance at a pre-goal (a turnable pose on a tight goal's
/// heading line), m.
pub(super) const PRE_GOAL_TOLERANCE_M: f64 = 0.01;

/// Parking: point at the goal (forwards or backwards), drive onto it
/// (within `tol_m`), turn to its heading.
pub(super) fn park(
    pose: &Pose2,
    goal: &Pose2,
    tol_m: f64,
    v: f64,
    w: f64,
    dt: f64,
    s: &DwaSettings,
) -> (f64, f64) {
    let dx = goal.x_m - pose.x_m;
    let dy = goal.y_m - pose.y_m;
    let d = dx.hypot(dy);
    // the goal's offset along the heading and across it
    let (c, sn) = (pose.yaw_rad.cos(), pose.yaw_rad.sin());
    let (along, across) = (c * dx + sn * dy, c * dy - sn * dx);
    let (tv, tw) = if d > 0.5 * tol_m && d <= 2.0 * tol_m && across.abs() <= 0.5 * tol_m {
        // close and nearly on the heading line: straight on (or back) to
        // abreast of it, no turn (a turn to face a goal centimetres away
        // would leave the heading off where the goal may allow no turn)
        let cap = if along > 0.0 {
            s.max_speed_m_per_s
        } else {
            s.max_reverse_m_per_s
        };
        let speed = (2.0 * s.max_accel_m_per_s2 * along.abs())
            .sqrt()
            .min(0.8 * along.abs() / dt)
            .min(cap);
        (along.signum() * speed, 0.0)
    } else if d > 0.5 * tol_m {
        let mut bearing = wrap_angle(dy.atan2(dx) - pose.yaw_rad);
        let mut dir = 1.0;
        if bearing.abs() > std::f64::consts::FRAC_PI_2 {
            bearing = wrap_angle(bearing - std::f64::consts::PI);
            dir = -1.0;
        }
        if bearing.abs() > 0.15 {
            if v.abs() > 1e-3 {
                // stop on the current arc before turning
                return brake(v, w, dt, s);
            }
            (0.0, braking_rate(bearing, s))
        } else {
            let cap = if dir > 0.0 {
                s.max_speed_m_per_s
            } else {
                s.max_reverse_m_per_s
            };
            let speed = (2.0 * s.max_accel_m_per_s2 * d)
                .sqrt()
                .min(0.8 * d / dt)
                .min(cap);
            (dir * speed, 2.0 * bearing)
        }
    } else {
        let err = wrap_angle(goal.yaw_rad - pose.yaw_rad);
        if err.abs() <= 0.5 * s.goal_tolerance_rad {
            (0.0, 0.0)
        } else {
            (
                0.0,
                braking_rate(err, s).clamp(-0.8 * err.abs() / dt, 0.8 * err.abs() / dt),
            )
        }
    };
    limited(v, w, tv, tw, dt, s)
}

/// Position tolerance at parking waypoint `k`: a pre-goal is met closely
/// (the goal beyond it may allow no turn, so the last stretch must start
/// on its heading line), the goal within the goal tolerance.
fn waypoint_tolerance_m(waypoints: &[Pose2], k: usize, s: &DwaSettings) -> f64 {
    if k + 1 < waypoints.len() {
        PRE_GOAL_TOLERANCE_M
    } else {
        s.goal_tolerance_m
    }
}

/// The waypoint parking heads for: the next one once `wp` is met.
pub(super) fn next_waypoint(
    pose: &Pose2,
    waypoints: &[Pose2],
    wp: usize,
    s: &DwaSettings,
) -> usize {
    let met = pose.distance(&waypoints[wp]) <= waypoint_tolerance_m(waypoints, wp, s)
        && wrap_angle(waypoints[wp].yaw_rad - pose.yaw_rad).abs() <= s.goal_tolerance_rad;
    if wp + 1 < waypoints.len() && met {
        wp + 1
    } else {
        wp
    }
}

/// What every command of a control step is chosen under: its length,
/// the settings, and the footprint test.
pub(super) struct Step<'a> {
    pub(super) dt: f64,
    pub(super) s: &'a DwaSettings,
    pub(super) collides: &'a dyn Fn(&Pose2) -> bool,
}

/// Parking's command onto waypoint `wp` from the twist `(v, w)`; where
/// there is no room for the manoeuvre, the window's toward it (or braking).
pub(super) fn parking_command(
    pose: &Pose2,
    waypoints: &[Pose2],
    wp: usize,
    v: f64,
    w: f64,
    step: &Step,
) -> (f64, f64) {
    let (dt, s, collides) = (step.dt, step.s, step.collides);
    let tol = waypoint_tolerance_m(waypoints, wp, s);
    let cmd = park(pose, &waypoints[wp], tol, v, w, dt, s);
    if stops_safely(pose, cmd, dt, s, collides) {
        return cmd;
    }
    let t = &waypoints[wp];
    window_command(pose, v, w, [t.x_m, t.y_m], dt, s, collides)
        .unwrap_or_else(|| brake(v, w, dt, s))
}
