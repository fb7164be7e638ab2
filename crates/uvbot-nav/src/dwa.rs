//! Driving one leg: A* for the global path, then a Dynamic Window Approach
//! controller (Fox, Burgard & Thrun 1997) that follows it under the
//! chassis' speed and acceleration limits, simulated at a fixed control
//! rate on the pose it is given (a differential drive moving on exact
//! arcs; on a mission that pose is the robot's belief, which the simulator
//! makes the true robot follow). Every control step the real rectangular footprint is checked
//! against the map; a sampled trajectory that would meet an obstacle within
//! the horizon is never chosen. Driving time is the simulated time.

use serde::Serialize;
use uvbot_map::Footprint;

use crate::astar::NavGrid;
use crate::wrap_angle;
use uvbot_core::Pose2;

mod park;
mod route;
mod turning;
use park::{face_the_path, next_waypoint, park, park_directly, parking_command, Step};
use route::{progress_along, route, Route};
pub use turning::{backout_index, line_exit};

/// Limits and tuning of the controller; every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DwaSettings {
    /// Forward speed limit, m/s. Default 0.5.
    pub max_speed_m_per_s: f64,
    /// Reverse speed limit, m/s. Default 0.1.
    pub max_reverse_m_per_s: f64,
    /// Turn-rate limit, rad/s. Default 1.0.
    pub max_turn_rad_per_s: f64,
    /// Linear acceleration limit, m/s². Default 0.5.
    pub max_accel_m_per_s2: f64,
    /// Angular acceleration limit, rad/s². Default 2.0.
    pub max_turn_accel_rad_per_s2: f64,
    /// Control rate, Hz. Default 10.
    pub control_rate_hz: f64,
    /// Look-ahead time of each sampled trajectory, s. Default 1.5.
    pub horizon_s: f64,
    /// Speed samples in the window. Default 9.
    pub speed_samples: usize,
    /// Turn-rate samples in the window. Default 15.
    pub turn_samples: usize,
    /// Distance of the followed point ahead on the path, m. Default 0.5.
    pub lookahead_m: f64,
    /// Position tolerance at the goal, m. Default 0.05.
    pub goal_tolerance_m: f64,
    /// Heading tolerance at the goal, rad. Default 5°.
    pub goal_tolerance_rad: f64,
    /// A leg that makes less than 2 cm progress in this time is stuck, s. Default 15.
    pub stuck_after_s: f64,
    /// Room kept beyond the chassis for the localization error to use when
    /// turning on the spot, m: the robot turns through every heading only
    /// where the swept disc keeps it (a tight stop is approached and left
    /// straight along its heading from such a spot), and a direct
    /// turn–straight–turn move between nearby stops turns only where the
    /// chassis grown by it is clear; a leg that cannot reach its goal so is
    /// driven with the exact tests. Default 5 cm (the localization error's
    /// p95 on the suite's rooms is 3–5 cm; BENCHMARKS.md); 0 drives on the
    /// exact tests alone.
    pub clearance_m: f64,
}

impl Default for DwaSettings {
    fn default() -> Self {
        DwaSettings {
            max_speed_m_per_s: 0.5,
            max_reverse_m_per_s: 0.1,
            max_turn_rad_per_s: 1.0,
            max_accel_m_per_s2: 0.5,
            max_turn_accel_rad_per_s2: 2.0,
            control_rate_hz: 10.0,
            horizon_s: 1.5,
            speed_samples: 9,
            turn_samples: 15,
            lookahead_m: 0.5,
            goal_tolerance_m: 0.05,
            goal_tolerance_rad: 5f64.to_radians(),
            stuck_after_s: 15.0,
            clearance_m: 0.05,
        }
    }
}

/// How a leg ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum LegStatus {
    /// At the goal within tolerance.
    Reached,
    /// The footprint at the start meets an obstacle.
    StartOccupied,
    /// The footprint at the goal meets an obstacle.
    GoalOccupied,
    /// A* found no path.
    NoPath,
    /// The controller made no progress (or ran out of time).
    Stuck,
    /// The collision monitor ([`crate::monitor`]) halted the robot: its
    /// scanners read something where the next step would take the chassis.
    Halted,
}

