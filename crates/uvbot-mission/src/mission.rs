//! A whole disinfection mission of one robot in one room: the map, the
//! stops, their order, the driving (simulated), the UV time, and the
//! evaluation on the dosimeter cards and on every surface point.
//!
//! The three robots of the paper ([`RobotKind`]) run on the same scene,
//! dose model and cards:
//! - **Armbot-H**: the arm sweeps hotspot objects (22 mJ/cm²); the rest is
//!   dosed to 5 mJ/cm² by the back lamps and the arm's incidental light, all
//!   dwell times in one LP.
//! - **Armbot-F**: the arm sweeps every object at the hotspot standard, one
//!   constant head speed per object.
//! - **Towerbot**: no arm; four 15 W tubes on a tower, a fixed loop of stops
//!   through the room's free space, a fixed time at each.
//!
//! Execution time ET = UV time + driving time (simulated DWA legs) + arm
//! transit between segments at the head-speed limit.

use serde::Serialize;
use uvbot_arm::BasePose;
use uvbot_core::{Point3, Vector3};
use uvbot_dose::{DoseMatrix, DoseMatrixSettings, Emitter, LampSpec, Tube};
use uvbot_map::{DistanceField, Footprint, GridMap, RasterSettings};
use uvbot_nav::astar::{cost_field, NavGrid};
use uvbot_nav::dwa::{drive, DwaSettings, LegStatus};
use uvbot_nav::tour::{self, TourSettings};
use uvbot_nav::Pose2;
use uvbot_scene::Scene;

use crate::{plan_where, ArmObjects, Dosing, MissionError, PlanSettings, Progress};

/// The robots compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum RobotKind {
    /// The paper's system: hotspot-aware arm dosing, one joint LP.
    ArmbotH,
    /// Uniform arm dosing of every object, no tiers.
    ArmbotF,
    /// A lamp tower on a fixed path with fixed times.
    Towerbot,
}

impl RobotKind {
    /// The three, in the paper's table order.
    pub const ALL: [RobotKind; 3] = [RobotKind::Towerbot, RobotKind::ArmbotF, RobotKind::ArmbotH];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            RobotKind::ArmbotH => "Armbot-H",
            RobotKind::ArmbotF => "Armbot-F",
            RobotKind::Towerbot => "Towerbot",
        }
    }
}

/// The tower of the Towerbot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TowerSettings {
    /// Tubes on the tower. Default 4 (the paper).
    pub tubes: usize,
    /// Each tube: default Philips 15 W (4.0 W UV-C over 0.437 m).
    pub lamp: LampSpec,
    /// Height of the tubes' centres, m. Default 1.0.
    pub tube_centre_height_m: f64,
    /// Radius of the ring of tubes around the tower axis, m. Default 0.1.
    pub ring_radius_m: f64,
    /// Time at each stop, s. Default 900 (the operators' fixed time).
    pub stop_time_s: f64,
    /// Free floor per stop, m² (the number of stops). Default 5.
    pub floor_per_stop_m2: f64,
}

impl Default for TowerSettings {
    fn default() -> Self {
        TowerSettings {
            tubes: 4,
            lamp: LampSpec::PHILIPS_15W,
            tube_centre_height_m: 1.0,
            ring_radius_m: 0.1,
            stop_time_s: 900.0,
            floor_per_stop_m2: 5.0,
        }
    }
}

/// Settings of a mission.
#[derive(Debug, Clone)]
pub struct MissionSettings {
    /// The plan (dose matrix, LP); `arm_objects` and `dosing` are set per robot.
    pub plan: PlanSettings,
    /// The controller.
    pub dwa: DwaSettings,
    /// The tour solver.
    pub tour: TourSettings,
    /// The Towerbot.
    pub tower: TowerSettings,
    /// Every how many control steps a leg's trajectory records a pose.
    /// Default 5 (every 0.5 s at the default 10 Hz); 1 records every step.
    pub trajectory_every: usize,
}

impl Default for MissionSettings {
    fn default() -> Self {
        MissionSettings {
            plan: PlanSettings::default(),
            dwa: DwaSettings::default(),
            tour: TourSettings::default(),
            tower: TowerSettings::default(),
            trajectory_every: 5,
        }
    }
}

/// One driven leg, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct LegSummary {
    /// Tour node it starts from (0 the start pose).
    pub from: usize,
    /// Tour node it ends at.
    pub to: usize,
    /// The pose it drives to, `[x, y, yaw]`.
    pub goal: [f64; 3],
    /// Outcome (of the last attempt).
    pub status: LegStatus,
    /// Times it was driven ([`LEG_ATTEMPTS`] at most).
    pub attempts: usize,
    /// Whether, having failed, the robot drove back along its track to
    /// where the leg began (its time is in `time_s`).
    pub retraced: bool,
    /// Simulated time, all attempts, s.
    pub time_s: f64,
    /// A* path length (of the last attempt), m.
    pub path_length_m: f64,
    /// Final position error, m.
    pub final_error_m: f64,
    /// Final heading error, rad.
    pub final_error_rad: f64,
    /// The driven poses (backing out of the last stop, the attempts, any
    /// retrace), every [`MissionSettings::trajectory_every`]-th control
    /// step, starting where the last leg ended.
    pub trajectory: Vec<[f64; 3]>,
    /// Where the robot came to rest, `[x, y, yaw]`.
    pub end: [f64; 3],
}

