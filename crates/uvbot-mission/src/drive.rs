//! The tour driven: legs, retries, retraces, missed stops; with the true
//! robot simulated beside the belief.

use super::*;

/// How many times a leg is driven before its stop counts as missed: the
/// first attempt, then retries from wherever the robot came to rest (as a
/// navigation stack's recovery would).
pub const LEG_ATTEMPTS: usize = 3;

/// Where the true robot parked at a stop, what it believed, and how sure
/// AMCL was.
#[derive(Debug, Clone, Copy)]
pub(super) struct Parked {
    /// The true pose.
    pub(super) truth: TruePose,
    /// The estimate.
    pub(super) estimate: EstimatedPose,
    /// AMCL's position covariance `[xx, xy, yy]` and heading variance.
    pub(super) cov: ([f64; 3], f64),
}

/// The tour as driven.
pub(super) struct Driven {
    /// Visiting order (indices into the stops).
    pub(super) order: Vec<usize>,
    /// Whether the order is provably optimal.
    pub(super) exact: bool,
    /// The legs, each with its retries folded in.
    pub(super) legs: Vec<LegSummary>,
    /// Driving time, s.
    pub(super) drive_s: f64,
    /// Per stop (indices into the stops): the robot never got there within
    /// tolerance, so it does not disinfect there.
    pub(super) missed: Vec<bool>,
    /// Per stop, when the true robot is simulated: where it truly parked,
    /// what it believed, and how sure AMCL was.
    pub(super) parked: Vec<Option<Parked>>,
}

/// The cost matrix of the tour over `nodes` (the start, then the stops):
/// each node hands over to the grid at its nearest traversable cell, one
/// Dijkstra per node fills its row; a pair with no path costs more than any
/// path, so its leg comes last (and driving reports `NoPath`).
fn tour_costs(room: &Room, grid: &NavGrid, nodes: &[Pose2]) -> Vec<Vec<f64>> {
    let n = nodes.len();
    let reach = room.footprint.circumscribed_radius_m();
    let entry: Vec<Option<[f64; 2]>> = nodes
        .iter()
        .map(|p| grid.nearest_traversable([p.x_m, p.y_m], reach))
        .collect();
    let mut cost = vec![vec![0.0; n]; n];
    for a in 0..n {
        let field = entry[a].and_then(|e| cost_field(grid, e).ok());
        for b in 0..n {
            if a == b {
                continue;
            }
            let via_grid = match (&field, entry[a], entry[b]) {
                (Some(f), Some(ea), Some(eb)) => {
                    room.map.cell_of(eb[0], eb[1]).and_then(|(i, j)| {
                        let c = f[j * room.map.width + i];
                        let hand_over = (nodes[a].x_m - ea[0]).hypot(nodes[a].y_m - ea[1])
                            + (nodes[b].x_m - eb[0]).hypot(nodes[b].y_m - eb[1]);
                        c.is_finite().then_some(c + hand_over)
                    })
                }
                _ => None,
            };
            // no path: a large cost keeps the leg last; driving reports NoPath
            cost[a][b] = via_grid.unwrap_or(100.0 + 10.0 * nodes[a].distance(&nodes[b]));
        }
    }
    cost
}

/// Pops the poses driven back to the last one where the chassis can turn
/// on the spot keeping the room's clearance (at all, if none can), and
/// returns them in driving order (backing out along the way it came:
/// collision-free, the same time).
fn back_out(room: &Room, history: &mut Vec<Pose2>) -> Vec<Pose2> {
    let mut i = uvbot_nav::dwa::backout_index(history, &|p: &Pose2| room.turnable(p));
    if i == 0 && !history.first().is_some_and(|p| room.turnable(p)) {
        i = uvbot_nav::dwa::backout_index(history, &|p: &Pose2| room.turnable_at_all(p));
    }
    let back: Vec<Pose2> = history[i..].iter().rev().copied().collect();
    history.truncate(i + 1);
    back
}

