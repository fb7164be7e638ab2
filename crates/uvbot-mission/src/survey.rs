//! The perception survey as the robot drives it in the simulated room:
//! lattice places (moved to where the chassis can turn on the spot), a
//! tour through them on the robot's localization, a frame at each heading
//! of each place reached (where it was truly taken, where the robot
//! believed it was); and the room the robot believes after the survey.

use uvbot_sim::survey::{SurveySettings, View};

use super::*;

/// The survey as the robot drives it.
#[derive(Debug, Clone, Serialize)]
pub struct SurveyDriven {
    /// Places of the survey (after moving them to spin spots).
    pub places: usize,
    /// Lattice places with no spot to turn on within 0.3 m (dropped).
    pub places_without_spot: usize,
    /// Places the tour reached.
    pub places_reached: usize,
    /// Places never reached `[x, y]`, with how their leg ended.
    pub not_reached: Vec<([f64; 2], String)>,
    /// Frames taken.
    pub frames: usize,
    /// At the places reached, the estimate's error: position (mean, largest), m.
    pub arrival_error_m: [f64; 2],
    /// … heading (mean, largest), degrees.
    pub arrival_error_deg: [f64; 2],
    /// Driving between places, s.
    pub driving_s: f64,
    /// Turning on the spot through the headings, s.
    pub turning_s: f64,
    /// Standing still for the frames, s.
    pub capture_s: f64,
    /// The survey's time, s.
    pub total_s: f64,
}

/// Offsets tried, nearest first, to move a survey place to where the chassis can turn on the
/// spot: a 5-cm grid out to 0.3 m, ordered by distance (ties in a fixed order).
fn spin_nudges() -> Vec<[f64; 2]> {
    let mut ij: Vec<(i32, i32)> = (-6..=6)
        .flat_map(|i| (-6..=6).map(move |j| (i, j)))
        .filter(|(i, j)| i * i + j * j <= 36)
        .collect();
    ij.sort_by_key(|&(i, j)| (i * i + j * j, i, j));
    ij.into_iter()
        .map(|(i, j)| [0.05 * f64::from(i), 0.05 * f64::from(j)])
        .collect()
}

/// Time to turn on the spot by `angle` from rest to rest, at most `w` rad/s and `a` rad/s².
fn turn_time_s(angle: f64, w: f64, a: f64) -> f64 {
    if angle * a <= w * w {
        2.0 * (angle / a).sqrt()
    } else {
        angle / w + w / a
    }
}