/// Coverage on cards and surface points.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Coverage {
    /// Hotspot cards at or above the evaluation dose (25 mJ/cm²).
    pub hotspot_cards_ok: usize,
    /// Hotspot cards.
    pub hotspot_cards: usize,
    /// Cards at or above the other target (5 mJ/cm²).
    pub cards_ok: usize,
    /// Cards.
    pub cards: usize,
    /// Hotspot surface area at or above 25 mJ/cm², share.
    pub hotspot_area_share: f64,
    /// Target surface area at or above 5 mJ/cm², share.
    pub area_share: f64,
}

impl Coverage {
    /// HCR, %.
    pub fn hcr_percent(&self) -> f64 {
        100.0 * self.hotspot_cards_ok as f64 / self.hotspot_cards.max(1) as f64
    }
    /// OCR, %.
    pub fn ocr_percent(&self) -> f64 {
        100.0 * self.cards_ok as f64 / self.cards.max(1) as f64
    }
}

/// One robot's mission.
#[derive(Debug, Clone, Serialize)]
pub struct Mission {
    /// Which robot.
    pub robot: RobotKind,
    /// The start pose (by the door).
    pub start: Pose2,
    /// Stops in visiting order.
    pub stops: Vec<Pose2>,
    /// Lamps-on time at each stop, in visiting order, s.
    pub stop_uv_s: Vec<f64>,
    /// Whether the order is provably optimal.
    pub tour_exact: bool,
    /// Stops the robot never reached within tolerance (after its retries):
    /// nothing is disinfected there.
    pub missed_stops: usize,
    /// The legs, start → stops → start.
    pub legs: Vec<LegSummary>,
    /// Lamps on, s.
    pub uv_time_s: f64,
    /// Driving, s.
    pub drive_time_s: f64,
    /// Arm moves between segments, s.
    pub arm_transit_s: f64,
    /// ET, s.
    pub execution_time_s: f64,
    /// UV time per object (arm segments), s.
    pub object_time_s: Vec<(String, f64)>,
    /// Dose of each card, J/m².
    pub card_dose_j_per_m2: Vec<f64>,
    /// Coverage.
    pub coverage: Coverage,
    /// LP status, or `fixed` for the Towerbot.
    pub status: String,
    /// Points no column can dose to target.
    pub unreachable_points: usize,
    /// Points no column can dose to target, per object id (objects with any).
    pub unreachable_by_object: Vec<(String, usize)>,
    /// What the arm's sweep leaves out, per object: `(object id, reason,
    /// segments)`.
    pub unswept: Vec<(String, String, usize)>,
    /// Hotspot objects the base cannot get to, with why.
    pub inaccessible_hotspots: Vec<(String, Access)>,
    /// Sampled points.
    pub points: usize,
    /// Each card below its threshold (25 mJ/cm² on hotspots, else 5), and why.
    pub card_notes: Vec<CardNote>,
}

/// A card below its threshold.
#[derive(Debug, Clone, Serialize)]
pub struct CardNote {
    /// Card id.
    pub card: String,
    /// Object id.
    pub object: String,
    /// Its dose, mJ/cm².
    pub dose_mj_per_cm2: f64,
    /// Its threshold, mJ/cm².
    pub threshold_mj_per_cm2: f64,
    /// Why.
    pub why: CardWhy,
}

/// Why a card is below its threshold.
#[derive(Debug, Clone, Serialize)]
pub enum CardWhy {
    /// The robot runs a fixed path and time, not a plan (Towerbot).
    FixedTime,
    /// The plan doses it, but the robot did not get to some of its stops
    /// (driving failed after its retries), so it was not.
    StopsMissed {
        /// Stops missed in the mission.
        missed: usize,
    },
    /// The surface under the card is one no column can dose to its target:
    /// the arm's sweep of the object leaves it out (the object's unswept
    /// segments by reason, e.g. `12 too low`) and the lamps elsewhere do
    /// not make up for it.
    NotReached {
        /// The object's unswept segments, by reason.
        unswept: String,
    },
    /// Dosed to its planning target, which is below the card threshold
    /// (hotspots are planned to 22 mJ/cm² and judged at 25, as in the paper).
    PlannedBelowThreshold {
        /// The planning target, mJ/cm².
        target_mj_per_cm2: f64,
    },
    /// Below its planning target: the card lies between sampled points
    /// (the nearest one is this far away).
    BetweenSamples {
        /// m.
        nearest_point_m: f64,
    },
}

