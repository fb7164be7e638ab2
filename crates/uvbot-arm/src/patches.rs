//! Sweep patches that follow an object's actual surface, for meshes and
//! for point clouds with normals alike: the surface as samples (position,
//! normal, area), grown into near-planar regions over neighbouring samples
//! (kiddo's k-d tree), each region a rectangle in its own plane (PCA of
//! its samples) that the sweep's rows cover.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use uvbot_core::{Point3, Vector3};
use uvbot_scene::Object;

use crate::sweep::Patch;

/// One sample of a surface.
#[derive(Debug, Clone, Copy)]
pub struct SurfaceSample {
    /// Position, m.
    pub position_m: Point3,
    /// Outward unit normal.
    pub normal: Vector3,
    /// The area it stands for, m².
    pub area_m2: f64,
}

/// How samples are grown into patches; every field has a documented default.
#[derive(Debug, Clone, Copy)]
pub struct PatchSettings {
    /// Samples this close are neighbours, m. Default 0.05 (2.5 × the
    /// default spacing of [`mesh_samples`]).
    pub neighbour_m: f64,
    /// A sample joins a region whose mean normal is within this angle of its
    /// own, rad. Default 25°.
    pub max_angle_rad: f64,
    /// ... and lies within this distance of the region's plane, m. Default 0.02.
    pub max_offset_m: f64,
    /// Regions smaller than this are not swept on their own (their
    /// neighbours' rows light them), m². Default 0.002.
    pub min_area_m2: f64,
}

impl Default for PatchSettings {
    fn default() -> Self {
        Self {
            neighbour_m: 0.05,
            max_angle_rad: 25f64.to_radians(),
            max_offset_m: 0.02,
            min_area_m2: 0.002,
        }
    }
}

/// Samples of a mesh object's triangles: each cut into a barycentric grid
/// of about `spacing_m`² cells (and none longer than 3 `spacing_m`), one sample at each cell's centroid
/// with the cell's area (deterministic; the areas sum to the mesh's).
pub fn mesh_samples(triangles: &[[Point3; 3]], spacing_m: f64) -> Vec<SurfaceSample> {
    let mut out = Vec::new();
    for t in triangles {
        let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
        let cross = e1.cross(&e2);
        let area = 0.5 * cross.norm();
        if area <= 0.0 {
            continue;
        }
        let normal = cross / (2.0 * area);
        // about one sample per spacing², and slivers cut along their length
        let longest = e1.norm().max(e2.norm()).max((t[2] - t[1]).norm());
        let k = ((area.sqrt() / spacing_m).ceil() as usize)
            .max((longest / (3.0 * spacing_m)).ceil() as usize)
            .max(1);
        let cell = area / (k * k) as f64;
        let at = |i: f64, j: f64| t[0] + e1 * (i / k as f64) + e2 * (j / k as f64);
        for i in 0..k {
            for j in 0..k - i {
                // the upright cell (i, j), then the inverted one beside it
                let (i, j) = (i as f64, j as f64);
                out.push(SurfaceSample {
                    position_m: at(i + 1.0 / 3.0, j + 1.0 / 3.0),
                    normal,
                    area_m2: cell,
                });
                if i + j + 2.0 <= k as f64 {
                    out.push(SurfaceSample {
                        position_m: at(i + 2.0 / 3.0, j + 2.0 / 3.0),
                        normal,
                        area_m2: cell,
                    });
                }
            }
        }
    }
    out
}

/// The triangles of a mesh object that are real, exposed surface, as the
/// sampler judges its points (`uvbot_surface::exposed`, at each triangle's
/// centroid): enclosed ones (internal layers) left out, ones seen only
/// from behind turned.
pub fn exposed_triangles(scene: &uvbot_scene::Scene, obj: &Object) -> Vec<[Point3; 3]> {
    let probes: Vec<(Point3, uvbot_core::UnitVector3)> = obj
        .triangles
        .iter()
        .map(|t| {
            let c = Point3::from((t[0].coords + t[1].coords + t[2].coords) / 3.0);
            let n = uvbot_core::UnitVector3::new_normalize((t[1] - t[0]).cross(&(t[2] - t[0])));
            (c, n)
        })
        .collect();
    let seen = uvbot_surface::exposed::exposure(scene, &probes);
    obj.triangles
        .iter()
        .zip(seen)
        .filter_map(|(t, e)| match e {
            uvbot_surface::exposed::Exposure::Exposed => Some(*t),
            uvbot_surface::exposed::Exposure::Flipped => Some([t[0], t[2], t[1]]),
            uvbot_surface::exposed::Exposure::Enclosed => None,
        })
        .collect()
}