/// Orders the stops and drives the loop start → stops → start: each leg
/// starts where the last one ended; a leg that ends off its goal is driven
/// again from there, up to [`LEG_ATTEMPTS`] times.
///
/// With `truth`, the poses driven are the robot's belief: the true robot
/// follows them closed-loop through its localization ([`SimulatedRobot`]).
pub(super) fn drive_tour(
    room: &Room,
    stops: &[Pose2],
    settings: &MissionSettings,
    truth: Option<&mut SimulatedRobot>,
    progress: &dyn Progress,
) -> Driven {
    let grid = room.grid();
    let mut nodes = vec![room.start];
    nodes.extend_from_slice(stops);
    let cost = tour_costs(room, &grid, &nodes);
    let t = tour::solve(&cost, &settings.tour);
    let mut order = t.order.clone();
    order.push(0);
    let mut d = TourDrive {
        room,
        grid: &grid,
        settings,
        truth,
        at: nodes[order[0]],
        history: vec![nodes[order[0]]],
        undock: None,
        dt: 1.0 / settings.dwa.control_rate_hz,
    };
    let mut legs = Vec::new();
    let mut missed = vec![false; stops.len()];
    let mut parked = vec![None; stops.len()];
    progress.stage("driving the tour, legs", (order.len() - 1) as u64);
    for w in order.windows(2) {
        let leg = d.leg(w[0], w[1], nodes[w[1]]);
        if let Some(k) = w[1].checked_sub(1) {
            if leg.status == LegStatus::Reached {
                parked[k] = d.parked();
            } else {
                missed[k] = true;
            }
        }
        legs.push(leg);
        progress.inc(1);
    }
    progress.finish();
    Driven {
        order: t.order[1..].iter().map(|&k| k - 1).collect(),
        exact: t.exact,
        drive_s: legs.iter().map(|l| l.time_s).sum(),
        legs,
        missed,
        parked,
    }
}

/// The robot on its tour: where it is (belief), every pose it drove, and
/// how it will leave the stop it is parked at.
struct TourDrive<'a> {
    room: &'a Room,
    grid: &'a NavGrid<'a>,
    settings: &'a MissionSettings,
    /// The true robot, when simulated.
    truth: Option<&'a mut SimulatedRobot>,
    at: Pose2,
    /// Every pose driven at full rate, as a stack: backing out pops it.
    /// Backing out goes to the last pose where the chassis could turn,
    /// however many legs ago (a row of stops along a corridor is left
    /// through its end).
    history: Vec<Pose2>,
    /// How to leave the stop the robot is parked at: back out along the
    /// way it came (collision-free, the same time) to the nearest pose
    /// where it can turn on the spot; with its time.
    undock: Option<(Vec<Pose2>, f64)>,
    dt: f64,
}

/// A leg's time and trajectory as it is driven.
#[derive(Default)]
struct LegLog {
    time_s: f64,
    trajectory: Vec<Pose2>,
}

