//! Detections in 3-D and merged across frames into object instances.
//!
//! A detection's depth is the median of the valid depths in the middle half of its box (the
//! object, not the background at its edges); its points are the box's pixels within
//! [`FOREGROUND_M`] of that depth, back-projected; its position their per-axis median. A
//! detection joins the instance of its class whose position is nearest, if within
//! [`MERGE_M`] or within [`REACH_MARGIN_M`] of its sightings' boxes; otherwise it starts one. An instance's box is the 5th–95th percentile of all
//! its points per axis.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::tum::{Camera, DepthImage};
use crate::Detection;

/// Box pixels count as the object within this depth of its median, m.
pub const FOREGROUND_M: f64 = 0.25;
/// A detection joins an instance of its class whose position is within this, m ...
pub const MERGE_M: f64 = 0.5;
/// ... or whose sightings' boxes (10th–90th percentiles of their points) it lies within this of.
pub const REACH_MARGIN_M: f64 = 0.1;

/// A detection placed in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    /// The image detection.
    pub detection: Detection,
    /// Median depth of the middle of the box, m.
    pub depth_m: f64,
    /// Position (per-axis median of its points), world m.
    pub position_m: Vector3<f64>,
    /// Its foreground points, world m.
    pub points: Vec<Vector3<f64>>,
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// A detection's depth and points (those at pixels whose coordinates are multiples of
/// `stride`); `None` when its middle has no depth reading.
pub fn place(
    det: &Detection,
    depth: &DepthImage,
    cam: &Camera,
    pose: &Isometry3<f64>,
    stride: u32,
) -> Option<Placed> {
    let [x0, y0, x1, y1] = det.box_xyxy_px;
    let clamp_x = |v: f64| (v.max(0.0) as u32).min(depth.width - 1);
    let clamp_y = |v: f64| (v.max(0.0) as u32).min(depth.height - 1);
    let (cx, cy, hw, hh) = (
        (x0 + x1) / 2.0,
        (y0 + y1) / 2.0,
        (x1 - x0) / 4.0,
        (y1 - y0) / 4.0,
    );
    let mut mid = Vec::new();
    for v in clamp_y(cy - hh)..=clamp_y(cy + hh) {
        for u in clamp_x(cx - hw)..=clamp_x(cx + hw) {
            let z = depth.at(u, v) as f64;
            if z > 0.0 {
                mid.push(z);
            }
        }
    }
    let z_med = median(&mut mid)?;
    let mut points = Vec::new();
    // pixels at multiples of the stride (a frame rendered every stride-th pixel has only those)
    let aligned = |v: u32| v.div_ceil(stride) * stride;
    for v in (aligned(clamp_y(y0))..=clamp_y(y1)).step_by(stride as usize) {
        for u in (aligned(clamp_x(x0))..=clamp_x(x1)).step_by(stride as usize) {
            let z = depth.at(u, v) as f64;
            if z > 0.0 && (z - z_med).abs() <= FOREGROUND_M {
                let p = Point3::new(
                    (u as f64 - cam.cx) * z / cam.fx,
                    (v as f64 - cam.cy) * z / cam.fy,
                    z,
                );
                points.push((pose * p).coords);
            }
        }
    }
    let axis = |a: usize| median(&mut points.iter().map(|p| p[a]).collect::<Vec<_>>());
    let position_m = Vector3::new(axis(0)?, axis(1)?, axis(2)?);
    Some(Placed {
        detection: det.clone(),
        depth_m: z_med,
        position_m,
        points,
    })
}

/// An object seen across frames.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Instance {
    /// 1-based id, in order of first sighting.
    pub id: usize,
    /// Detector class.
    pub class: String,
    /// Scene class (the risk table's).
    pub scene_class: String,
    /// Whether it is a hotspot.
    pub hotspot: bool,
    /// Mean detector score over its sightings.
    pub confidence: f64,
    /// Frames it was detected in.
    pub frames_seen: usize,
    /// Mean of its sightings' positions, world m.
    pub position_m: [f64; 3],
    /// Largest distance of a sighting's position from the mean, m.
    pub spread_m: f64,
    /// 5th–95th percentile box of its points, world m: `[min, max]`.
    pub box_m: [[f64; 3]; 2],
    #[serde(skip)]
    /// Its sightings' positions.
    pub sightings: Vec<Vector3<f64>>,
    #[serde(skip)]
    /// Its points (each sighting's, thinned).
    pub points: Vec<Vector3<f64>>,
    #[serde(skip)]
    /// Camera centres of the frames it was seen in.
    pub viewpoints: Vec<Vector3<f64>>,
    #[serde(skip)]
    score_sum: f64,
    /// Union of its sightings' 10th–90th percentile boxes.
    #[serde(skip)]
    reach: Option<[[f64; 3]; 2]>,
}