/// The notes of the cards below threshold. `plan` is `None` for a robot
/// that runs no plan; `missed` is how many of its stops were not reached.
fn card_notes(
    scene: &Scene,
    cards: &[f64],
    plan: Option<&crate::Plan>,
    missed: usize,
) -> Vec<CardNote> {
    let mut out = Vec::new();
    for (k, (card, &d)) in scene.cards.iter().zip(cards).enumerate() {
        let obj = &scene.objects[card.object];
        let thr = if obj.hotspot {
            scene.standards.hcr_threshold_j_per_m2
        } else {
            scene.standards.ocr_threshold_j_per_m2
        };
        if d >= thr {
            continue;
        }
        let why = match plan {
            None => CardWhy::FixedTime,
            Some(plan) if missed > 0 && plan.card_dose_j_per_m2[k] >= thr => {
                CardWhy::StopsMissed { missed }
            }
            Some(plan) => {
                let nearest = plan
                    .points
                    .points
                    .iter()
                    .enumerate()
                    // on the card's object, on the card's side of it
                    .filter(|(_, p)| {
                        p.object as usize == card.object && p.normal.dot(&card.normal) > 0.7
                    })
                    .map(|(k, p)| (k, (p.position_m - card.position_m).norm()))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                match nearest {
                    Some((k, _)) if plan.solution.unreachable_rows.binary_search(&k).is_ok() => {
                        let unswept: Vec<String> = plan
                            .arm
                            .unswept
                            .iter()
                            .filter(|u| u.object == card.object)
                            .map(|u| format!("{} {}", u.segments, u.reason.describe()))
                            .collect();
                        CardWhy::NotReached {
                            unswept: if unswept.is_empty() {
                                "not swept by the arm".into()
                            } else {
                                unswept.join(", ")
                            },
                        }
                    }
                    Some((k, dist)) => {
                        let target = plan.target_j_per_m2[k];
                        if d >= target * (1.0 - 1e-6) {
                            CardWhy::PlannedBelowThreshold {
                                target_mj_per_cm2: uvbot_core::dose_mj_per_cm2(target),
                            }
                        } else {
                            CardWhy::BetweenSamples {
                                nearest_point_m: dist,
                            }
                        }
                    }
                    None => CardWhy::NotReached {
                        unswept: "no sampled surface".into(),
                    },
                }
            }
        };
        out.push(CardNote {
            card: card.id.clone(),
            object: obj.id.clone(),
            dose_mj_per_cm2: uvbot_core::dose_mj_per_cm2(d),
            threshold_mj_per_cm2: uvbot_core::dose_mj_per_cm2(thr),
            why,
        });
    }
    out
}

impl std::fmt::Display for CardWhy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CardWhy::FixedTime => write!(f, "fixed path and time, shadowed or too far"),
            CardWhy::StopsMissed { missed } => write!(
                f,
                "planned above it, but {missed} stops the robot could not drive to were not dosed"
            ),
            CardWhy::NotReached { unswept } => {
                write!(f, "the surface under it cannot reach its target even with every column at its dwell cap (the object's sweep leaves out: {unswept})")
            }
            CardWhy::PlannedBelowThreshold { target_mj_per_cm2 } => write!(
                f,
                "dosed to its {target_mj_per_cm2:.0} mJ/cm² planning target, below the card threshold"
            ),
            CardWhy::BetweenSamples { nearest_point_m } => write!(
                f,
                "between sampled points (nearest {:.1} cm away)",
                100.0 * nearest_point_m
            ),
        }
    }
}

impl Mission {
    /// Legs that ended at their goal.
    pub fn legs_reached(&self) -> usize {
        self.legs
            .iter()
            .filter(|l| l.status == LegStatus::Reached)
            .count()
    }
}

/// The room's map, its distance field, and what they are for.
pub struct Room {
    /// Planning map.
    pub map: GridMap,
    /// Its distance field.
    pub field: DistanceField,
    /// The chassis.
    pub footprint: Footprint,
    /// Where missions start and end.
    pub start: Pose2,
    /// Traversable cells connected to the start.
    pub connected: Vec<bool>,
}

impl Room {
    /// Rasterizes the scene and takes its start pose (an error if the
    /// chassis does not fit there), or finds one: the pose nearest the
    /// door (an object of class `door`; else the room's most open spot)
    /// where the chassis can turn on the spot, facing into the room.
    pub fn new(scene: &Scene) -> Result<Room, MissionError> {
        let map = GridMap::from_scene(scene, &RasterSettings::for_scene(scene))?;
        Room::with_map(scene, map)
    }

