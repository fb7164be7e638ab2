//! People in a scene: each walks a path of timed waypoints (straight at
//! constant speed between them), in the room from the first waypoint's time
//! to the last's (enters and leaves there, e.g. at the door).
//!
//! ```toml
//! [[people]]
//! id = "nurse"
//! eye_height_m = 1.6          # default
//! path = [
//!   { t_s = 600, position_m = [0.6, 0.4] },   # walks in by the door
//!   { t_s = 606, position_m = [2.0, 2.0] },
//!   { t_s = 660, position_m = [2.0, 2.0] },   # stands a minute
//!   { t_s = 666, position_m = [0.6, 0.4] },   # and leaves
//! ]
//! ```
//!
//! Checked: 2–10 000 waypoints, times from 0 to 10⁷ s strictly increasing,
//! every waypoint on the floor, no walk through a wall, at most
//! [`MAX_WALK_SPEED_M_PER_S`], eyes 1–2.2 m above the floor.

use serde::{Deserialize, Serialize};

use crate::checks::segments_cross;
use crate::locate::FieldPath;
use crate::parse::Checker;
use crate::scene::point_in_polygon;
use crate::SceneError;

/// Fastest walk between two waypoints, m/s (a brisk walk is 1.5–2).
pub const MAX_WALK_SPEED_M_PER_S: f64 = 2.5;
/// Most waypoints of one person.
pub const MAX_WAYPOINTS: usize = 10_000;

/// One person as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonFile {
    /// Unique id.
    pub id: String,
    /// Eye height above the floor, m.
    #[serde(default = "eye_height")]
    pub eye_height_m: f64,
    /// Timed waypoints.
    pub path: Vec<WaypointFile>,
}

fn eye_height() -> f64 {
    1.6
}

/// A waypoint as written.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointFile {
    /// Mission time, s.
    pub t_s: f64,
    /// Where, `[x, y]`, m.
    #[serde(deserialize_with = "crate::format::exact::array")]
    pub position_m: [f64; 2],
}

/// A person in the room.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Person {
    /// Id.
    pub id: String,
    /// Eye height, m.
    pub eye_height_m: f64,
    /// `(t_s, [x, y])`, times strictly increasing.
    pub path: Vec<(f64, [f64; 2])>,
}

impl Person {
    /// When the person enters and leaves, s.
    pub fn span_s(&self) -> (f64, f64) {
        (self.path[0].0, self.path[self.path.len() - 1].0)
    }

    /// Where the person is at `t_s` and which way they walk (rad), if in the room.
    pub fn at(&self, t_s: f64) -> Option<([f64; 2], f64)> {
        let (t0, t1) = self.span_s();
        if !(t0..=t1).contains(&t_s) {
            return None;
        }
        let k = self
            .path
            .partition_point(|w| w.0 <= t_s)
            .clamp(1, self.path.len() - 1);
        let ((ta, a), (tb, b)) = (self.path[k - 1], self.path[k]);
        let f = ((t_s - ta) / (tb - ta)).clamp(0.0, 1.0);
        // the walk's direction; standing, that of the walk before (or after)
        let dir = |m: usize| {
            let (p, q) = (self.path[m].1, self.path[m + 1].1);
            (p != q).then(|| (q[1] - p[1]).atan2(q[0] - p[0]))
        };
        let heading = (0..k)
            .rev()
            .find_map(dir)
            .or_else(|| (k..self.path.len() - 1).find_map(dir))
            .unwrap_or(0.0);
        Some((
            [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])],
            heading,
        ))
    }
}

pub(crate) fn people(
    c: &Checker,
    raw: &[PersonFile],
    floor: &[[f64; 2]],
) -> Result<Vec<Person>, SceneError> {
    let root = FieldPath::default;
    let mut out: Vec<Person> = Vec::with_capacity(raw.len());
    for (i, p) in raw.iter().enumerate() {
        let path = root().key("people").index(i);
        if p.id.trim().is_empty() {
            return Err(c.invalid(path.key("id"), "a non-empty id", "\"\""));
        }
        if out.iter().any(|q| q.id == p.id) {
            return Err(c.invalid(path.key("id"), "an id no other person has", &p.id));
        }
        let eye = c.finite(path.clone().key("eye_height_m"), p.eye_height_m)?;
        if !(1.0..=2.2).contains(&eye) {
            return Err(c.invalid(path.key("eye_height_m"), "a height from 1 to 2.2 m", eye));
        }
        let n = p.path.len();
        if !(2..=MAX_WAYPOINTS).contains(&n) {
            return Err(c.invalid(
                path.key("path"),
                "from 2 to 10000 waypoints (enter, …, leave)",
                format!("{n} waypoints"),
            ));
        }
        let walk = waypoints(c, &path, &p.path, floor)?;
        out.push(Person {
            id: p.id.clone(),
            eye_height_m: eye,
            path: walk,
        });
    }
    Ok(out)
}

/// A person's waypoints (`path`: their field), each at a time from 0 to
/// 10⁷ s after the last, on the floor, reached without crossing a wall
/// at no more than a walking speed.
fn waypoints(
    c: &Checker,
    path: &FieldPath,
    raw: &[WaypointFile],
    floor: &[[f64; 2]],
) -> Result<Vec<(f64, [f64; 2])>, SceneError> {
    let mut walk: Vec<(f64, [f64; 2])> = Vec::with_capacity(raw.len());
    for (k, w) in raw.iter().enumerate() {
        let wp = path.clone().key("path").index(k);
        let t = c.finite(wp.clone().key("t_s"), w.t_s)?;
        if !(0.0..=1e7).contains(&t) {
            return Err(c.invalid(wp.key("t_s"), "a mission time from 0 to 1e7 s", t));
        }
        let x = c.finite(wp.clone().key("position_m").index(0), w.position_m[0])?;
        let y = c.finite(wp.clone().key("position_m").index(1), w.position_m[1])?;
        if !point_in_polygon(floor, x, y) {
            return Err(c.invalid(
                wp.key("position_m"),
                "a point on the floor, inside the walls",
                format!("[{x}, {y}]"),
            ));
        }
        if let Some(&(t0, q)) = walk.last() {
            if t <= t0 {
                return Err(c.invalid(
                    wp.key("t_s"),
                    &format!("a time after the previous waypoint's {t0} s"),
                    t,
                ));
            }
            if let Some(e) = (0..floor.len())
                .find(|&e| segments_cross(q, [x, y], floor[e], floor[(e + 1) % floor.len()]))
            {
                let (a, b) = (floor[e], floor[(e + 1) % floor.len()]);
                return Err(c.invalid(
                    wp.key("position_m"),
                    "a walk from the previous waypoint that stays inside the room",
                    format!(
                        "[{x}, {y}], through the wall from [{}, {}] to [{}, {}]",
                        a[0], a[1], b[0], b[1]
                    ),
                ));
            }
            let v = (x - q[0]).hypot(y - q[1]) / (t - t0);
            if v > MAX_WALK_SPEED_M_PER_S {
                return Err(c.invalid(
                    wp.key("t_s"),
                    &format!(
                        "a walk of at most {MAX_WALK_SPEED_M_PER_S} m/s from the previous waypoint"
                    ),
                    format!("{t} ({v:.1} m/s)"),
                ));
            }
        }
        walk.push((t, [x, y]));
    }
    Ok(walk)
}