impl Instance {
    /// Whether `p` lies within [`REACH_MARGIN_M`] of the union of its sightings' boxes: a large
    /// object seen in parts from different places is one object.
    fn reach_contains(&self, p: &Vector3<f64>) -> bool {
        self.reach.is_some_and(|[lo, hi]| {
            (0..3).all(|a| p[a] >= lo[a] - REACH_MARGIN_M && p[a] <= hi[a] + REACH_MARGIN_M)
        })
    }

    fn grow_reach(&mut self, points: &[Vector3<f64>]) {
        if points.is_empty() {
            return;
        }
        let mut b = [[0.0; 3]; 2];
        for a in 0..3 {
            let mut v: Vec<f64> = points.iter().map(|p| p[a]).collect();
            v.sort_by(f64::total_cmp);
            b[0][a] = v[(v.len() - 1) / 10];
            b[1][a] = v[(v.len() - 1) * 9 / 10];
        }
        self.reach = Some(match self.reach {
            None => b,
            Some([lo, hi]) => [
                [0, 1, 2].map(|a| lo[a].min(b[0][a])),
                [0, 1, 2].map(|a| hi[a].max(b[1][a])),
            ],
        });
    }

    fn mean(&self) -> Vector3<f64> {
        self.sightings.iter().sum::<Vector3<f64>>() / self.sightings.len() as f64
    }

    /// Fills the derived fields from the sightings and points.
    fn finish(&mut self) {
        let m = self.mean();
        self.position_m = [m.x, m.y, m.z];
        self.spread_m = self
            .sightings
            .iter()
            .map(|s| (s - m).norm())
            .fold(0.0, f64::max);
        self.confidence = self.score_sum / self.frames_seen as f64;
        let mut b = [[0.0; 3]; 2];
        for a in 0..3 {
            let mut v: Vec<f64> = self.points.iter().map(|p| p[a]).collect();
            v.sort_by(f64::total_cmp);
            let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
            b[0][a] = q(0.05);
            b[1][a] = q(0.95);
        }
        self.box_m = b;
    }
}

/// Merges placed detections (frame by frame, in order) into instances; those seen in fewer than
/// `min_frames` frames are dropped. `risk` gives each class's scene class.
pub fn merge(
    frames: &[(Vector3<f64>, Vec<Placed>)],
    min_frames: usize,
    risk: &crate::RiskTable,
) -> Vec<Instance> {
    let mut out: Vec<Instance> = Vec::new();
    for (viewpoint, placed) in frames {
        for p in placed {
            let nearest = out
                .iter_mut()
                .filter(|i| i.class == p.detection.class)
                .map(|i| ((i.mean() - p.position_m).norm(), i))
                .filter(|(d, i)| *d <= MERGE_M || i.reach_contains(&p.position_m))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let inst = match nearest {
                Some((_, i)) => i,
                None => {
                    let r = risk.risk(&p.detection.class);
                    out.push(Instance {
                        id: out.len() + 1,
                        class: p.detection.class.clone(),
                        scene_class: r.scene_class,
                        hotspot: p.detection.hotspot,
                        confidence: 0.0,
                        frames_seen: 0,
                        position_m: [0.0; 3],
                        spread_m: 0.0,
                        box_m: [[0.0; 3]; 2],
                        sightings: Vec::new(),
                        points: Vec::new(),
                        viewpoints: Vec::new(),
                        score_sum: 0.0,
                        reach: None,
                    });
                    out.last_mut().expect("just pushed")
                }
            };
            inst.sightings.push(p.position_m);
            inst.grow_reach(&p.points);
            inst.frames_seen += 1;
            inst.score_sum += p.detection.score;
            inst.viewpoints.push(*viewpoint);
            let step = (p.points.len() / 2000).max(1);
            inst.points.extend(p.points.iter().step_by(step));
        }
    }
    out.retain(|i| i.frames_seen >= min_frames);
    for (k, i) in out.iter_mut().enumerate() {
        i.id = k + 1;
        i.finish();
    }
    out
}