/// One simulated leg.
#[derive(Debug, Clone, Serialize)]
pub struct Leg {
    /// Outcome.
    pub status: LegStatus,
    /// Simulated driving time, s.
    pub time_s: f64,
    /// Distance driven, m.
    pub driven_m: f64,
    /// Length of the A* path, m (0 without one).
    pub path_length_m: f64,
    /// The A* path, m.
    pub path_m: Vec<[f64; 2]>,
    /// The true poses, one per control step.
    pub trajectory: Vec<Pose2>,
    /// Distance to the goal at the end, m.
    pub final_error_m: f64,
    /// Heading error at the end, rad.
    pub final_error_rad: f64,
    /// Index into `trajectory` where the parking manoeuvre began, if it
    /// did: backing out along the poses from there is how the robot leaves
    /// the stop again.
    pub parking_from: Option<usize>,
}

/// Advances a pose along the arc of `(v, w)` for `dt`.
pub fn step(p: Pose2, v: f64, w: f64, dt: f64) -> Pose2 {
    let th = p.yaw_rad;
    if w.abs() < 1e-9 {
        Pose2::new(p.x_m + v * dt * th.cos(), p.y_m + v * dt * th.sin(), th)
    } else {
        let r = v / w;
        let th2 = th + w * dt;
        Pose2::new(
            p.x_m + r * (th2.sin() - th.sin()),
            p.y_m - r * (th2.cos() - th.cos()),
            wrap_angle(th2),
        )
    }
}

/// Plans and drives one leg from `start` to `goal`, keeping the
/// clearance; where that leg does not reach its goal, the leg driven with
/// the exact tests instead, if it does.
pub fn drive(
    grid: &NavGrid,
    footprint: &Footprint,
    start: Pose2,
    goal: Pose2,
    s: &DwaSettings,
) -> Leg {
    let kept = drive_keeping(grid, footprint, start, goal, s);
    if kept.status == LegStatus::Reached || s.clearance_m <= 0.0 {
        return kept;
    }
    let exact = DwaSettings {
        clearance_m: 0.0,
        ..*s
    };
    let leg = drive_keeping(grid, footprint, start, goal, &exact);
    if leg.status == LegStatus::Reached {
        leg
    } else {
        kept
    }
}

/// [`drive`] keeping `s.clearance_m`, with no fallback.
fn drive_keeping(
    grid: &NavGrid,
    footprint: &Footprint,
    start: Pose2,
    goal: Pose2,
    s: &DwaSettings,
) -> Leg {
    let collides = |p: &Pose2| footprint.collides(grid.map, grid.field, p.x_m, p.y_m, p.yaw_rad);
    let turnable =
        |p: &Pose2| footprint.turnable_keeping(grid.map, grid.field, p.x_m, p.y_m, s.clearance_m);
    let roomy = footprint.grown(s.clearance_m);
    // with no clearance, the exact test (already made) says it all
    let crowded = |p: &Pose2| {
        s.clearance_m > 0.0 && roomy.collides(grid.map, grid.field, p.x_m, p.y_m, p.yaw_rad)
    };
    let tests = PoseTests {
        collides: &collides,
        crowded: &crowded,
        turnable: &turnable,
    };
    let mut leg = Leg {
        status: LegStatus::Reached,
        time_s: 0.0,
        driven_m: 0.0,
        path_length_m: 0.0,
        path_m: Vec::new(),
        trajectory: vec![start],
        final_error_m: start.distance(&goal),
        final_error_rad: wrap_angle(goal.yaw_rad - start.yaw_rad).abs(),
        parking_from: None,
    };
    if collides(&start) {
        leg.status = LegStatus::StartOccupied;
        return leg;
    }
    if collides(&goal) {
        leg.status = LegStatus::GoalOccupied;
        return leg;
    }
    // a goal a short straight move away (e.g. the next stop along the same
    // wall): turn, drive straight, turn, if every step of that is clear
    if start.distance(&goal) <= DIRECT_M {
        if let Some(direct) = park_directly(start, goal, s, &tests) {
            return direct_leg(leg, direct, start, goal, s);
        }
    }
    let Some(route) = route(grid, footprint, start, goal, &collides, &turnable) else {
        leg.status = LegStatus::NoPath;
        return leg;
    };
    leg.path_length_m = route.first.distance(&goal) + route.total;
    leg.path_m = route.pts.clone();
    follow(leg, &route, (start, goal), s, &tests)
}