    /// As [`Room::new`], driving on a given map (e.g. one recorded by a real
    /// robot, read with [`uvbot_map::ros::read`]).
    pub fn with_map(scene: &Scene, map: GridMap) -> Result<Room, MissionError> {
        let (x0, y0) = (map.origin_m[0], map.origin_m[1]);
        let (x1, y1) = (
            x0 + map.width as f64 * map.resolution_m,
            y0 + map.height as f64 * map.resolution_m,
        );
        if let Some(c) = scene
            .floor_polygon_m
            .iter()
            .find(|c| !(c[0] >= x0 && c[0] <= x1 && c[1] >= y0 && c[1] <= y1))
        {
            return Err(MissionError::MapDoesNotCover {
                scene: scene.name.clone(),
                corner: *c,
                extent: [x0, y0, x1, y1],
            });
        }
        let field = DistanceField::new(&map);
        let footprint = Footprint {
            length_m: scene.robot.chassis_size_m.x,
            width_m: scene.robot.chassis_size_m.y,
        };
        let n = scene.floor_polygon_m.len() as f64;
        let centroid = scene
            .floor_polygon_m
            .iter()
            .fold([0.0, 0.0], |a, v| [a[0] + v[0] / n, a[1] + v[1] / n]);
        let door = scene.objects.iter().find(|o| o.class == "door").map(|o| {
            let (lo, hi) = o.bounds();
            [0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y)]
        });
        let turnable = |x: f64, y: f64| {
            (0..16).all(|k| {
                !footprint.collides(&map, &field, x, y, k as f64 * std::f64::consts::TAU / 16.0)
            })
        };
        if let Some([x, y, yaw]) = scene.start_pose {
            if footprint.collides(&map, &field, x, y, yaw) {
                return Err(MissionError::StartOccupied {
                    scene: scene.name.clone(),
                    length_m: footprint.length_m,
                    width_m: footprint.width_m,
                    x_m: x,
                    y_m: y,
                    yaw_deg: yaw.to_degrees(),
                });
            }
            let mut room = Room {
                map,
                field,
                footprint,
                start: Pose2::new(x, y, yaw),
                connected: Vec::new(),
            };
            room.connected = connected_cells(&room.grid(), &room.start);
            return Ok(room);
        }
        let mut best: Option<([f64; 2], f64)> = None;
        for j in 0..map.height {
            for i in 0..map.width {
                let c = map.center(i, j);
                if field.at(i, j) < footprint.circumscribed_radius_m() - 0.1
                    || !turnable(c[0], c[1])
                {
                    continue;
                }
                let score = match door {
                    Some(d) => (c[0] - d[0]).hypot(c[1] - d[1]),
                    None => -field.at(i, j),
                };
                if best.is_none_or(|(_, b)| score < b) {
                    best = Some((c, score));
                }
            }
        }
        let Some((c, _)) = best else {
            let widest = (0..map.height)
                .flat_map(|j| (0..map.width).map(move |i| (i, j)))
                .map(|(i, j)| field.at(i, j))
                .fold(0.0f64, f64::max);
            return Err(MissionError::NoStart {
                scene: scene.name.clone(),
                length_m: footprint.length_m,
                width_m: footprint.width_m,
                turn_radius_m: footprint.circumscribed_radius_m(),
                widest_m: widest,
            });
        };
        let yaw = (centroid[1] - c[1]).atan2(centroid[0] - c[0]);
        let mut room = Room {
            map,
            field,
            footprint,
            start: Pose2::new(c[0], c[1], yaw),
            connected: Vec::new(),
        };
        room.connected = connected_cells(&room.grid(), &room.start);
        Ok(room)
    }

    /// The planner's view of the grid.
    pub fn grid(&self) -> NavGrid<'_> {
        NavGrid {
            map: &self.map,
            field: &self.field,
            robot_radius_m: self.footprint.inscribed_radius_m(),
            penalty_weight: 2.0,
            penalty_distance_m: 0.6,
        }
    }

    /// Whether the base can stand at `pose` and drive there from the start:
    /// the real footprint is free, the pose can be turned on or reached
    /// straight along its heading from a spot that can
    /// ([`uvbot_nav::dwa::line_exit`]), and a traversable cell connected to
    /// the start lies within reach of the controller.
    pub fn admissible(&self, pose: &BasePose) -> bool {
        let collides = |p: &Pose2| {
            self.footprint
                .collides(&self.map, &self.field, p.x_m, p.y_m, p.yaw_rad)
        };
        let p = pose2(pose);
        !collides(&p)
            && uvbot_nav::dwa::line_exit(&p, &collides)
                .is_some_and(|e| self.near_connected(e.x_m, e.y_m))
    }

    /// Whether a traversable cell connected to the start lies within the
    /// controller's hand-over distance (the circumscribed radius) of a point.
    pub fn near_connected(&self, x_m: f64, y_m: f64) -> bool {
        let Some((ci, cj)) = self.map.cell_of(x_m, y_m) else {
            return false;
        };
        let k = (self.footprint.circumscribed_radius_m() / self.map.resolution_m).ceil() as isize;
        (-k..=k).any(|dj| {
            (-k..=k).any(
                |di| match (ci.checked_add_signed(di), cj.checked_add_signed(dj)) {
                    (Some(i), Some(j)) => {
                        i < self.map.width
                            && j < self.map.height
                            && self.connected[j * self.map.width + i]
                    }
                    _ => false,
                },
            )
        })
    }
}

/// Whether the base can get to a hotspot object at all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Access {
    /// Connected free floor lies within reach of the object.
    Reachable,
    /// The object lies (partly) outside the map.
    OffMap,
    /// No floor connected to the start lies within reach: the object is
    /// walled in or inside an obstacle of the map.
    Enclosed,
}

