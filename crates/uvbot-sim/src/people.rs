//! People in the simulated room: who is where at an instant (the scene's
//! walks), what the robot's LiDAR reads with them in view (their legs cut a
//! parked scan short), and how much UV-C reaches their eyes and skin.

use uvbot_core::{LineOfSight, Point3, Pose2, TruePose};
use uvbot_dose::Tube;
use uvbot_scene::Scene;
use uvbot_sense::Scan;

use crate::{legs, Lidar};

/// A person in the room at one instant (the truth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Present {
    /// Which of the scene's people.
    pub index: usize,
    /// Where they stand, m.
    pub position_m: [f64; 2],
    /// Which way they walk, rad.
    pub heading_rad: f64,
}

/// The scene's people in the room at `t_s` (mission time).
pub fn present_at(scene: &Scene, t_s: f64) -> Vec<Present> {
    scene
        .people
        .iter()
        .enumerate()
        .filter_map(|(index, p)| {
            p.at(t_s).map(|(position_m, heading_rad)| Present {
                index,
                position_m,
                heading_rad,
            })
        })
        .collect()
}

/// The LiDAR of a robot standing still at its true pose: the room's own
/// ranges cast once, each scan cut short by the legs of who is present.
pub struct ParkedScanner<'a> {
    lidar: &'a mut Lidar,
    at: Pose2,
    static_ranges: Vec<f64>,
}

impl<'a> ParkedScanner<'a> {
    /// The scanner of a robot parked at `at`.
    pub fn new(lidar: &'a mut Lidar, at: TruePose) -> ParkedScanner<'a> {
        let at = at.pose();
        let static_ranges = lidar.static_ranges(at);
        ParkedScanner {
            lidar,
            at,
            static_ranges,
        }
    }

    /// One noisy scan with `present` in the room.
    pub fn scan(&mut self, present: &[Present]) -> Scan {
        let bodies: Vec<([f64; 2], f64)> = present
            .iter()
            .flat_map(|p| legs(p.position_m, p.heading_rad))
            .collect();
        let ranges = self
            .lidar
            .with_people(self.at, &self.static_ranges, &bodies);
        self.lidar.noisy(&ranges)
    }
}

/// Irradiance at `p` of `tubes`, each face-on (the worst a person can
/// turn) and seen through the room (the visible share of three points
/// along it), W/m².
pub fn irradiance_at(scene: &Scene, p: Point3, tubes: &[Tube]) -> f64 {
    tubes
        .iter()
        .map(|t| {
            let to = t.center_m - p;
            let Some(n) = uvbot_core::UnitVector3::try_new(to, 1e-9) else {
                return 0.0;
            };
            let h = 0.5 * t.length_m;
            let seen = [-h, 0.0, h]
                .iter()
                .filter(|&&l| scene.is_clear(&p, &(t.center_m + t.axis.into_inner() * l)))
                .count();
            t.irradiance_exact(&p, &n) * seen as f64 / 3.0
        })
        .sum()
}

/// The irradiance of `tubes` at a present person's eyes (their eye height)
/// and skin point (`skin_height_m`, the forearm), W/m².
pub fn exposure_rate(scene: &Scene, who: &Present, tubes: &[Tube], skin_height_m: f64) -> [f64; 2] {
    let [x, y] = who.position_m;
    let eye = Point3::new(x, y, scene.people[who.index].eye_height_m);
    let skin = Point3::new(x, y, skin_height_m);
    [
        irradiance_at(scene, eye, tubes),
        irradiance_at(scene, skin, tubes),
    ]
}