/// The leg of a direct move (turn, straight, turn), all of it parking.
fn direct_leg(mut leg: Leg, direct: Vec<Pose2>, start: Pose2, goal: Pose2, s: &DwaSettings) -> Leg {
    leg.final_error_m = direct.last().map_or(0.0, |p| p.distance(&goal));
    leg.final_error_rad = direct
        .last()
        .map_or(0.0, |p| wrap_angle(goal.yaw_rad - p.yaw_rad).abs());
    leg.time_s = (direct.len() - 1) as f64 / s.control_rate_hz;
    leg.driven_m = direct.windows(2).map(|w| w[0].distance(&w[1])).sum();
    leg.path_length_m = start.distance(&goal);
    leg.path_m = vec![[start.x_m, start.y_m], [goal.x_m, goal.y_m]];
    leg.parking_from = Some(0);
    leg.trajectory = direct;
    leg
}

/// A test of a pose (whether the footprint there collides, or can turn).
type PoseTest<'a> = &'a dyn Fn(&Pose2) -> bool;

/// The controller's tests of a pose.
struct PoseTests<'a> {
    /// The exact footprint meets something.
    collides: PoseTest<'a>,
    /// The footprint grown by the clearance meets something (turning on
    /// the spot is allowed only where it does not).
    crowded: PoseTest<'a>,
    /// The chassis can turn on the spot through every heading, keeping the clearance.
    turnable: PoseTest<'a>,
}

/// Whether the step `(v, w)` ending at `next` turns the chassis on the
/// spot where it does not keep the clearance (the localization error would
/// swing its corners into what is near).
fn turns_crowded(v: f64, w: f64, next: &Pose2, tests: &PoseTests) -> bool {
    v.abs() < 1e-9 && w.abs() > 1e-9 && (tests.crowded)(next)
}

/// Where the controller is along a leg: the true pose and twist, the
/// time, and the phase (leaving a tight start, following the path, or
/// parking through the waypoints).
struct Drive {
    pose: Pose2,
    v: f64,
    w: f64,
    t: f64,
    leaving: Option<Pose2>,
    parking: bool,
    wp: usize,
    progress_idx: usize,
}

/// Drives `route` from `start` to `goal` at the control rate until the goal
/// is held, the robot is stuck, or the next step would collide.
fn follow(
    mut leg: Leg,
    route: &Route,
    (start, goal): (Pose2, Pose2),
    s: &DwaSettings,
    tests: &PoseTests,
) -> Leg {
    let dt = 1.0 / s.control_rate_hz;
    // straight stretches (out of the start, into the goal) may be driven
    // backwards at the reverse limit
    let straight = route.first.distance(&goal) + route.exit.map_or(0.0, |e| e.distance(&start));
    let time_limit =
        60.0 + 6.0 * route.total / s.max_speed_m_per_s + 3.0 * straight / s.max_reverse_m_per_s;
    let mut d = Drive {
        pose: start,
        v: 0.0,
        w: 0.0,
        t: 0.0,
        leaving: route.exit,
        parking: false,
        wp: 0,
        progress_idx: 0,
    };
    // a path that leaves behind the robot, from a start where it can turn:
    // turn on the spot to face it first (the controller would back along
    // it, into places where it cannot turn round)
    if route.exit.is_none() {
        if let Some(turned) = face_the_path(start, &route.pts, s, tests) {
            d.t = (turned.len() - 1) as f64 * dt;
            d.pose = turned[turned.len() - 1];
            leg.trajectory = turned;
        }
    }
    let mut watchdog = Watchdog::new(d.t);
    loop {
        let yaw_err = wrap_angle(goal.yaw_rad - d.pose.yaw_rad);
        if d.pose.distance(&goal) <= s.goal_tolerance_m
            && yaw_err.abs() <= s.goal_tolerance_rad
            && d.v.abs() < 1e-9
            && d.w.abs() < 1e-9
        {
            break;
        }
        if d.t > time_limit || d.t - watchdog.last_progress_t > s.stuck_after_s {
            leg.status = LegStatus::Stuck;
            break;
        }
        if d.leaving
            .is_some_and(|e| d.pose.distance(&e) <= s.goal_tolerance_m)
        {
            d.leaving = None;
        }
        d.parking |= d.leaving.is_none() && d.pose.distance(&route.first) < PARK_RADIUS_M;
        if d.parking && leg.parking_from.is_none() {
            leg.parking_from = Some(leg.trajectory.len() - 1);
        }
        let (cv, cw) = d.command(route, dt, s, tests);
        // the one place the true state moves: checked on the real footprint
        let next = step(d.pose, cv, cw, dt);
        if (tests.collides)(&next) {
            leg.status = LegStatus::Stuck;
            break;
        }
        leg.driven_m += d.pose.distance(&next);
        (d.pose, d.v, d.w) = (next, cv, cw);
        d.t += dt;
        leg.trajectory.push(d.pose);
        let (key, dist, yaw) = d.progress(route);
        watchdog.update(key, dist, yaw, d.t);
    }
    leg.time_s = d.t;
    leg.final_error_m = d.pose.distance(&goal);
    leg.final_error_rad = wrap_angle(goal.yaw_rad - d.pose.yaw_rad).abs();
    if leg.status == LegStatus::Reached
        && (leg.final_error_m > s.goal_tolerance_m || leg.final_error_rad > s.goal_tolerance_rad)
    {
        leg.status = LegStatus::Stuck;
    }
    leg
}

