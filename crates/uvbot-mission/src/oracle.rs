//! The head-pose oracle: whether *any* head pose the arm can hold sees a
//! surface point, with the chassis anywhere on the floor it can drive to
//! from the dock. A brute force, independent of the planner's sweeps,
//! stops and dose LP: it explains a card or a surface the plan leaves
//! short ("no collision-free head pose within the arm's reach sees it"),
//! or shows a pose that does (a planner's miss).
//!
//! What it samples, by hand (no crate does this search):
//! - **the floor**: every chassis pose on a 5 cm grid at 16 headings whose
//!   box meets neither the true objects nor the walls ([`uvbot_sim::Body`],
//!   the same test contacts are counted with), kept when connected to the
//!   dock through such poses (a step of one cell or one heading at a time);
//! - **the head**: positions `p + d·u` in front of the point, `d` from
//!   [`DISTANCES_M`], `u` at [`TILTS_DEG`] off the normal and 12 azimuths,
//!   facing the point;
//! - a head position counts when the segment to the point is clear, the
//!   head's body fits there, and from some connected chassis pose the
//!   closed-form IK holds the head there facing the point, within the
//!   joint limits, away from singularities (the manipulability floor that
//!   defines the arm's reach, `ReachSettings::min_manipulability`), links
//!   and head clear of the room and the chassis (`uvbot_arm::Arm::is_clear`,
//!   the robot's own collision model).
//!
//! It is deliberately generous (every IK branch, the reach map only as a
//! coarse filter, grazing incidence up to 75°, the chassis as close to
//! things as the margin given), so that "unseen" is a sound explanation;
//! "seen" is a witness to check.

use rayon::prelude::*;
use uvbot_arm::Arm;
use uvbot_core::{LineOfSight, Point3, Pose2, UnitVector3, Vector3};
use uvbot_scene::Scene;
use uvbot_sim::Body;
use uvbot_surface::SurfacePoint;

use crate::{MissionError, Room};

/// Chassis grid step, m.
pub const BASE_STEP_M: f64 = 0.05;
/// Chassis headings per turn.
pub const HEADINGS: usize = 16;
/// Head distances from the point, m (the planner holds 0.15–0.45), in the
/// order tried: the likeliest first.
pub const DISTANCES_M: [f64; 7] = [0.30, 0.20, 0.40, 0.15, 0.50, 0.10, 0.60];
/// Tilts of the head's direction off the point's normal, degrees: up to
/// 75°, where a face takes a quarter of the irradiance it takes head-on.
pub const TILTS_DEG: [f64; 6] = [0.0, 15.0, 30.0, 45.0, 60.0, 75.0];
/// Azimuths per tilt (but the tilt of 0).
pub const AZIMUTHS: usize = 12;

/// A head pose that sees the point, and where the chassis stands for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Witness {
    /// The chassis.
    pub base: Pose2,
    /// The head's position, m.
    pub head_m: Point3,
    /// The arm's joints.
    pub q: [f64; 6],
    /// Head to point, m.
    pub distance_m: f64,
    /// Angle of the head's direction off the point's normal, rad.
    pub tilt_rad: f64,
}

/// The chassis poses the oracle may use, bucketed by grid cell.
pub struct HeadPoseOracle<'a> {
    scene: &'a Scene,
    arm: Arm,
    origin: [f64; 2],
    nx: usize,
    ny: usize,
    /// Per cell, the headings (bit `h`) connected to the dock.
    connected: Vec<u16>,
    /// How far from the chassis centre the head can be, horizontally, m.
    reach_m: f64,
}

impl<'a> HeadPoseOracle<'a> {
    /// Lays out the floor's chassis poses at least `margin_m` from every
    /// object and wall, and their connection to the dock (`room.start`,
    /// else the nearest such pose within 10 cm and one heading step).
    pub fn new(scene: &'a Scene, room: &Room, margin_m: f64) -> Result<Self, MissionError> {
        let arm = Arm::for_robot(&scene.robot)?;
        let (lo, hi) = floor_bounds(scene);
        let nx = ((hi[0] - lo[0]) / BASE_STEP_M).ceil() as usize + 1;
        let ny = ((hi[1] - lo[1]) / BASE_STEP_M).ceil() as usize + 1;
        // the chassis box grown by the margin on every side
        let mut grown = scene.clone();
        grown.robot.chassis_size_m.x += 2.0 * margin_m;
        grown.robot.chassis_size_m.y += 2.0 * margin_m;
        let body = Body::new(&grown);
        let free: Vec<u16> = (0..nx * ny)
            .into_par_iter()
            .map(|c| {
                let mut bits = 0u16;
                for h in 0..HEADINGS {
                    if body.touches(pose_of(lo, c % nx, c / nx, h)).is_none() {
                        bits |= 1 << h;
                    }
                }
                bits
            })
            .collect();
        let connected = flood(&free, nx, ny, start_state(lo, nx, ny, &free, &room.start));
        Ok(HeadPoseOracle {
            scene,
            reach_m: arm.horizontal_reach_m(),
            arm,
            origin: lo,
            nx,
            ny,
            connected,
        })
    }

