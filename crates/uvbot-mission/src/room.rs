//! The room as the base sees it: the map, its distance field, the start
//! pose, which stops the base can reach, and which hotspots it can get to.

use super::*;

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
    /// Room kept beyond the chassis for its localization error, m
    /// ([`Room::clearance_m`]).
    clearance_m: f64,
}

/// The two rooms of a run: the one the robot drives on (its belief: a
/// given scene's, or the map it localizes on with what it perceived) and the
/// true one its chassis moves in.
#[derive(Clone, Copy)]
pub struct Rooms<'a> {
    /// What the robot plans its legs and parks on.
    pub nav: &'a Room,
    /// Where the true chassis is (contacts are counted against it).
    pub world: &'a Room,
}

impl<'a> Rooms<'a> {
    /// A room the robot was given as it is: belief and truth the same.
    pub fn same(room: &'a Room) -> Self {
        Rooms {
            nav: room,
            world: room,
        }
    }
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
        Room::starting(scene, map, scene.start_pose)
    }

    /// As [`Room::with_map`], the missions starting at `start` whatever the
    /// scene says (a dock the robot knows; an error if the chassis does not
    /// fit there).
    pub fn with_map_at(scene: &Scene, map: GridMap, start: Pose2) -> Result<Room, MissionError> {
        Room::starting(scene, map, Some(start))
    }

    fn starting(scene: &Scene, map: GridMap, start: Option<Pose2>) -> Result<Room, MissionError> {
        check_covers(scene, &map)?;
        let field = DistanceField::new(&map);
        let footprint = Footprint {
            length_m: scene.robot.chassis_size_m.x,
            width_m: scene.robot.chassis_size_m.y,
        };
        let start = match start {
            Some(p) => {
                if footprint.collides(&map, &field, p.x_m, p.y_m, p.yaw_rad) {
                    return Err(MissionError::StartOccupied {
                        scene: scene.name.clone(),
                        length_m: footprint.length_m,
                        width_m: footprint.width_m,
                        x_m: p.x_m,
                        y_m: p.y_m,
                        yaw_deg: p.yaw_rad.to_degrees(),
                    });
                }
                p
            }
            None => dock(scene, &map, &field, &footprint)?,
        };
        let mut room = Room {
            map,
            field,
            footprint,
            start,
            connected: Vec::new(),
            clearance_m: DwaSettings::default().clearance_m,
        };
        room.connected = connected_cells(&room.grid(), &room.start);
        Ok(room)
    }

    /// The planner's view of the grid.
    pub fn grid(&self) -> NavGrid<'_> {
        NavGrid {
            map: &self.map,
            field: &self.field,
            robot_radius_m: self.footprint.inscribed_radius_m() + self.clearance_m,
            penalty_weight: 2.0,
            penalty_distance_m: 0.6,
        }
    }

    /// Room kept beyond the chassis for its localization error, m (default
    /// the controller's, [`DwaSettings::clearance_m`]: 5 cm, the error's p95
    /// on the suite's rooms is 3–5 cm). A passage narrower than the chassis'
    /// width and twice this is closed: the planning grid's cells lie this
    /// far beyond the chassis' inscribed radius from anything. A stop is
    /// admissible where the chassis turns on the spot keeping it, or is
    /// reached straight from such a spot; backing out and docking turn
    /// where they keep it, and where the chassis turns at all only when no
    /// such spot serves.
    pub fn clearance_m(&self) -> f64 {
        self.clearance_m
    }

    /// The room with another [`Room::clearance_m`] (set it with the
    /// controller's [`DwaSettings::clearance_m`]): the cells connected to the
    /// start found again.
    pub fn with_clearance(mut self, clearance_m: f64) -> Room {
        self.clearance_m = clearance_m.max(0.0);
        self.connected = connected_cells(&self.grid(), &self.start);
        self
    }

    /// Whether the base can stand at `pose` and drive there from the start:
    /// the real footprint is free, the pose can be turned on or reached
    /// straight along its heading from a spot that can
    /// ([`uvbot_nav::dwa::line_exit`]), keeping [`Room::clearance_m`], and
    /// a traversable cell connected to the start lies within reach of the
    /// controller.
    pub fn admissible(&self, pose: &Pose2) -> bool {
        let collides = |p: &Pose2| {
            self.footprint
                .collides(&self.map, &self.field, p.x_m, p.y_m, p.yaw_rad)
        };
        let turnable = |p: &Pose2| self.turnable(p);
        let p = *pose;
        !collides(&p)
            && uvbot_nav::dwa::line_exit(&p, &collides, &turnable)
                .is_some_and(|e| self.near_connected(e.x_m, e.y_m))
    }

    /// Whether the chassis can stand at `(x, y)` and turn on the spot through
    /// every heading keeping the clearance, at a spot connected to the start
    /// (a survey's place).
    pub fn spin_spot(&self, x_m: f64, y_m: f64) -> bool {
        self.turnable(&Pose2::new(x_m, y_m, 0.0)) && self.near_connected(x_m, y_m)
    }

    /// Whether the chassis can turn on the spot at `p`, keeping
    /// [`Room::clearance_m`].
    pub fn turnable(&self, p: &Pose2) -> bool {
        self.footprint
            .turnable_keeping(&self.map, &self.field, p.x_m, p.y_m, self.clearance_m)
    }

    /// Whether the chassis can turn on the spot at `p` at all (the exact test).
    pub fn turnable_at_all(&self, p: &Pose2) -> bool {
        self.footprint
            .turnable(&self.map, &self.field, p.x_m, p.y_m)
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

/// An error unless `map` covers every corner of the scene's floor.
fn check_covers(scene: &Scene, map: &GridMap) -> Result<(), MissionError> {
    let (x0, y0) = (map.origin_m[0], map.origin_m[1]);
    let (x1, y1) = (
        x0 + map.width as f64 * map.resolution_m,
        y0 + map.height as f64 * map.resolution_m,
    );
    match scene
        .floor_polygon_m
        .iter()
        .find(|c| !(c[0] >= x0 && c[0] <= x1 && c[1] >= y0 && c[1] <= y1))
    {
        Some(c) => Err(MissionError::MapDoesNotCover {
            scene: scene.name.clone(),
            corner: *c,
            extent: [x0, y0, x1, y1],
        }),
        None => Ok(()),
    }
}

/// Where missions start when the scene names no start: the cell nearest
/// the door (else the most open one) where the chassis can turn on the
/// spot, facing the floor's centroid.
fn dock(
    scene: &Scene,
    map: &GridMap,
    field: &DistanceField,
    footprint: &Footprint,
) -> Result<Pose2, MissionError> {
    let n = scene.floor_polygon_m.len() as f64;
    let centroid = scene
        .floor_polygon_m
        .iter()
        .fold([0.0, 0.0], |a, v| [a[0] + v[0] / n, a[1] + v[1] / n]);
    let door = scene.objects.iter().find(|o| o.class == "door").map(|o| {
        let (lo, hi) = o.bounds();
        [0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y)]
    });
    let mut best: Option<([f64; 2], f64)> = None;
    // turning there keeping the controller's clearance; else where it can turn at all
    let keep = DwaSettings::default().clearance_m;
    let clearances: &[f64] = if keep > 0.0 { &[keep, 0.0] } else { &[0.0] };
    for &clearance in clearances {
        if best.is_some() {
            break;
        }
        for j in 0..map.height {
            for i in 0..map.width {
                let c = map.center(i, j);
                if field.at(i, j) < footprint.circumscribed_radius_m() - 0.1
                    || !footprint.turnable_keeping(map, field, c[0], c[1], clearance)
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
    Ok(Pose2::new(c[0], c[1], yaw))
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

pub(super) fn inaccessible(
    scene: &Scene,
    room: &Room,
    arm: &uvbot_arm::Arm,
) -> Vec<(String, Access)> {
    room.hotspot_access(scene, arm)
        .into_iter()
        .filter(|(_, a)| *a != Access::Reachable)
        .collect()
}