/// The survey's lattice places on the map the robot has ([`lattice_places`] on `rooms.nav`),
/// visited by the robot's tour in the true room (`rooms.world`); at each place reached it turns
/// on the spot through the headings, one frame at each. The views: where each frame was truly
/// taken, and where the robot believed it was.
pub fn driven_survey(
    truth: &Scene,
    rooms: Rooms,
    ss: &SurveySettings,
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> (Vec<View>, SurveyDriven) {
    let h = ss.headings.max(1);
    let room = rooms.nav;
    // the robot turns on the spot at each place: a lattice place where it
    // cannot is moved to the nearest spot within 0.3 m where it can
    let lattice = lattice_places(room, ss);
    let nudges = spin_nudges();
    let places: Vec<uvbot_core::Pose2> = lattice
        .chunks(h)
        .filter_map(|c| {
            let (x, y) = (c[0].x_m, c[0].y_m);
            nudges
                .iter()
                .map(|d| (x + d[0], y + d[1]))
                .find(|&(x, y)| room.spin_spot(x, y))
                .map(|(x, y)| uvbot_core::Pose2::new(x, y, c[0].yaw_rad))
        })
        .collect();
    let no_spot = lattice.len() / h - places.len();
    let tour = super::drive_through(truth, rooms, &places, settings, progress);
    let step = std::f64::consts::TAU / h as f64;
    let mut views = Vec::new();
    for &k in &tour.order {
        if let Some(a) = tour.arrivals[k] {
            for j in 0..h {
                let turn = |p: Pose2| Pose2::new(p.x_m, p.y_m, p.yaw_rad + j as f64 * step);
                views.push(View {
                    truth: TruePose::new(turn(a.truth.pose())),
                    believed: EstimatedPose::new(turn(a.estimate.pose())),
                });
            }
        }
    }
    let reached = views.len() / h;
    let (mut pos, mut yaw) = (Vec::new(), Vec::new());
    for a in tour.arrivals.iter().flatten() {
        let (truth, estimate) = (a.truth.pose(), a.estimate.pose());
        pos.push(truth.distance(&estimate));
        let d = (truth.yaw_rad - estimate.yaw_rad).rem_euclid(std::f64::consts::TAU);
        yaw.push(d.min(std::f64::consts::TAU - d).to_degrees());
    }
    let mean_max = |v: &[f64]| {
        [
            v.iter().sum::<f64>() / v.len().max(1) as f64,
            v.iter().fold(0.0f64, |a, b| a.max(*b)),
        ]
    };
    let not_reached = tour
        .legs
        .iter()
        .filter(|l| l.to > 0 && tour.arrivals[l.to - 1].is_none())
        .map(|l| ([l.goal.x_m, l.goal.y_m], format!("{:?}", l.status)))
        .collect();
    let dwa = &settings.dwa;
    let turning_s = (reached * (h - 1)) as f64
        * turn_time_s(step, dwa.max_turn_rad_per_s, dwa.max_turn_accel_rad_per_s2);
    let capture_s = views.len() as f64 * ss.capture_s;
    let d = SurveyDriven {
        places: places.len(),
        places_without_spot: no_spot,
        places_reached: reached,
        not_reached,
        frames: views.len(),
        arrival_error_m: mean_max(&pos),
        arrival_error_deg: mean_max(&yaw),
        driving_s: tour.drive_s,
        turning_s,
        capture_s,
        total_s: tour.drive_s + turning_s + capture_s,
    };
    (views, d)
}

/// The survey's places on the map the robot has: a square lattice of
/// `spacing_m` over the extent of the map's obstacles, kept where the cell
/// is traversable, connected to the dock and `clearance_m` from every
/// obstacle of the map; each at every heading.
pub fn lattice_places(room: &Room, ss: &SurveySettings) -> Vec<Pose2> {
    let map = &room.map;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for j in 0..map.height {
        for i in 0..map.width {
            if map.get(i, j) == uvbot_map::Occupancy::Occupied {
                let c = map.center(i, j);
                for a in 0..2 {
                    lo[a] = lo[a].min(c[a]);
                    hi[a] = hi[a].max(c[a]);
                }
            }
        }
    }
    let mut places = Vec::new();
    if !(lo[0] <= hi[0] && lo[1] <= hi[1]) {
        return places;
    }
    let (nx, ny) = (
        ((hi[0] - lo[0]) / ss.spacing_m) as usize,
        ((hi[1] - lo[1]) / ss.spacing_m) as usize,
    );
    let h = ss.headings.max(1);
    for i in 0..=nx {
        for j in 0..=ny {
            let (x, y) = (
                lo[0] + (i as f64 + 0.5) * ss.spacing_m,
                lo[1] + (j as f64 + 0.5) * ss.spacing_m,
            );
            let Some((ci, cj)) = map.cell_of(x, y) else {
                continue;
            };
            if !room.connected[cj * map.width + ci] || room.field.at(ci, cj) < ss.clearance_m {
                continue;
            }
            for k in 0..h {
                places.push(Pose2::new(
                    x,
                    y,
                    k as f64 * std::f64::consts::TAU / h as f64,
                ));
            }
        }
    }
    places
}

/// `map` with the chassis' footprint at the dock `world.start` cleared
/// (the robot stands there), as the room it drives on.
fn docked(scene: &Scene, mut map: GridMap, world: &Room) -> Result<Room, MissionError> {
    let dock = world.start;
    world
        .footprint
        .clear_under(&mut map, dock.x_m, dock.y_m, dock.yaw_rad);
    Room::with_map_at(scene, map, dock)
}

/// The room the robot has before its survey: the LiDAR map it localizes
/// on, on the planning grid (2.5 cm), its dock where it truly starts.
/// Below the scan plane's 25 cm the map sees legs and walls, not table tops.
pub fn lidar_room(
    truth: &Scene,
    settings: &MissionSettings,
    world: &Room,
) -> Result<Room, MissionError> {
    let lidar = super::belief::onboard_map(truth, &settings.localization.unwrap_or_default());
    let fine = uvbot_map::RasterSettings::for_scene(truth).resolution_m;
    let (lo, hi) = lidar.extent_m();
    docked(truth, lidar.resampled(fine, lo, hi), world)
}

/// The room the robot believes after its survey: the LiDAR map it
/// localizes on with the obstacles of the floor map perception made laid
/// over it, and its dock where it truly started (it starts every run
/// there, the survey's too), the floor under it free.
pub fn believed_room(
    truth: &Scene,
    perceived: &Scene,
    floor: &GridMap,
    settings: &MissionSettings,
    world: &Room,
) -> Result<Room, MissionError> {
    let lidar = super::belief::onboard_map(truth, &settings.localization.unwrap_or_default());
    // a layered map, as a navigation stack's costmap: the LiDAR map it
    // localizes on, on the planning grid of a given room (2.5 cm), with the
    // obstacles perception found laid over it; where the camera did not
    // look, the LiDAR map says
    let fine = uvbot_map::RasterSettings::for_scene(truth).resolution_m;
    let ((a0, a1), (b0, b1)) = (lidar.extent_m(), floor.extent_m());
    let lo = [a0[0].min(b0[0]), a0[1].min(b0[1])];
    let hi = [a1[0].max(b1[0]), a1[1].max(b1[1])];
    let map = lidar.resampled(fine, lo, hi).with_obstacles_of(floor);
    docked(perceived, map, world)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn survey_places_keep_their_clearance_on_the_robots_own_map() {
        let ss = SurveySettings::default();
        for name in uvbot_scene::BUILTIN_NAMES {
            let scene = uvbot_scene::builtin(name).unwrap().unwrap();
            let world = Room::new(&scene).unwrap();
            let room = lidar_room(&scene, &MissionSettings::default(), &world).unwrap();
            let places = lattice_places(&room, &ss);
            assert!(
                !places.is_empty() && places.len().is_multiple_of(ss.headings),
                "{name}"
            );
            let map = &room.map;
            let occupied: Vec<[f64; 2]> = (0..map.height)
                .flat_map(|j| (0..map.width).map(move |i| (i, j)))
                .filter(|&(i, j)| map.get(i, j) == uvbot_map::Occupancy::Occupied)
                .map(|(i, j)| map.center(i, j))
                .collect();
            for place in places.chunks(ss.headings) {
                let q = place[0];
                // brute force over every obstacle cell of the robot's map
                let nearest = occupied
                    .iter()
                    .map(|c| (c[0] - q.x_m).hypot(c[1] - q.y_m))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    nearest >= ss.clearance_m - map.resolution_m,
                    "{name}: place ({:.2}, {:.2}) is {nearest:.3} m from an obstacle",
                    q.x_m,
                    q.y_m
                );
                for (k, p) in place.iter().enumerate() {
                    let want = k as f64 * std::f64::consts::TAU / ss.headings as f64;
                    assert!(p.distance(&q) == 0.0 && (p.yaw_rad - want).abs() < 1e-12);
                }
            }
        }
    }
}