    /// Every `stride`-th hotspot point of `points` (their indices, in
    /// order) and whether some head pose sees it.
    pub fn seen_hotspots(&self, points: &[SurfacePoint], stride: usize) -> Vec<(usize, bool)> {
        let hot: Vec<usize> = (0..points.len())
            .filter(|&k| points[k].hotspot)
            .step_by(stride.max(1))
            .collect();
        hot.par_iter()
            .map(|&k| {
                (
                    k,
                    self.sees(&points[k].position_m, &points[k].normal)
                        .is_some(),
                )
            })
            .collect()
    }

    /// A head pose seeing `p` (normal `n`), or `None`: none does. Tried
    /// first where the reach map says the arm is well-conditioned (where a
    /// witness is quickly found), then wherever it is reached at all.
    pub fn sees(&self, p: &Point3, n: &UnitVector3) -> Option<Witness> {
        let heads = self.free_heads(p, n);
        let thr = self.arm.map.settings.min_manipulability;
        [thr, f64::MIN_POSITIVE].into_iter().find_map(|floor| {
            heads.iter().find_map(|&(head, u, d, tilt)| {
                let (base, q) = self.held_from(&head, &-u, floor)?;
                Some(Witness {
                    base,
                    head_m: head,
                    q,
                    distance_m: d,
                    tilt_rad: tilt,
                })
            })
        })
    }

    /// The head positions in front of `p` where the head's body fits and
    /// sees `p`: (position, direction from `p`, distance, tilt).
    fn free_heads(&self, p: &Point3, n: &UnitVector3) -> Vec<(Point3, Vector3, f64, f64)> {
        let head_radius_m = self.arm.chain.link_radius_m[6];
        let from = p + n.into_inner() * 1e-4;
        let mut out = Vec::new();
        for &tilt in &TILTS_DEG {
            for u in directions(n, tilt.to_radians()) {
                for &d in &DISTANCES_M {
                    let head = p + u * d;
                    if self.scene.is_clear_of_everything(&head, head_radius_m)
                        && self.scene.is_clear(&from, &head)
                    {
                        out.push((head, u, d, tilt.to_radians()));
                    }
                }
            }
        }
        out
    }

    /// A connected chassis pose and joints holding the head at `head`
    /// facing `facing`, clear of everything, where the reach map's
    /// manipulability is at least `floor`.
    fn held_from(&self, head: &Point3, facing: &Vector3, floor: f64) -> Option<(Pose2, [f64; 6])> {
        // the reach map's extent, widened by a cell: no pose beyond it
        let (r_arm, z_lo, z_hi) = self.arm.map.reached_extent();
        let c = self.arm.map.settings.cell_m;
        let mount = self.arm.chain.chassis_from_base.translation.vector;
        let z = head.z - mount.z;
        if z < z_lo - c || z > z_hi + c {
            return None;
        }
        let world_from_head = uvbot_arm::sweep::head_pose(*head, &-facing, &any_normal(facing));
        let r = self.reach_m + BASE_STEP_M;
        let cell = |v: f64, o: f64, n: usize| {
            ((v - o) / BASE_STEP_M).round().clamp(0.0, (n - 1) as f64) as usize
        };
        let (i0, i1) = (
            cell(head.x - r, self.origin[0], self.nx),
            cell(head.x + r, self.origin[0], self.nx),
        );
        let (j0, j1) = (
            cell(head.y - r, self.origin[1], self.ny),
            cell(head.y + r, self.origin[1], self.ny),
        );
        for j in j0..=j1 {
            for i in i0..=i1 {
                let bits = self.connected[j * self.nx + i];
                for h in (0..HEADINGS).filter(|h| bits & (1 << h) != 0) {
                    let base = pose_of(self.origin, i, j, h);
                    let (sn, cs) = base.yaw_rad.sin_cos();
                    let (mx, my) = (
                        base.x_m + cs * mount.x - sn * mount.y,
                        base.y_m + sn * mount.x + cs * mount.y,
                    );
                    if (head.x - mx).hypot(head.y - my) > r_arm + c {
                        continue;
                    }
                    if let Some(q) = self.hold(&base, &world_from_head, floor) {
                        return Some((base, q));
                    }
                }
            }
        }
        None
    }