impl Drive {
    /// The twist for the next step, by phase.
    fn command(
        &mut self,
        route: &Route,
        dt: f64,
        s: &DwaSettings,
        tests: &PoseTests,
    ) -> (f64, f64) {
        let (pose, v, w) = (&self.pose, self.v, self.w);
        let collides = tests.collides;
        if let Some(e) = self.leaving {
            // out of a tight start: straight along its heading line
            park(pose, &e, s.goal_tolerance_m, v, w, dt, s)
        } else if self.parking {
            // the last centimetres: turn to the waypoint, drive straight
            // onto it, then turn on the spot to its heading
            self.wp = next_waypoint(pose, &route.waypoints, self.wp, s);
            let step = Step { dt, s, collides };
            parking_command(pose, &route.waypoints, self.wp, v, w, &step)
        } else {
            let pts = &route.pts;
            self.progress_idx = progress_along(pts, self.progress_idx, pose);
            let target_arc = (route.arc[self.progress_idx] + s.lookahead_m).min(route.total);
            let carrot_idx = route
                .arc
                .partition_point(|&a| a < target_arc)
                .min(pts.len() - 1);
            // none: every sample meets an obstacle within the horizon
            window_command(pose, v, w, pts[carrot_idx], dt, s, collides)
                .unwrap_or_else(|| brake(v, w, dt, s))
        }
    }

    /// Progress toward the current phase's target, for the watchdog: the
    /// exit, the path's end (by index along it), or the parking waypoint
    /// (position or heading), as (phase key, distance, heading error).
    fn progress(&self, route: &Route) -> (usize, f64, f64) {
        let pose = &self.pose;
        match (self.leaving, self.parking) {
            (Some(e), _) => (0, pose.distance(&e), 0.0),
            (None, false) => (
                1,
                -(self.progress_idx as f64) * 0.01 + pose.distance(&route.first) * 1e-3,
                0.0,
            ),
            (None, true) => (
                2 + self.wp,
                pose.distance(&route.waypoints[self.wp]),
                wrap_angle(route.waypoints[self.wp].yaw_rad - pose.yaw_rad).abs(),
            ),
        }
    }
}

/// Progress toward the current phase's target (the exit, the path's end,
/// a parking waypoint), for telling a stuck leg: the best distance and
/// heading error met in the phase, and when either last improved.
struct Watchdog {
    phase: usize,
    best_d: f64,
    best_yaw_err: f64,
    last_progress_t: f64,
}

impl Watchdog {
    fn new(t: f64) -> Watchdog {
        Watchdog {
            phase: usize::MAX,
            best_d: f64::INFINITY,
            best_yaw_err: f64::INFINITY,
            last_progress_t: t,
        }
    }

