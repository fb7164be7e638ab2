//! People found in the robot's own scans, never in the scene's truth:
//! the scan's end points, placed with the *estimated* pose, that the LiDAR
//! map does not explain (farther than `unexplained_m` + range ×
//! `unexplained_per_m` from any occupied cell), clustered by gaps along the scan, kept when a cluster's size and
//! width fit a leg or a pair of legs, and tracked from scan to scan by the
//! nearest neighbour; a track seen on `confirm_scans` consecutive scans is
//! a person.

use uvbot_core::Pose2;
use uvbot_map::{DistanceField, GridMap};
use uvbot_sense::Scan;

/// The detector's figures; documented defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorSettings {
    /// An end point this far from every occupied cell is unexplained, m.
    /// Default 0.2 (four map cells; three times the localization error's
    /// 95th percentile on the missions). A person closer than this to a
    /// wall or a piece of furniture is not told apart from it.
    pub unexplained_m: f64,
    /// … plus this much per metre of range (a heading error moves far end
    /// points more), rad. Default 0.05 (3°).
    pub unexplained_per_m: f64,
    /// Consecutive unexplained points closer than this form one cluster, m.
    /// Default 0.15.
    pub cluster_gap_m: f64,
    /// Fewest points of a cluster. Default 3 (a spurious reading is one).
    pub min_points: usize,
    /// Widest cluster, m. Default 0.8 (two legs apart, a body).
    pub max_width_m: f64,
    /// Readings beyond this are not looked at, m. Default 8 (a room).
    pub max_range_m: f64,
    /// A detection within this of a track continues it, m. Default 0.5.
    pub gate_m: f64,
    /// Consecutive scans with a detection before a track is a person.
    /// Default 2 (0.2 s at 10 Hz: one spurious cluster is not enough).
    pub confirm_scans: usize,
    /// Scans without a detection before a track is dropped. Default 3.
    pub drop_after_scans: usize,
}

impl Default for DetectorSettings {
    fn default() -> Self {
        DetectorSettings {
            unexplained_m: 0.2,
            unexplained_per_m: 0.05,
            cluster_gap_m: 0.15,
            min_points: 3,
            max_width_m: 0.8,
            max_range_m: 8.0,
            gate_m: 0.5,
            confirm_scans: 2,
            drop_after_scans: 3,
        }
    }
}

/// A tracked cluster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    /// Where, world frame (by the estimate), m.
    pub position_m: [f64; 2],
    /// Consecutive scans with a detection.
    pub hits: usize,
    /// Consecutive scans without one.
    pub misses: usize,
}

/// The detector and its tracks.
pub struct PersonDetector {
    /// Its figures.
    pub settings: DetectorSettings,
    map: GridMap,
    /// Per cell: the distance to the nearest occupied cell, m (f32).
    field: Vec<f32>,
    /// The live tracks.
    pub tracks: Vec<Track>,
    /// Beam directions of the last sensor poses and scan geometries (one
    /// per scanner the robot watches with).
    dirs: Vec<(BeamKey, Vec<[f64; 2]>)>,
}

/// A sensor pose and scan geometry: `(pose, angle_min, step, beams)`.
type BeamKey = (Pose2, f64, f64, usize);

/// Scanners whose beam directions are kept.
const MAX_SCANNERS: usize = 4;

impl PersonDetector {
    /// A detector on the robot's LiDAR map.
    pub fn new(map: &GridMap, settings: DetectorSettings) -> PersonDetector {
        PersonDetector {
            settings,
            field: DistanceField::to_occupied(map)
                .dist_m
                .iter()
                .map(|&d| d as f32)
                .collect(),
            map: map.clone(),
            tracks: Vec::new(),
            dirs: Vec::new(),
        }
    }

