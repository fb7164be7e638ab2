//! From an RGB-D sequence with poses to what the robot knows: per-frame detections, object
//! instances, the octree of the room, a cloud with normals per hotspot instance, the floor map
//! with its hotspot layer.

use nalgebra::Vector3;
use rayon::prelude::*;
use uvbot_map::{GridMap, Occupancy, Octree};

use crate::cloud::{self, CloudPoint};
use crate::instances::{self, Instance, Placed};
use crate::tum::{read_depth, Sequence};
use crate::{read_rgb, DetectSettings, Detection, Detector, PerceptionError, RiskTable};

/// How the sequence is turned into a map.
#[derive(Debug, Clone, PartialEq)]
pub struct PerceiveSettings {
    /// Octree voxel edge, m (0.02).
    pub resolution_m: f64,
    /// Depth readings beyond this clear their ray up to it and mark nothing, m (4.0: a Kinect's
    /// depth error grows with the square of range, ≈ 4 cm at 4 m).
    pub max_range_m: f64,
    /// Every this-many-th pixel in both directions is inserted into the octree (2).
    pub stride_px: u32,
    /// The detector's thresholds.
    pub detect: DetectSettings,
    /// An instance must be detected in at least this many frames (3).
    pub min_frames: usize,
    /// Cloud voxel edge, m (0.02).
    pub cloud_voxel_m: f64,
    /// Neighbours for outlier removal and normals (16).
    pub neighbours: usize,
    /// Outlier removal's standard-deviation ratio (2.0).
    pub std_ratio: f64,
    /// Margin around an instance's box taken into its cloud, m (0.05).
    pub box_margin_m: f64,
}

impl Default for PerceiveSettings {
    fn default() -> Self {
        PerceiveSettings {
            resolution_m: 0.02,
            max_range_m: 4.0,
            stride_px: 2,
            detect: DetectSettings::default(),
            min_frames: 3,
            cloud_voxel_m: 0.02,
            neighbours: 16,
            std_ratio: 2.0,
            box_margin_m: 0.05,
        }
    }
}

/// One frame's detections.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FrameDetections {
    /// Colour timestamp, s.
    pub t: f64,
    /// Colour image.
    pub image: String,
    /// What was found.
    pub detections: Vec<Detection>,
    /// Median box depth per detection, m (`null` without depth).
    pub depth_m: Vec<Option<f64>>,
}

/// A hotspot instance's surface.
#[derive(Debug, Clone)]
pub struct InstanceCloud {
    /// The instance's id.
    pub instance: usize,
    /// Points with normals and areas.
    pub points: Vec<CloudPoint>,
    /// Points the outlier filter removed.
    pub outliers_removed: usize,
}

/// Everything perceived.
pub struct Perception {
    /// Per frame.
    pub frames: Vec<FrameDetections>,
    /// Instances across frames.
    pub instances: Vec<Instance>,
    /// The room.
    pub octree: Octree,
    /// Points inserted, and the insertion's wall time, s.
    pub inserted: (usize, f64),
    /// One per hotspot instance.
    pub clouds: Vec<InstanceCloud>,
    /// Floor height: the centre of the most populated layer of occupied voxels in the lowest 0.5 m, m.
    pub floor_z_m: Option<f64>,
    /// The floor map (free/occupied between 5 cm and 1.8 m above the floor).
    pub map: GridMap,
    /// The hotspot layer on the same grid: occupied where a hotspot instance stands.
    pub hotspot_layer: GridMap,
}

