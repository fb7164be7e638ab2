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
    /// Cloud voxel edge: its points are the centroids of the depth points in each, m (0.01).
    pub cloud_voxel_m: f64,
    /// Neighbours for outlier removal and normals (30).
    pub neighbours: usize,
    /// Outlier removal's standard-deviation ratio (2.0).
    pub std_ratio: f64,
    /// Margin around an instance's box taken into its cloud, m (0.05).
    pub box_margin_m: f64,
    /// Use every this-many-th frame of the sequence (1).
    pub every_nth_frame: usize,
}

impl Default for PerceiveSettings {
    fn default() -> Self {
        PerceiveSettings {
            resolution_m: 0.02,
            max_range_m: 4.0,
            stride_px: 2,
            detect: DetectSettings::default(),
            min_frames: 3,
            cloud_voxel_m: 0.01,
            neighbours: 30,
            std_ratio: 2.0,
            box_margin_m: 0.05,
            every_nth_frame: 1,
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
    /// Its top: see [`top_surface`].
    pub top: Option<TopSurface>,
}

/// The highest well-populated horizontal surface of a cloud (a desk's or a seat's top).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TopSurface {
    /// Height of the 1-cm layer holding the most points whose normal is within 30° of up,
    /// among the layers with at least a fifth of that most, the highest, m.
    pub z_m: f64,
    /// Points within 2 cm of that height.
    pub points: usize,
    /// Share of those whose normal is within 5° of vertical.
    pub vertical_share: f64,
}

/// The cloud's top surface; `None` without up-facing points.
pub fn top_surface(points: &[CloudPoint]) -> Option<TopSurface> {
    let up = |p: &&CloudPoint, deg: f64| p.normal.z >= deg.to_radians().cos();
    let mut layers: std::collections::BTreeMap<i64, usize> = std::collections::BTreeMap::new();
    for p in points.iter().filter(|p| up(p, 30.0)) {
        *layers
            .entry((p.position_m.z / 0.01).floor() as i64)
            .or_default() += 1;
    }
    let most = *layers.values().max()?;
    let (&layer, _) = layers.iter().rev().find(|(_, n)| **n * 5 >= most)?;
    let z_m = (layer as f64 + 0.5) * 0.01;
    let near: Vec<&CloudPoint> = points
        .iter()
        .filter(|p| (p.position_m.z - z_m).abs() <= 0.02)
        .collect();
    let vertical = near.iter().filter(|p| up(p, 5.0)).count();
    Some(TopSurface {
        z_m,
        points: near.len(),
        vertical_share: vertical as f64 / near.len().max(1) as f64,
    })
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
    /// The floor map (free/occupied from `MAP_FLOOR_CLEARANCE_M` to 1.8 m above the floor).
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
    let used: Vec<_> = seq
        .frames
        .iter()
        .step_by(s.every_nth_frame.max(1))
        .collect();
    let frames = used.iter().map(|f| {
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
        let detections = det.detect(&rgb, &s.detect, risk)?;
        Ok(FrameInput {
            t: f.t_rgb,
            image: f.rgb.display().to_string(),
            depth,
            world_from_camera: f.world_from_camera,
            detections,
        })
    });
    perceive_frames(frames, used.len(), &seq.camera, risk, s, progress)
}

/// One frame as perception takes it: depth, pose and what the detector found.
pub struct FrameInput {
    /// Time, s.
    pub t: f64,
    /// Where the colour image came from (or what rendered it).
    pub image: String,
    /// Depth, m.
    pub depth: crate::tum::DepthImage,
    /// Camera to world.
    pub world_from_camera: nalgebra::Isometry3<f64>,
    /// The detections in this frame.
    pub detections: Vec<Detection>,
}

/// A camera outside the tree's cube (±2¹⁵ voxels: ±655 m at 2 cm) would
/// insert nothing, silently: an error naming frame `k` (0-based) instead.
fn check_camera_in_tree(
    octree: &Octree,
    origin: [f32; 3],
    f: &FrameInput,
    k: usize,
) -> Result<(), PerceptionError> {
    if octree.key_of(origin).is_some() {
        return Ok(());
    }
    Err(PerceptionError::Image {
        path: f.image.clone().into(),
        reason: format!(
            "the camera of frame {} at t = {:.3} s stands at ({:.1}, {:.1}, {:.1}) m, outside the octree's \
             ±{:.0} m; expected poses in metres in the room's frame",
            k + 1,
            f.t,
            origin[0],
            origin[1],
            origin[2],
            32768.0 * octree.resolution_m()
        ),
    })
}

/// Perception from frames however they were made (a recorded sequence, a simulated camera):
/// detections placed and merged, depth into the octree, clouds, maps. `total` frames are
/// expected (for `progress`).
pub fn perceive_frames(
    input: impl Iterator<Item = Result<FrameInput, PerceptionError>>,
    total: usize,
    camera: &crate::tum::Camera,
    risk: &RiskTable,
    s: &PerceiveSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Perception, PerceptionError> {
    let mut octree = Octree::new(s.resolution_m);
    let mut frames = Vec::new();
    let mut placed_frames = Vec::new();
    let (mut inserted, mut insert_s) = (0, 0.0);
    let mut all_points: Vec<[f32; 3]> = Vec::new();
    for (k, f) in input.enumerate() {
        let f = f?;
        let placed: Vec<Option<Placed>> = f
            .detections
            .par_iter()
            .map(|d| instances::place(d, &f.depth, camera, &f.world_from_camera, s.stride_px))
            .collect();
        frames.push(FrameDetections {
            t: f.t,
            image: f.image.clone(),
            depth_m: placed
                .iter()
                .map(|p| p.as_ref().map(|p| p.depth_m))
                .collect(),
            detections: f.detections.clone(),
        });
        let centre = f.world_from_camera.translation.vector;
        placed_frames.push((centre, placed.into_iter().flatten().collect::<Vec<_>>()));
        let (pts, origin) = cloud::backproject(
            &f.depth,
            camera,
            &f.world_from_camera,
            s.stride_px,
            f64::INFINITY,
        );
        check_camera_in_tree(&octree, origin, &f, k)?;
        let t0 = std::time::Instant::now();
        octree.insert_scan_discrete(&pts, origin, Some(s.max_range_m));
        insert_s += t0.elapsed().as_secs_f64();
        inserted += pts.len();
        all_points.extend(pts);
        progress(k + 1, total);
    }
    let instances = instances::merge(&placed_frames, s.min_frames, risk);
    let floor_z_m = floor_height(&octree.occupied_leaves(), s.resolution_m);
    let clouds = instances
        .iter()
        .filter(|i| i.hotspot)
        .map(|i| instance_cloud(i, &octree, &all_points, floor_z_m, s))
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
    let (best, _) = layers
        .range(low..=low + span)
        .max_by_key(|(k, n)| (**n, std::cmp::Reverse(**k)))?;
    Some((*best as f64 + 0.5) * res)
}

/// A hotspot instance's surface: the depth points of every frame inside its box (plus the
/// margin, above the floor) whose voxel the octree holds occupied at the end (so that what moved
/// or was seen once drops out), averaged per cloud voxel, outliers removed, normals and areas.
fn instance_cloud(
    inst: &Instance,
    octree: &Octree,
    all_points: &[[f32; 3]],
    floor: Option<f64>,
    s: &PerceiveSettings,
) -> InstanceCloud {
    let m = s.box_margin_m;
    let [lo, hi] = inst.box_m;
    let above = floor.map_or(f64::NEG_INFINITY, |f| f + 2.0 * s.resolution_m);
    let raw: Vec<Vector3<f64>> = all_points
        .par_iter()
        .map(|p| Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64))
        .filter(|p| (0..3).all(|a| p[a] >= lo[a] - m && p[a] <= hi[a] + m) && p.z > above)
        .filter(|p| octree.cell([p.x as f32, p.y as f32, p.z as f32]) == uvbot_map::Cell::Occupied)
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
    let top = top_surface(&points);
    InstanceCloud {
        instance: inst.id,
        points,
        outliers_removed,
        top,
    }
}

/// Floor-map cells are occupied by occupied voxels from this high above the floor, m: over the
/// floor's own depth noise (σ = 5 mm·(z/m)² puts floor voxels 5–10 cm up at 3–4 m; how many
/// free cells read occupied from 5 and from 10 cm: BENCHMARKS.md).
pub const MAP_FLOOR_CLEARANCE_M: f64 = 0.10;

/// The floor map at 5 cm from the octree's leaves between [`MAP_FLOOR_CLEARANCE_M`] and 1.8 m
/// above the floor (occupied where any occupied leaf is, else free where a free one is, else
/// unknown), and the hotspot layer (occupied under each hotspot instance's box).
pub fn floor_maps(octree: &Octree, instances: &[Instance], floor: f64) -> (GridMap, GridMap) {
    let res = 0.05;
    let (z0, z1) = (floor + MAP_FLOOR_CLEARANCE_M, floor + 1.8);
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
