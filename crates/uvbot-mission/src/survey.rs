//! The perception survey as the robot drives it in the simulated room:
//! lattice places (moved to where the chassis can turn on the spot), a
//! tour through them on the robot's localization, a frame at each heading
//! of each place reached (where it was truly taken, where the robot
//! believed it was); and the room the robot believes after the survey.

use uvbot_sim::survey::{survey_places, SurveySettings, View};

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

/// The survey's lattice places (`survey_places`), visited by the robot's tour in the true room;
/// at each place reached it turns on the spot through the headings, one frame at each. The
/// views: where each frame was truly taken, and where the robot believed it was.
pub fn driven_survey(
    truth: &Scene,
    room: &Room,
    ss: &SurveySettings,
    settings: &MissionSettings,
    progress: &dyn Progress,
) -> (Vec<View>, SurveyDriven) {
    let h = ss.headings.max(1);
    // the robot turns on the spot at each place: a lattice place where it
    // cannot is moved to the nearest spot within 0.3 m where it can
    let lattice = survey_places(truth, ss);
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
    let tour = super::drive_through(truth, room, &places, settings, progress);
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

/// The room the robot believes after its survey: the LiDAR map it
/// localizes on with the obstacles of the floor map perception made laid
/// over it, and its dock where it truly
/// started (it starts every run there, the survey's too), the floor under
/// it free. The truth gives the LiDAR map as a mapping run would have.
pub fn believed_room(
    truth: &Scene,
    perceived: &Scene,
    floor: &GridMap,
    settings: &MissionSettings,
    world: &Room,
) -> Result<Room, MissionError> {
    let onboard = settings.localization.unwrap_or_default();
    let section = uvbot_sim::Section::of(truth, onboard.lidar.mount_height_m);
    let lidar = uvbot_sim::lidar_map(&section, onboard.map_resolution_m);

    // a layered map, as a navigation stack's costmap: the LiDAR map it
    // localizes on, on the planning grid of a given room (2.5 cm), with the
    // obstacles perception found laid over it; where the camera did not
    // look, the LiDAR map says
    let fine = uvbot_map::RasterSettings::for_scene(truth).resolution_m;
    let ((a0, a1), (b0, b1)) = (lidar.extent_m(), floor.extent_m());
    let lo = [a0[0].min(b0[0]), a0[1].min(b0[1])];
    let hi = [a1[0].max(b1[0]), a1[1].max(b1[1])];
    let mut map = lidar.resampled(fine, lo, hi).with_obstacles_of(floor);
    let dock = world.start;
    world
        .footprint
        .clear_under(&mut map, dock.x_m, dock.y_m, dock.yaw_rad);
    Room::with_map_at(perceived, map, dock)
}