/// Runs perception on a sequence. `progress(done, total)` after every frame.
pub fn perceive(
    seq: &Sequence,
    det: &Detector,
    risk: &RiskTable,
    s: &PerceiveSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Perception, PerceptionError> {
    let mut octree = Octree::new(s.resolution_m);
    let mut frames = Vec::new();
    let mut placed_frames = Vec::new();
    let (mut inserted, mut insert_s) = (0, 0.0);
    for (k, f) in seq.frames.iter().enumerate() {
        let depth = read_depth(&f.depth, &seq.camera)?;
        let rgb = read_rgb(&f.rgb)?;
        if rgb.dimensions() != (seq.camera.width, seq.camera.height) {
            return Err(PerceptionError::Image {
                path: f.rgb.clone(),
                reason: format!(
                    "is {}×{} px; camera.yaml says {}×{}",
                    rgb.width(),
                    rgb.height(),
                    seq.camera.width,
                    seq.camera.height
                ),
            });
        }
        let found = det.detect(&rgb, &s.detect, risk)?;
        let placed: Vec<Option<Placed>> = found
            .par_iter()
            .map(|d| instances::place(d, &depth, &seq.camera, &f.world_from_camera, 2))
            .collect();
        frames.push(FrameDetections {
            t: f.t_rgb,
            image: f.rgb.display().to_string(),
            depth_m: placed
                .iter()
                .map(|p| p.as_ref().map(|p| p.depth_m))
                .collect(),
            detections: found,
        });
        let centre = f.world_from_camera.translation.vector;
        placed_frames.push((centre, placed.into_iter().flatten().collect::<Vec<_>>()));
        let (pts, origin) = cloud::backproject(
            &depth,
            &seq.camera,
            &f.world_from_camera,
            s.stride_px,
            f64::INFINITY,
        );
        let t0 = std::time::Instant::now();
        octree.insert_scan(&pts, origin, Some(s.max_range_m));
        insert_s += t0.elapsed().as_secs_f64();
        inserted += pts.len();
        progress(k + 1, seq.frames.len());
    }
    let instances = instances::merge(&placed_frames, s.min_frames, risk);
    let occupied = octree.occupied_leaves();
    let floor_z_m = floor_height(&occupied, s.resolution_m);
    let clouds = instances
        .iter()
        .filter(|i| i.hotspot)
        .map(|i| instance_cloud(i, &occupied, floor_z_m, s))
        .collect();
    let (map, hotspot_layer) = floor_maps(&octree, &instances, floor_z_m.unwrap_or(0.0));
    Ok(Perception {
        frames,
        instances,
        octree,
        inserted: (inserted, insert_s),
        clouds,
        floor_z_m,
        map,
        hotspot_layer,
    })
}

/// The most populated layer of finest occupied voxels (edge `res`) within 0.5 m of the lowest:
/// its centre height.
pub fn floor_height(occupied: &[([f64; 3], f64)], res: f64) -> Option<f64> {
    let mut layers: std::collections::BTreeMap<i64, usize> = std::collections::BTreeMap::new();
    for (c, e) in occupied {
        // a pruned leaf of edge e holds (e / res)² voxels per layer
        let per_layer = ((e / res).round() as usize).pow(2);
        let lowest = ((c[2] - e / 2.0) / res).round() as i64;
        for l in 0..(e / res).round() as i64 {
            *layers.entry(lowest + l).or_default() += per_layer;
        }
    }
    let (&low, _) = layers.first_key_value()?;
    let span = (0.5 / res).round() as i64;
    let (best, _) = layers.range(low..=low + span).max_by_key(|(k, n)| (**n, std::cmp::Reverse(**k)))?;
    Some((*best as f64 + 0.5) * res)
}

/// The finest-voxel centres of an occupied leaf (a pruned leaf stands for up to 4³ voxels;
/// larger ones give their centre).
fn voxel_centres(centre: [f64; 3], edge: f64, res: f64) -> Vec<Vector3<f64>> {
    let n = (edge / res).round() as i64;
    if n <= 1 || n > 4 {
        return vec![Vector3::from(centre)];
    }
    let mut out = Vec::new();
    let start = |c: f64| c - edge / 2.0 + res / 2.0;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                out.push(Vector3::new(
                    start(centre[0]) + i as f64 * res,
                    start(centre[1]) + j as f64 * res,
                    start(centre[2]) + k as f64 * res,
                ));
            }
        }
    }
    out
}

