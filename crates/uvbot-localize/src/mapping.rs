//! A log's map, by mapping with its known (corrected) poses, and the check
//! that a given map belongs to a log.

use uvbot_core::Pose2;
use uvbot_map::{DistanceField, GridMap, LogOddsGrid, LogOddsSettings, Occupancy};

use crate::carmen::{CarmenLog, LogError, LogScan};

/// How a log becomes a map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MappingSettings {
    /// Cell edge, m. Default 0.05.
    pub resolution_m: f64,
    /// Readings at or beyond this range returned nothing (the logs write
    /// 50 or 81.91 for those) and are left out, m. Default 30 (the
    /// UTM-30LX-EW's range, AMCL's `laser_max_range`).
    pub max_range_m: f64,
    /// Readings below this are the scanner's own housing, m. Default 0.1.
    pub min_range_m: f64,
    /// Unobserved border kept around what was seen, m. Default 1.
    pub margin_m: f64,
    /// The log-odds sensor model.
    pub log_odds: LogOddsSettings,
}

impl Default for MappingSettings {
    fn default() -> Self {
        MappingSettings {
            resolution_m: 0.05,
            max_range_m: 30.0,
            min_range_m: 0.1,
            margin_m: 1.0,
            log_odds: LogOddsSettings::default(),
        }
    }
}

/// Most cells of a log's map.
pub const MAX_MAP_CELLS: f64 = 1e8;

/// The end points (world, m) of a scan's usable readings.
pub fn end_points(
    scan: &LogScan,
    min_range_m: f64,
    max_range_m: f64,
) -> impl Iterator<Item = [f64; 2]> + '_ {
    let (a0, da) = scan.angles();
    let Pose2 {
        x_m: x,
        y_m: y,
        yaw_rad: th,
    } = scan.laser_pose;
    scan.ranges
        .iter()
        .enumerate()
        .filter(move |(_, &r)| r >= min_range_m && r < max_range_m)
        .map(move |(k, &r)| {
            let a = th + a0 + k as f64 * da;
            [x + r * a.cos(), y + r * a.sin()]
        })
}

/// The occupancy map of a log: every usable reading inserted as a ray from
/// the laser's corrected pose into a log-odds grid, then thresholded.
pub fn build_map(log: &CarmenLog, s: &MappingSettings) -> Result<GridMap, LogError> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut grow = |p: [f64; 2]| {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    };
    for scan in &log.scans {
        grow([scan.laser_pose.x_m, scan.laser_pose.y_m]);
        end_points(scan, s.min_range_m, s.max_range_m).for_each(&mut grow);
    }
    let lo = lo.map(|v| v - s.margin_m);
    let hi = hi.map(|v| v + s.margin_m);
    let cells = ((hi[0] - lo[0]) / s.resolution_m) * ((hi[1] - lo[1]) / s.resolution_m);
    if cells > MAX_MAP_CELLS {
        return Err(LogError::Log {
            file: log.file.clone(),
            message: format!(
                "spans {:.0} m × {:.0} m, {cells:.2e} cells at {} m; at most {MAX_MAP_CELLS:.0e} cells",
                hi[0] - lo[0],
                hi[1] - lo[1],
                s.resolution_m
            ),
        });
    }
    let mut grid = LogOddsGrid::covering(lo, hi, s.resolution_m, s.log_odds);
    for scan in &log.scans {
        let from = [scan.laser_pose.x_m, scan.laser_pose.y_m];
        for end in end_points(scan, s.min_range_m, s.max_range_m) {
            grid.insert_ray(from, end, true);
        }
    }
    Ok(grid.to_map())
}

/// How well a map explains a log at the log's own poses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapAgreement {
    /// Share of usable end points within `tolerance_m` of an occupied cell.
    pub explained: f64,
    /// Share of the log's poses that lie on the map and not on an occupied cell.
    pub poses_on_free: f64,
}

/// The tolerance of [`agreement`], m.
pub const AGREEMENT_TOLERANCE_M: f64 = 0.25;
/// Below this share of explained end points a map is not the log's.
pub const MIN_EXPLAINED: f64 = 0.5;
/// Below this share of poses off obstacles a map is not the log's.
pub const MIN_POSES_ON_FREE: f64 = 0.9;

/// Measures [`MapAgreement`] of a map and a log.
pub fn agreement(log: &CarmenLog, map: &GridMap, max_range_m: f64) -> MapAgreement {
    let field = DistanceField::to_occupied(map);
    let (mut used, mut near, mut on_free) = (0usize, 0usize, 0usize);
    for scan in &log.scans {
        for e in end_points(scan, 0.1, max_range_m) {
            used += 1;
            if let Some((i, j)) = map.cell_of(e[0], e[1]) {
                near += usize::from(field.at(i, j) <= AGREEMENT_TOLERANCE_M);
            }
        }
        let c = log.chassis_pose(scan);
        if let Some((i, j)) = map.cell_of(c.x_m, c.y_m) {
            on_free += usize::from(map.get(i, j) != Occupancy::Occupied);
        }
    }
    MapAgreement {
        explained: near as f64 / used.max(1) as f64,
        poses_on_free: on_free as f64 / log.scans.len().max(1) as f64,
    }
}

/// [`agreement`], refused (naming both files) when the map is not the log's.
pub fn check_map(
    log: &CarmenLog,
    map: &GridMap,
    map_file: &str,
    max_range_m: f64,
) -> Result<MapAgreement, LogError> {
    let a = agreement(log, map, max_range_m);
    if a.explained < MIN_EXPLAINED || a.poses_on_free < MIN_POSES_ON_FREE {
        return Err(LogError::Log {
            file: map_file.to_string(),
            message: format!(
                "does not match the log {}: {:.0} % of the scans' end points lie within {} m of an \
                 occupied cell (expected ≥ {:.0} %) and {:.0} % of the log's poses lie on the map off \
                 obstacles (expected ≥ {:.0} %); is it the map of this place, in the log's frame?",
                log.file,
                100.0 * a.explained,
                AGREEMENT_TOLERANCE_M,
                100.0 * MIN_EXPLAINED,
                100.0 * a.poses_on_free,
                100.0 * MIN_POSES_ON_FREE
            ),
        });
    }
    Ok(a)
}