impl TourDrive<'_> {
    /// One leg from node `from` to node `to` at `goal`: undock, drive (with
    /// retries), and on failure back out to where the robot can turn.
    fn leg(&mut self, from: usize, to: usize, goal: Pose2) -> LegSummary {
        let mut log = LegLog::default();
        if let Some((back, t)) = self.undock.take() {
            log.time_s += t;
            self.retrace(&back, &mut log);
        }
        let (leg, attempts) = self.drive_to(goal, &mut log);
        let mut retraced = false;
        if leg.status != LegStatus::Reached {
            // recovery: drive back along the poses driven (collision-free by
            // construction, the controls reversed, the same time) to the last
            // one where the chassis could turn, and go on from there
            let back = back_out(self.room, &mut self.history);
            if back.len() > 1 {
                log.time_s += (back.len() - 1) as f64 * self.dt;
                self.retrace(&back, &mut log);
                retraced = true;
            }
        }
        LegSummary {
            from,
            to,
            goal,
            status: leg.status,
            attempts,
            retraced,
            time_s: log.time_s,
            path_length_m: leg.path_length_m,
            final_error_m: leg.final_error_m,
            final_error_rad: leg.final_error_rad,
            trajectory: log.trajectory,
            end: self.at,
        }
    }

    /// Drives towards `goal`, again from where it came to rest while it is
    /// stuck, up to [`LEG_ATTEMPTS`] times; returns the last attempt and
    /// how many there were. Reaching the goal readies the undocking.
    fn drive_to(&mut self, goal: Pose2, log: &mut LegLog) -> (uvbot_nav::dwa::Leg, usize) {
        let mut attempts = 0;
        loop {
            attempts += 1;
            let mut leg = drive(
                self.grid,
                &self.room.footprint,
                self.at,
                goal,
                &self.settings.dwa,
            );
            if let Some(k) = self.follow(&leg.trajectory) {
                // the monitor halted it: the leg ends where it stood
                leg.trajectory.truncate(k + 1);
                leg.time_s = k as f64 * self.dt;
                leg.status = LegStatus::Halted;
            }
            log.time_s += leg.time_s;
            self.history
                .extend_from_slice(&leg.trajectory[1.min(leg.trajectory.len())..]);
            self.record(&leg.trajectory, log);
            if let Some(end) = leg.trajectory.last() {
                self.at = *end;
            }
            if leg.status == LegStatus::Reached {
                let back = back_out(self.room, &mut self.history);
                let t = (back.len() - 1) as f64 * self.dt;
                self.undock = Some((back, t));
            }
            if leg.status == LegStatus::Halted && attempts < LEG_ATTEMPTS {
                // the robot fitted a scan to the map where it halted: on
                // from where it now believes it is (where the chassis fits
                // on the map there; else from the pose it halted on, the
                // controller closing the difference)
                if let Some(t) = self.truth.as_deref() {
                    let p = t.estimate().pose();
                    let fp = &self.room.footprint;
                    if !fp.collides(self.grid.map, self.grid.field, p.x_m, p.y_m, p.yaw_rad) {
                        self.at = p;
                    }
                }
                continue;
            }
            let retry = matches!(leg.status, LegStatus::Stuck);
            if leg.status == LegStatus::Reached || !retry || attempts >= LEG_ATTEMPTS {
                return (leg, attempts);
            }
        }
    }

    /// Drives `back` (poses already known clear; popped from the history),
    /// ending at its last, or where the monitor halts it (the poses not
    /// driven go back on the history).
    fn retrace(&mut self, back: &[Pose2], log: &mut LegLog) {
        let driven = match self.follow(back) {
            Some(k) => {
                self.history
                    .extend(back[k..back.len() - 1].iter().rev().copied());
                log.time_s -= (back.len() - 1 - k) as f64 * self.dt;
                &back[..=k]
            }
            None => back,
        };
        self.record(driven, log);
        self.at = driven[driven.len() - 1];
    }

    /// Keeps every `trajectory_every`-th pose of `poses` in the leg's trajectory.
    fn record(&self, poses: &[Pose2], log: &mut LegLog) {
        let every = self.settings.trajectory_every.max(1);
        log.trajectory.extend(poses.iter().step_by(every).copied());
    }

    /// The true robot follows `believed`, when it is simulated; where its
    /// collision monitor halted it (the index of the pose it stood at).
    fn follow(&mut self, believed: &[Pose2]) -> Option<usize> {
        self.truth.as_deref_mut().and_then(|t| t.follow(believed))
    }

    /// Where the true robot parked, when it is simulated.
    fn parked(&self) -> Option<Parked> {
        self.truth.as_deref().map(|t| Parked {
            truth: t.true_pose(),
            estimate: t.estimate(),
            cov: t.covariance(),
        })
    }
}