/// A region being grown: sums for its mean normal and centroid.
struct Region {
    members: Vec<usize>,
    normal_sum: Vector3,
    centre_sum: Vector3,
    area: f64,
}

impl Region {
    fn normal(&self) -> Vector3 {
        self.normal_sum.normalize()
    }
    fn centre(&self) -> Point3 {
        Point3::from(self.centre_sum / self.area)
    }
    fn add(&mut self, k: usize, s: &SurfaceSample) {
        self.members.push(k);
        self.normal_sum += s.normal * s.area_m2;
        self.centre_sum += s.position_m.coords * s.area_m2;
        self.area += s.area_m2;
    }
}

/// The patches of a sampled surface: regions grown from each unclaimed
/// sample in order over its neighbours (breadth first), each kept if large
/// enough and turned into the rectangle that bounds its samples in its own
/// plane, rows along its longer axis.
pub fn surface_patches(samples: &[SurfaceSample], settings: &PatchSettings) -> Vec<Patch> {
    let thinned = thin(samples, settings.neighbour_m / THIN_CELLS_PER_NEIGHBOUR);
    let samples = thinned.as_slice();
    if samples.is_empty() {
        return Vec::new();
    }
    let positions: Vec<[f64; 3]> = samples
        .iter()
        .map(|s| [s.position_m.x, s.position_m.y, s.position_m.z])
        .collect();
    let tree: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(&positions);
    let r2 = settings.neighbour_m * settings.neighbour_m;
    let cos_max = settings.max_angle_rad.cos();
    let mut claimed = vec![false; samples.len()];
    let mut patches = Vec::new();
    for seed in 0..samples.len() {
        if claimed[seed] {
            continue;
        }
        claimed[seed] = true;
        let mut region = Region {
            members: Vec::new(),
            normal_sum: Vector3::zeros(),
            centre_sum: Vector3::zeros(),
            area: 0.0,
        };
        region.add(seed, &samples[seed]);
        let mut next = 0;
        while next < region.members.len() {
            let k = region.members[next];
            next += 1;
            let mut near: Vec<usize> = tree
                .within_unsorted::<SquaredEuclidean>(&positions[k], r2)
                .into_iter()
                .map(|n| n.item as usize)
                .collect();
            near.sort_unstable();
            let (n, c) = (region.normal(), region.centre());
            for q in near {
                let s = &samples[q];
                if claimed[q]
                    || s.normal.dot(&n) < cos_max
                    || (s.position_m - c).dot(&n).abs() > settings.max_offset_m
                {
                    continue;
                }
                claimed[q] = true;
                region.add(q, s);
            }
        }
        if region.area >= settings.min_area_m2 {
            patches.push(rectangle(samples, &region));
        }
    }
    patches
}

/// Samples are thinned to one per cell of `neighbour_m` / this (and per
/// normal bucket) before regions grow: a region's growth visits each
/// sample's neighbours, so a surface sampled far finer than its patches
/// need (a 10⁶-triangle scan gives one sample per triangle) would cost
/// samples × neighbours. At the defaults: 1 cm cells, at most ~80
/// neighbours a sample.
const THIN_CELLS_PER_NEIGHBOUR: f64 = 5.0;