fn instance_cloud(
    inst: &Instance,
    occupied: &[([f64; 3], f64)],
    floor: Option<f64>,
    s: &PerceiveSettings,
) -> InstanceCloud {
    let m = s.box_margin_m;
    let [lo, hi] = inst.box_m;
    let above = floor.map_or(f64::NEG_INFINITY, |f| f + 2.0 * s.resolution_m);
    let raw: Vec<Vector3<f64>> = occupied
        .iter()
        .flat_map(|(c, e)| voxel_centres(*c, *e, s.resolution_m))
        .filter(|p| (0..3).all(|a| p[a] >= lo[a] - m && p[a] <= hi[a] + m) && p.z > above)
        .collect();
    let down = cloud::voxel_downsample(&raw, s.cloud_voxel_m);
    let keep = cloud::inliers(&down, s.neighbours, s.std_ratio);
    let kept: Vec<Vector3<f64>> = down
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| *p)
        .collect();
    let outliers_removed = down.len() - kept.len();
    let points = if kept.len() > s.neighbours {
        cloud::normals_and_areas(&kept, s.neighbours, &inst.viewpoints)
            .into_iter()
            .zip(&kept)
            .map(|((normal, area_m2), p)| CloudPoint {
                position_m: *p,
                normal,
                area_m2,
            })
            .collect()
    } else {
        Vec::new()
    };
    InstanceCloud {
        instance: inst.id,
        points,
        outliers_removed,
    }
}

/// The floor map at 5 cm from the octree's leaves between 5 cm and 1.8 m above the floor
/// (occupied where any occupied leaf is, else free where a free one is, else unknown), and the
/// hotspot layer (occupied under each hotspot instance's box).
fn floor_maps(octree: &Octree, instances: &[Instance], floor: f64) -> (GridMap, GridMap) {
    let res = 0.05;
    let (z0, z1) = (floor + 0.05, floor + 1.8);
    let leaves: Vec<_> = octree
        .leaves()
        .into_iter()
        .filter(|(c, e, _)| c[2] + e / 2.0 >= z0 && c[2] - e / 2.0 <= z1)
        .collect();
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for (c, e, _) in &leaves {
        for a in 0..2 {
            lo[a] = lo[a].min(c[a] - e / 2.0);
            hi[a] = hi[a].max(c[a] + e / 2.0);
        }
    }
    if !lo[0].is_finite() {
        lo = [0.0; 2];
        hi = [res; 2];
    }
    let origin = [(lo[0] / res).floor() * res, (lo[1] / res).floor() * res];
    let w = ((hi[0] - origin[0]) / res).ceil() as usize;
    let h = ((hi[1] - origin[1]) / res).ceil() as usize;
    let mut map = GridMap::new(res, origin, w, h, Occupancy::Unknown);
    let cell_range = |a: usize, c: f64, e: f64, n: usize| {
        let i0 = (((c - e / 2.0 - origin[a]) / res).floor().max(0.0) as usize).min(n - 1);
        let i1 = (((c + e / 2.0 - origin[a]) / res).ceil() as usize).clamp(i0 + 1, n);
        i0..i1
    };
    for pass_occupied in [false, true] {
        for (c, e, v) in &leaves {
            if octree.is_occupied(*v) != pass_occupied {
                continue;
            }
            for j in cell_range(1, c[1], *e, h) {
                for i in cell_range(0, c[0], *e, w) {
                    let cell = &mut map.cells[j * w + i];
                    if pass_occupied || *cell == Occupancy::Unknown {
                        *cell = if pass_occupied {
                            Occupancy::Occupied
                        } else {
                            Occupancy::Free
                        };
                    }
                }
            }
        }
    }
    let mut layer = GridMap::new(res, origin, w, h, Occupancy::Free);
    for inst in instances.iter().filter(|i| i.hotspot) {
        let [b0, b1] = inst.box_m;
        let (cx, cy) = ((b0[0] + b1[0]) / 2.0, (b0[1] + b1[1]) / 2.0);
        for j in cell_range(1, cy, b1[1] - b0[1], h) {
            for i in cell_range(0, cx, b1[0] - b0[0], w) {
                layer.cells[j * w + i] = Occupancy::Occupied;
            }
        }
    }
    (map, layer)
}