impl Room {
    /// The access of every hotspot object, by id: the object's footprint
    /// must be on the map, and a connected traversable cell must lie within
    /// the arm's horizontal reach from the chassis centre of it.
    pub fn hotspot_access(&self, scene: &Scene, arm: &uvbot_arm::Arm) -> Vec<(String, Access)> {
        let reach = arm.horizontal_reach_m();
        let r = self.map.resolution_m;
        scene
            .objects
            .iter()
            .filter(|o| o.hotspot)
            .map(|o| {
                let (lo, hi) = o.bounds();
                let on_map = self.map.cell_of(lo.x, lo.y).is_some()
                    && self.map.cell_of(hi.x, hi.y).is_some();
                let access = if !on_map {
                    Access::OffMap
                } else {
                    let (i0, j0) = self
                        .map
                        .cell_of(
                            (lo.x - reach).max(self.map.origin_m[0]),
                            (lo.y - reach).max(self.map.origin_m[1]),
                        )
                        .unwrap_or((0, 0));
                    let (i1, j1) = self
                        .map
                        .cell_of(hi.x + reach, hi.y + reach)
                        .unwrap_or((self.map.width - 1, self.map.height - 1));
                    let near = (j0..=j1).any(|j| {
                        (i0..=i1).any(|i| {
                            let [x, y] = self.map.center(i, j);
                            let dx = (lo.x - x).max(x - hi.x).max(0.0);
                            let dy = (lo.y - y).max(y - hi.y).max(0.0);
                            self.connected[j * self.map.width + i] && dx.hypot(dy) <= reach + r
                        })
                    });
                    if near {
                        Access::Reachable
                    } else {
                        Access::Enclosed
                    }
                };
                (o.id.clone(), access)
            })
            .collect()
    }
}

/// Traversable cells connected to the start's (8-connected flood fill).
fn connected_cells(grid: &NavGrid, start: &Pose2) -> Vec<bool> {
    let (w, h) = (grid.map.width, grid.map.height);
    let mut seen = vec![false; w * h];
    let Some(s) = grid.map.cell_of(start.x_m, start.y_m) else {
        return seen;
    };
    if !grid.traversable(s.0, s.1) {
        return seen;
    }
    let mut stack = vec![s];
    seen[s.1 * w + s.0] = true;
    while let Some((i, j)) = stack.pop() {
        for dj in -1isize..=1 {
            for di in -1isize..=1 {
                let (Some(ni), Some(nj)) = (i.checked_add_signed(di), j.checked_add_signed(dj))
                else {
                    continue;
                };
                if ni < w && nj < h && !seen[nj * w + ni] && grid.traversable(ni, nj) {
                    seen[nj * w + ni] = true;
                    stack.push((ni, nj));
                }
            }
        }
    }
    seen
}

fn inaccessible(scene: &Scene, room: &Room, arm: &uvbot_arm::Arm) -> Vec<(String, Access)> {
    room.hotspot_access(scene, arm)
        .into_iter()
        .filter(|(_, a)| *a != Access::Reachable)
        .collect()
}

fn pose2(p: &BasePose) -> Pose2 {
    Pose2::new(p.x_m, p.y_m, p.yaw_rad)
}

/// The tower's tubes in the chassis frame.
pub fn tower_tubes(t: &TowerSettings) -> Vec<Tube> {
    (0..t.tubes)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / t.tubes.max(1) as f64;
            t.lamp.tube(
                Point3::new(
                    t.ring_radius_m * a.cos(),
                    t.ring_radius_m * a.sin(),
                    t.tube_centre_height_m,
                ),
                Vector3::z_axis(),
            )
        })
        .collect()
}

/// How many times a leg is driven before its stop counts as missed: the
/// first attempt, then retries from wherever the robot came to rest (as a
/// navigation stack's recovery would).
pub const LEG_ATTEMPTS: usize = 3;

/// The tour as driven.
struct Driven {
    /// Visiting order (indices into the stops).
    order: Vec<usize>,
    /// Whether the order is provably optimal.
    exact: bool,
    /// The legs, each with its retries folded in.
    legs: Vec<LegSummary>,
    /// Driving time, s.
    drive_s: f64,
    /// Per stop (indices into the stops): the robot never got there within
    /// tolerance, so it does not disinfect there.
    missed: Vec<bool>,
}