/// `samples` merged per cell of `cell_m` and normal bucket (each normal
/// component rounded to the nearest half, buckets about 30° wide): one
/// sample at the members' area-weighted mean position and normal, with
/// their summed area, in the order of each cell's first member
/// (deterministic; the area is kept). Samples coarser than the cells pass
/// through one by one.
fn thin(samples: &[SurfaceSample], cell_m: f64) -> Vec<SurfaceSample> {
    let mut index: std::collections::HashMap<[i64; 6], usize> = std::collections::HashMap::new();
    let mut sums: Vec<Sums> = Vec::new();
    for s in samples {
        let c = s.position_m.coords / cell_m;
        let n = s.normal * 2.0;
        let key = [
            c.x.floor() as i64,
            c.y.floor() as i64,
            c.z.floor() as i64,
            n.x.round() as i64,
            n.y.round() as i64,
            n.z.round() as i64,
        ];
        let k = *index.entry(key).or_insert_with(|| {
            sums.push(Sums::default());
            sums.len() - 1
        });
        sums[k].add(s);
    }
    sums.into_iter().filter_map(|m| m.sample()).collect()
}

/// The running sums of one thinning cell: area-weighted, and plain for a
/// cell whose samples carry no area.
#[derive(Default)]
struct Sums {
    weighted: (Vector3, Vector3),
    plain: (Vector3, Vector3),
    area_m2: f64,
    count: usize,
}

impl Sums {
    fn add(&mut self, s: &SurfaceSample) {
        self.weighted.0 += s.position_m.coords * s.area_m2;
        self.weighted.1 += s.normal * s.area_m2;
        self.plain.0 += s.position_m.coords;
        self.plain.1 += s.normal;
        self.area_m2 += s.area_m2;
        self.count += 1;
    }
    /// The merged sample (none where the normals cancel out).
    fn sample(self) -> Option<SurfaceSample> {
        let (position, normal) = if self.area_m2 > 0.0 {
            (self.weighted.0 / self.area_m2, self.weighted.1)
        } else {
            (self.plain.0 / self.count.max(1) as f64, self.plain.1)
        };
        let length = normal.norm();
        (length > 0.0).then(|| SurfaceSample {
            position_m: Point3::from(position),
            normal: normal / length,
            area_m2: self.area_m2,
        })
    }
}

/// The rectangle of a region in its plane: the principal axes of its
/// samples, the extent along each (plus half a sample spacing each side).
fn rectangle(samples: &[SurfaceSample], region: &Region) -> Patch {
    let n = region.normal();
    let c = region.centre();
    // any two axes in the plane, then the 2×2 covariance's eigenvectors
    let a = uvbot_core::any_orthogonal(&n);
    let b = n.cross(&a);
    let (mut saa, mut sab, mut sbb) = (0.0, 0.0, 0.0);
    for &k in &region.members {
        let d = samples[k].position_m - c;
        let (x, y) = (d.dot(&a), d.dot(&b));
        let w = samples[k].area_m2;
        saa += w * x * x;
        sab += w * x * y;
        sbb += w * y * y;
    }
    let theta = 0.5 * (2.0 * sab).atan2(saa - sbb);
    let u = a * theta.cos() + b * theta.sin();
    let v = n.cross(&u);
    let (mut u0, mut u1, mut v0, mut v1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &k in &region.members {
        let d = samples[k].position_m - c;
        u0 = u0.min(d.dot(&u));
        u1 = u1.max(d.dot(&u));
        v0 = v0.min(d.dot(&v));
        v1 = v1.max(d.dot(&v));
    }
    // samples are cell centres: the surface reaches about half a cell beyond
    let pad = 0.5 * (region.area / region.members.len() as f64).sqrt();
    let (len_u, len_v) = (u1 - u0 + 2.0 * pad, v1 - v0 + 2.0 * pad);
    let centre = c + u * (0.5 * (u0 + u1)) + v * (0.5 * (v0 + v1));
    if len_u >= len_v {
        Patch {
            center: centre,
            normal: n,
            u,
            v,
            len_u_m: len_u,
            len_v_m: len_v,
        }
    } else {
        Patch {
            center: centre,
            normal: n,
            u: v,
            v: -u,
            len_u_m: len_v,
            len_v_m: len_u,
        }
    }
}