    /// Clusters of unexplained end points of one scan taken by a sensor
    /// believed at `sensor`: their centroids, world frame.
    pub fn clusters(&mut self, sensor: Pose2, scan: &Scan) -> Vec<[f64; 2]> {
        let key = (
            sensor,
            scan.angle_min_rad,
            scan.angle_step_rad,
            scan.ranges_m.len(),
        );
        let slot = match self.dirs.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                let d = (0..scan.ranges_m.len())
                    .map(|k| {
                        let a =
                            sensor.yaw_rad + scan.angle_min_rad + k as f64 * scan.angle_step_rad;
                        [a.cos(), a.sin()]
                    })
                    .collect();
                // a few scanners' worth kept: the oldest makes way
                if self.dirs.len() >= MAX_SCANNERS {
                    self.dirs.remove(0);
                }
                self.dirs.push((key, d));
                self.dirs.len() - 1
            }
        };
        let dirs = self.dirs[slot].1.as_slice();
        let s = &self.settings;
        let m = &self.map;
        let inv = 1.0 / m.resolution_m;
        let mut out = Vec::new();
        let mut run: Vec<[f64; 2]> = Vec::new();
        let flush = |run: &mut Vec<[f64; 2]>, out: &mut Vec<[f64; 2]>| {
            if run.len() >= s.min_points {
                let (a, b) = (run[0], run[run.len() - 1]);
                if (a[0] - b[0]).hypot(a[1] - b[1]) <= s.max_width_m {
                    let n = run.len() as f64;
                    let cx = run.iter().map(|p| p[0]).sum::<f64>() / n;
                    let cy = run.iter().map(|p| p[1]).sum::<f64>() / n;
                    out.push([cx, cy]);
                }
            }
            run.clear();
        };
        for (k, &r) in scan.ranges_m.iter().enumerate() {
            if r >= s.max_range_m {
                flush(&mut run, &mut out);
                continue;
            }
            let p = [sensor.x_m + r * dirs[k][0], sensor.y_m + r * dirs[k][1]];
            let (x, y) = ((p[0] - m.origin_m[0]) * inv, (p[1] - m.origin_m[1]) * inv);
            // beyond the map is outside the room: explained
            let explained = !(x >= 0.0 && y >= 0.0 && x < m.width as f64 && y < m.height as f64)
                || f64::from(self.field[y as usize * m.width + x as usize])
                    <= s.unexplained_m + r * s.unexplained_per_m;
            if explained {
                flush(&mut run, &mut out);
                continue;
            }
            if let Some(q) = run.last() {
                if (p[0] - q[0]).hypot(p[1] - q[1]) > s.cluster_gap_m {
                    flush(&mut run, &mut out);
                }
            }
            run.push(p);
        }
        flush(&mut run, &mut out);
        out
    }

    /// Feeds one scan; returns whether a person is in view (a confirmed
    /// track).
    pub fn update(&mut self, sensor: Pose2, scan: &Scan) -> bool {
        self.update_from(&[(sensor, scan)])
    }

    /// Feeds the scans of one instant, one per scanner (each with the pose
    /// its sensor is believed at): their clusters together update the
    /// tracks once. Returns whether a person is in view.
    pub fn update_from(&mut self, views: &[(Pose2, &Scan)]) -> bool {
        // a person two scanners both see is one cluster: the later
        // scanner's within the gate of an earlier one's is the same
        let mut found: Vec<[f64; 2]> = Vec::new();
        for &(sensor, scan) in views {
            let seen = found.len();
            for c in self.clusters(sensor, scan) {
                let known = found[..seen]
                    .iter()
                    .any(|f| (f[0] - c[0]).hypot(f[1] - c[1]) <= self.settings.gate_m);
                if !known {
                    found.push(c);
                }
            }
        }
        let s = self.settings;
        let mut used = vec![false; found.len()];
        for t in &mut self.tracks {
            let best = found
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k])
                .map(|(k, p)| (k, (p[0] - t.position_m[0]).hypot(p[1] - t.position_m[1])))
                .filter(|(_, d)| *d <= s.gate_m)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match best {
                Some((k, _)) => {
                    used[k] = true;
                    t.position_m = found[k];
                    t.hits += 1;
                    t.misses = 0;
                }
                None => {
                    t.hits = 0;
                    t.misses += 1;
                }
            }
        }
        self.tracks.retain(|t| t.misses < s.drop_after_scans);
        for (k, p) in found.iter().enumerate() {
            if !used[k] {
                self.tracks.push(Track {
                    position_m: *p,
                    hits: 1,
                    misses: 0,
                });
            }
        }
        self.person_in_view()
    }

    /// Whether a confirmed track is live.
    pub fn person_in_view(&self) -> bool {
        self.tracks
            .iter()
            .any(|t| t.hits >= self.settings.confirm_scans)
    }
}