    /// At time `t`, in phase `key`, `d` from its target and `yaw` off.
    fn update(&mut self, key: usize, d: f64, yaw: f64, t: f64) {
        if key != self.phase {
            self.phase = key;
            self.best_d = d;
            self.best_yaw_err = yaw;
            self.last_progress_t = t;
        } else if d < self.best_d - 0.005 || yaw < self.best_yaw_err - 0.01 {
            self.best_d = self.best_d.min(d);
            self.best_yaw_err = self.best_yaw_err.min(yaw);
            self.last_progress_t = t;
        }
    }
}

/// Full braking for one control step.
/// Whether `cmd` for one step, then full braking on its arc, stays free.
fn stops_safely(
    pose: &Pose2,
    cmd: (f64, f64),
    dt: f64,
    s: &DwaSettings,
    collides: &dyn Fn(&Pose2) -> bool,
) -> bool {
    let (mut v, mut w) = cmd;
    let mut p = *pose;
    for _ in 0..100 {
        p = step(p, v, w, dt);
        if collides(&p) {
            return false;
        }
        if v.abs() < 1e-9 && w.abs() < 1e-9 {
            return true;
        }
        (v, w) = brake(v, w, dt, s);
    }
    true
}

/// Both speeds scaled by one factor, so that the robot stays on the arc it
/// is on (an arc a sample checked for the whole horizon).
fn brake(v: f64, w: f64, dt: f64, s: &DwaSettings) -> (f64, f64) {
    let mut f: f64 = 1.0;
    if v.abs() > 0.0 {
        f = f.min((v.abs() - s.max_accel_m_per_s2 * dt).max(0.0) / v.abs());
    }
    if w.abs() > 0.0 {
        f = f.min((w.abs() - s.max_turn_accel_rad_per_s2 * dt).max(0.0) / w.abs());
    }
    (f * v, f * w)
}

/// Within this distance of the goal the controller parks.
const PARK_RADIUS_M: f64 = 0.25;

/// Goals at most this far away are first tried by parking alone, m.
const DIRECT_M: f64 = 1.0;

/// The best command of the dynamic window: every `(v, ω)` sample reachable
/// within one control step is held for the horizon; samples whose arc meets
/// an obstacle are dropped; the rest are scored by how close the arc ends to
/// the followed path point, how well it faces it, and speed.
fn window_command(
    pose: &Pose2,
    v: f64,
    w: f64,
    carrot: [f64; 2],
    dt: f64,
    s: &DwaSettings,
    collides: &dyn Fn(&Pose2) -> bool,
) -> Option<(f64, f64)> {
    let steps = (s.horizon_s / dt).round().max(1.0) as usize;
    let samples = |lo: f64, hi: f64, n: usize| {
        let n = n.max(2);
        let mut xs: Vec<f64> = (0..n)
            .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
            .collect();
        if lo < 0.0 && hi > 0.0 {
            xs.push(0.0);
        }
        xs
    };
    let vs = samples(
        (v - s.max_accel_m_per_s2 * dt).max(-s.max_reverse_m_per_s),
        (v + s.max_accel_m_per_s2 * dt).min(s.max_speed_m_per_s),
        s.speed_samples,
    );
    let ws = samples(
        (w - s.max_turn_accel_rad_per_s2 * dt).max(-s.max_turn_rad_per_s),
        (w + s.max_turn_accel_rad_per_s2 * dt).min(s.max_turn_rad_per_s),
        s.turn_samples,
    );
    let mut choice: Option<(f64, f64, f64)> = None;
    for &cv in &vs {
        for &cw in &ws {
            let mut end = *pose;
            let mut free = true;
            for _ in 0..steps {
                end = step(end, cv, cw, dt);
                if collides(&end) {
                    free = false;
                    break;
                }
            }
            if !free {
                continue;
            }
            let dx = carrot[0] - end.x_m;
            let dy = carrot[1] - end.y_m;
            let heading = wrap_angle(dy.atan2(dx) - end.yaw_rad).abs();
            let score = dx.hypot(dy) + 0.4 * heading - 0.2 * cv;
            if choice.is_none_or(|(_, _, b)| score < b) {
                choice = Some((cv, cw, score));
            }
        }
    }
    choice.map(|(cv, cw, _)| (cv, cw))
}