/// Orders the stops and drives the loop start → stops → start on the true
/// robot state: each leg starts where the last one ended; a leg that ends
/// off its goal is driven again from there, up to [`LEG_ATTEMPTS`] times.
fn drive_tour(room: &Room, stops: &[Pose2], settings: &MissionSettings) -> Driven {
    let grid = room.grid();
    let mut nodes = vec![room.start];
    nodes.extend_from_slice(stops);
    let n = nodes.len();
    // each node hands over to the grid at its nearest traversable cell; one
    // Dijkstra per node fills its row of the cost matrix
    let reach = room.footprint.circumscribed_radius_m();
    let entry: Vec<Option<[f64; 2]>> = nodes
        .iter()
        .map(|p| grid.nearest_traversable([p.x_m, p.y_m], reach))
        .collect();
    let mut cost = vec![vec![0.0; n]; n];
    for a in 0..n {
        let field = entry[a].and_then(|e| cost_field(&grid, e).ok());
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
    let t = tour::solve(&cost, &settings.tour);
    let mut legs = Vec::new();
    let mut total = 0.0;
    let mut order = t.order.clone();
    order.push(0);
    let mut missed = vec![false; stops.len()];
    let mut at = nodes[order[0]];
    // how to leave the stop the robot is parked at: back out along the way
    // it came (collision-free, the same time) to the nearest pose where it
    // can turn on the spot
    let mut undock: Option<(Vec<Pose2>, f64)> = None;
    let dt = 1.0 / settings.dwa.control_rate_hz;
    for w in order.windows(2) {
        let goal = nodes[w[1]];
        let mut time_s = 0.0;
        let mut trajectory = Vec::new();
        if let Some((back, t)) = undock.take() {
            time_s += t;
            trajectory.extend(
                back.iter()
                    .step_by(settings.trajectory_every.max(1))
                    .map(|p| [p.x_m, p.y_m, p.yaw_rad]),
            );
            at = back[back.len() - 1];
        }
        let undock_s = time_s;
        let leg_traj_from = trajectory.len();
        let leg_start = at;
        let mut attempts = 0;
        let leg = loop {
            attempts += 1;
            let leg = drive(&grid, &room.footprint, at, goal, &settings.dwa);
            time_s += leg.time_s;
            trajectory.extend(
                leg.trajectory
                    .iter()
                    .step_by(settings.trajectory_every.max(1))
                    .map(|p| [p.x_m, p.y_m, p.yaw_rad]),
            );
            if let Some(end) = leg.trajectory.last() {
                at = *end;
            }
            if leg.status == LegStatus::Reached {
                let collides = |p: &Pose2| {
                    room.footprint
                        .collides(&room.map, &room.field, p.x_m, p.y_m, p.yaw_rad)
                };
                let i = uvbot_nav::dwa::backout_index(&leg.trajectory, &collides);
                let back: Vec<Pose2> = leg.trajectory[i..].iter().rev().copied().collect();
                let t = (back.len() - 1) as f64 * dt;
                undock = Some((back, t));
            }
            let retry = matches!(leg.status, LegStatus::Stuck);
            if leg.status == LegStatus::Reached || !retry || attempts >= LEG_ATTEMPTS {
                break leg;
            }
        };
        let mut retraced = false;
        if leg.status != LegStatus::Reached {
            if w[1] > 0 {
                missed[w[1] - 1] = true;
            }
            // recovery: drive back along the poses just driven (collision-free
            // by construction, the controls reversed, the same time) to where
            // the leg began, and go on from there
            if leg_start.distance(&at) > 1e-9 || (leg_start.yaw_rad - at.yaw_rad).abs() > 1e-9 {
                time_s += time_s - undock_s;
                let back: Vec<[f64; 3]> =
                    trajectory[leg_traj_from..].iter().rev().copied().collect();
                trajectory.extend(back);
                at = leg_start;
                retraced = true;
            }
        }
        total += time_s;
        legs.push(LegSummary {
            from: w[0],
            to: w[1],
            goal: [goal.x_m, goal.y_m, goal.yaw_rad],
            status: leg.status,
            attempts,
            retraced,
            time_s,
            path_length_m: leg.path_length_m,
            final_error_m: leg.final_error_m,
            final_error_rad: leg.final_error_rad,
            trajectory,
            end: [at.x_m, at.y_m, at.yaw_rad],
        });
    }
    Driven {
        order: t.order[1..].iter().map(|&k| k - 1).collect(),
        exact: t.exact,
        legs,
        drive_s: total,
        missed,
    }
}

fn coverage(
    scene: &Scene,
    points: &uvbot_surface::SurfacePoints,
    point_dose: &[f64],
    cards: &[f64],
) -> Coverage {
    let eval = scene.standards.hcr_threshold_j_per_m2;
    let other = scene.standards.ocr_threshold_j_per_m2;
    let hot: Vec<bool> = scene
        .cards
        .iter()
        .map(|c| scene.objects[c.object].hotspot)
        .collect();
    let (mut ha, mut hok, mut a, mut aok) = (0.0, 0.0, 0.0, 0.0);
    for (p, &d) in points.points.iter().zip(point_dose) {
        if p.target_j_per_m2 <= 0.0 {
            continue;
        }
        a += p.area_m2;
        if d >= other {
            aok += p.area_m2;
        }
        if p.hotspot {
            ha += p.area_m2;
            if d >= eval {
                hok += p.area_m2;
            }
        }
    }
    Coverage {
        hotspot_cards_ok: cards
            .iter()
            .zip(&hot)
            .filter(|(d, h)| **h && **d >= eval)
            .count(),
        hotspot_cards: hot.iter().filter(|h| **h).count(),
        cards_ok: cards.iter().filter(|d| **d >= other).count(),
        cards: cards.len(),
        hotspot_area_share: if ha > 0.0 { hok / ha } else { 1.0 },
        area_share: if a > 0.0 { aok / a } else { 1.0 },
    }
}

/// Runs one robot's mission.
pub fn run(
    scene: &Scene,
    room: &Room,
    robot: RobotKind,
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> Result<Mission, MissionError> {
    match robot {
        RobotKind::Towerbot => run_tower(scene, room, settings, progress),
        RobotKind::ArmbotH | RobotKind::ArmbotF => {
            let plan_settings = PlanSettings {
                arm_objects: if robot == RobotKind::ArmbotH {
                    ArmObjects::Hotspots
                } else {
                    ArmObjects::All
                },
                dosing: if robot == RobotKind::ArmbotH {
                    Dosing::Tiered
                } else {
                    Dosing::Uniform
                },
                ..settings.plan.clone()
            };
            let plan = plan_where(scene, &plan_settings, &|p| room.admissible(p), progress)?;
            let kinematics = uvbot_arm::Arm::for_robot(&scene.robot)?;
            let stops: Vec<Pose2> = plan.arm.stops.iter().map(|s| pose2(&s.pose)).collect();
            let driven = drive_tour(room, &stops, settings);
            let (order, exact, drive_s) = (driven.order.clone(), driven.exact, driven.drive_s);
            // a stop the robot never reached disinfects nothing: its columns
            // are off in what is evaluated
            let mut dwell = plan.solution.dwell_s.clone();
            for (c, col) in plan.columns.iter().enumerate() {
                let stop = match *col {
                    crate::Column::Stop(k) => k,
                    crate::Column::Segment(j) => plan.arm.segments[j].stop,
                };
                if driven.missed[stop] {
                    dwell[c] = 0.0;
                }
            }
            let any_missed = driven.missed.iter().any(|m| *m);
            let (point_dose, card_dose) = if any_missed {
                (
                    plan.matrix.mul(&dwell),
                    crate::card_doses(scene, &plan.emitters, &dwell, &plan_settings.dose)?,
                )
            } else {
                (
                    plan.point_dose_j_per_m2.clone(),
                    plan.card_dose_j_per_m2.clone(),
                )
            };
            // lamps-on time per stop: the stop column where there is one
            // (the arm sweeps inside it), else the arm's dwell there
            let mut at_stop = vec![0.0; stops.len()];
            let has_stops = plan
                .columns
                .iter()
                .any(|c| matches!(c, crate::Column::Stop(_)));
            for (c, col) in plan.columns.iter().enumerate() {
                match *col {
                    crate::Column::Stop(k) => at_stop[k] = dwell[c],
                    crate::Column::Segment(j) if !has_stops => {
                        at_stop[plan.arm.segments[j].stop] += dwell[c]
                    }
                    crate::Column::Segment(_) => {}
                }
            }
            // arm transit: between consecutive segments at the same stop, in
            // joint space with every joint at most at its speed limit (and
            // the head no faster than its cap)
            let v = scene.robot.max_head_speed_m_per_s;
            let mut transit = 0.0;
            for w in plan.arm.segments.windows(2) {
                if w[0].stop == w[1].stop && !driven.missed[w[0].stop] {
                    let gap = (w[1].start.translation.vector - w[0].end.translation.vector).norm();
                    transit += (gap / v).max(kinematics.path_transit_s(
                        &w[0].joints.q_end(),
                        &w[1].joints.approach,
                        &w[1].joints.q_start(),
                    ));
                }
            }
            let mut per_object = vec![0.0; scene.objects.len()];
            for (c, col) in plan.columns.iter().enumerate() {
                if let crate::Column::Segment(k) = col {
                    per_object[plan.arm.segments[*k].object] += dwell[c];
                }
            }
            let uv: f64 = at_stop.iter().sum();
            let cov = coverage(scene, &plan.points, &point_dose, &card_dose);
            Ok(Mission {
                robot,
                start: room.start,
                stops: order.iter().map(|&k| stops[k]).collect(),
                stop_uv_s: order.iter().map(|&k| at_stop[k]).collect(),
                tour_exact: exact,
                missed_stops: order.iter().filter(|&&k| driven.missed[k]).count(),
                legs: driven.legs,
                uv_time_s: uv,
                drive_time_s: drive_s,
                arm_transit_s: transit,
                execution_time_s: uv + drive_s + transit,
                object_time_s: scene
                    .objects
                    .iter()
                    .zip(&per_object)
                    .filter(|(_, t)| **t > 0.0)
                    .map(|(o, t)| (o.id.clone(), *t))
                    .collect(),
                card_dose_j_per_m2: card_dose.clone(),
                coverage: cov,
                status: format!("{:?}", plan.solution.status),
                unreachable_points: plan.solution.unreachable_rows.len(),
                unswept: plan
                    .arm
                    .unswept
                    .iter()
                    .map(|u| {
                        (
                            scene.objects[u.object].id.clone(),
                            u.reason.describe().to_string(),
                            u.segments,
                        )
                    })
                    .collect(),
                unreachable_by_object: {
                    let mut n = vec![0usize; scene.objects.len()];
                    for &r in &plan.solution.unreachable_rows {
                        n[plan.points.points[r].object as usize] += 1;
                    }
                    scene
                        .objects
                        .iter()
                        .zip(n)
                        .filter(|(_, k)| *k > 0)
                        .map(|(o, k)| (o.id.clone(), k))
                        .collect()
                },
                inaccessible_hotspots: inaccessible(scene, room, &kinematics),
                points: plan.points.points.len(),
                card_notes: card_notes(
                    scene,
                    &card_dose,
                    Some(&plan),
                    driven.missed.iter().filter(|m| **m).count(),
                ),
            })
        }
    }
}

/// The tower's stops: spread over the free floor by farthest-point sampling
/// from the start, among poses where the chassis can turn.
fn tower_stops(scene: &Scene, room: &Room, t: &TowerSettings) -> Vec<Pose2> {
    let g = room.grid();
    let mut cand: Vec<[f64; 2]> = Vec::new();
    let mut free = 0usize;
    for j in 0..room.map.height {
        for i in 0..room.map.width {
            let [x, y] = room.map.center(i, j);
            if !room.map.is_free(i, j) || !scene.floor_contains(x, y) {
                continue;
            }
            free += 1;
            if g.traversable(i, j)
                && room.field.at(i, j)
                    >= room.footprint.circumscribed_radius_m() + 2.0 * room.map.resolution_m
            {
                cand.push(room.map.center(i, j));
            }
        }
    }
    let area = free as f64 * room.map.resolution_m.powi(2);
    let k = ((area / t.floor_per_stop_m2).round() as usize).clamp(1, MAX_TOWER_STOPS);
    let reachable: Vec<[f64; 2]> = cand
        .into_iter()
        .step_by(3)
        .filter(|c| {
            room.map
                .cell_of(c[0], c[1])
                .is_some_and(|(i, j)| room.connected[j * room.map.width + i])
        })
        .collect();
    let mut chosen: Vec<[f64; 2]> = Vec::new();
    let mut d: Vec<f64> = reachable
        .iter()
        .map(|c| (c[0] - room.start.x_m).hypot(c[1] - room.start.y_m))
        .collect();
    for _ in 0..k {
        let Some((best, _)) = d.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) else {
            break;
        };
        let c = reachable[best];
        chosen.push(c);
        for (q, dq) in reachable.iter().zip(d.iter_mut()) {
            *dq = dq.min((q[0] - c[0]).hypot(q[1] - c[1]));
        }
    }
    chosen
        .into_iter()
        .map(|c| Pose2::new(c[0], c[1], room.start.yaw_rad))
        .collect()
}

/// Most stops of the Towerbot's loop (its fixed path; the paper's has 3–4).
pub const MAX_TOWER_STOPS: usize = 64;

fn run_tower(
    scene: &Scene,
    room: &Room,
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> Result<Mission, MissionError> {
    let t = &settings.tower;
    let stops = tower_stops(scene, room, t);
    let driven = drive_tour(room, &stops, settings);
    let (order, exact, drive_s) = (driven.order.clone(), driven.exact, driven.drive_s);
    let visited: Vec<Pose2> = order.iter().map(|&k| stops[k]).collect();
    let tubes = tower_tubes(t);
    let emitters: Vec<Emitter> = visited
        .iter()
        .map(|p| {
            Emitter::standing(
                tubes.clone(),
                BasePose {
                    x_m: p.x_m,
                    y_m: p.y_m,
                    yaw_rad: p.yaw_rad,
                }
                .world_from_chassis(),
            )
        })
        .collect();
    // a stop never reached is not lit
    let dwell: Vec<f64> = order
        .iter()
        .map(|&k| if driven.missed[k] { 0.0 } else { t.stop_time_s })
        .collect();
    progress.stage("sampling surfaces", 1);
    let points = uvbot_surface::sample_scene(scene);
    progress.finish();
    progress.stage("tower doses", points.points.len() as u64);
    let dose = DoseMatrixSettings {
        relative_drop: 0.0,
        ..settings.plan.dose.clone()
    };
    let (m, _) = DoseMatrix::assemble(
        &points.positions(),
        &points.normals(),
        &emitters,
        scene,
        &dose,
        &|n| progress.inc(n),
    )?;
    progress.finish();
    let point_dose = m.mul(&dwell);
    let cards = crate::card_doses(scene, &emitters, &dwell, &settings.plan.dose)?;
    let cov = coverage(scene, &points, &point_dose, &cards);
    let uv = dwell.iter().sum::<f64>();
    Ok(Mission {
        robot: RobotKind::Towerbot,
        start: room.start,
        stop_uv_s: dwell.clone(),
        stops: visited,
        tour_exact: exact,
        missed_stops: driven.missed.iter().filter(|m| **m).count(),
        legs: driven.legs,
        uv_time_s: uv,
        drive_time_s: drive_s,
        arm_transit_s: 0.0,
        execution_time_s: uv + drive_s,
        object_time_s: Vec::new(),
        card_dose_j_per_m2: cards.clone(),
        coverage: cov,
        status: "fixed".into(),
        unreachable_points: 0,
        unreachable_by_object: Vec::new(),
        unswept: Vec::new(),
        inaccessible_hotspots: inaccessible(scene, room, &uvbot_arm::Arm::for_robot(&scene.robot)?),
        points: points.points.len(),
        card_notes: card_notes(scene, &cards, None, 0),
    })
}