    /// Joints holding the head pose from the chassis at `base`, if any.
    fn hold(
        &self,
        base: &Pose2,
        world_from_head: &uvbot_core::Isometry3,
        floor: f64,
    ) -> Option<[f64; 6]> {
        let world_from_base = self.arm.world_from_base(base);
        let base_from_world = world_from_base.inverse();
        let target = self.arm.facing(&base_from_world, world_from_head);
        // the map as a coarse filter only (at a floor of the least positive
        // value: a pose none of whose 16 surrounding nodes is reached at
        // all is out of the arm's reach)
        if target.position_m.xy().norm() > self.reach_m || self.arm.map.lookup(&target).0 < floor {
            return None;
        }
        let thr = self.arm.map.settings.min_manipulability;
        let solutions = self.arm.chain.ik_facing_all(&target).ok()?;
        solutions.into_iter().find(|q| {
            self.arm.chain.manipulability(q).is_ok_and(|m| m >= thr)
                && self.arm.is_clear(self.scene, &world_from_base, base, q)
        })
    }
}

/// The floor polygon's bounding box, m.
fn floor_bounds(scene: &Scene) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for v in &scene.floor_polygon_m {
        for k in 0..2 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (lo, hi)
}

fn pose_of(origin: [f64; 2], i: usize, j: usize, h: usize) -> Pose2 {
    Pose2::new(
        origin[0] + i as f64 * BASE_STEP_M,
        origin[1] + j as f64 * BASE_STEP_M,
        std::f64::consts::TAU * h as f64 / HEADINGS as f64,
    )
}

/// The free state nearest the dock (cell, heading), within 10 cm and a
/// heading step.
fn start_state(
    origin: [f64; 2],
    nx: usize,
    ny: usize,
    free: &[u16],
    start: &Pose2,
) -> Option<(usize, usize)> {
    let fi = (start.x_m - origin[0]) / BASE_STEP_M;
    let fj = (start.y_m - origin[1]) / BASE_STEP_M;
    let fh =
        start.yaw_rad.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * HEADINGS as f64;
    let mut best: Option<(f64, usize, usize)> = None;
    for dj in -2i64..=2 {
        for di in -2i64..=2 {
            let (i, j) = (fi.round() as i64 + di, fj.round() as i64 + dj);
            if i < 0 || j < 0 || i as usize >= nx || j as usize >= ny {
                continue;
            }
            let c = j as usize * nx + i as usize;
            for h in 0..HEADINGS {
                let dh = (h as f64 - fh).rem_euclid(HEADINGS as f64);
                let dh = dh.min(HEADINGS as f64 - dh);
                let cost = (i as f64 - fi).hypot(j as f64 - fj) + dh;
                if free[c] & (1 << h) != 0 && dh <= 1.0 && best.is_none_or(|b| cost < b.0) {
                    best = Some((cost, c, h));
                }
            }
        }
    }
    best.map(|(_, c, h)| (c, h))
}

/// The free states connected to `start` by steps of one cell (at one
/// heading) or one heading (in one cell).
fn flood(free: &[u16], nx: usize, ny: usize, start: Option<(usize, usize)>) -> Vec<u16> {
    let mut seen = vec![0u16; free.len()];
    let Some((c0, h0)) = start else { return seen };
    let mut stack = vec![(c0, h0)];
    seen[c0] |= 1 << h0;
    while let Some((c, h)) = stack.pop() {
        let (i, j) = (c % nx, c / nx);
        let mut next = vec![(c, (h + 1) % HEADINGS), (c, (h + HEADINGS - 1) % HEADINGS)];
        if i > 0 {
            next.push((c - 1, h));
        }
        if i + 1 < nx {
            next.push((c + 1, h));
        }
        if j > 0 {
            next.push((c - nx, h));
        }
        if j + 1 < ny {
            next.push((c + nx, h));
        }
        for (c, h) in next {
            if free[c] & (1 << h) != 0 && seen[c] & (1 << h) == 0 {
                seen[c] |= 1 << h;
                stack.push((c, h));
            }
        }
    }
    seen
}

/// Unit directions at `tilt` off `n`: `n` itself at 0, else [`AZIMUTHS`]
/// around it.
fn directions(n: &UnitVector3, tilt: f64) -> Vec<Vector3> {
    let n = n.into_inner();
    if tilt == 0.0 {
        return vec![n];
    }
    let a = any_normal(&n);
    let b = n.cross(&a);
    (0..AZIMUTHS)
        .map(|k| {
            let phi = std::f64::consts::TAU * k as f64 / AZIMUTHS as f64;
            n * tilt.cos() + (a * phi.cos() + b * phi.sin()) * tilt.sin()
        })
        .collect()
}

/// A unit vector normal to `v`.
fn any_normal(v: &Vector3) -> Vector3 {
    let t = if v.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    v.cross(&t).normalize()
}
