//! The dose matrix: mean irradiance of every emitter (path segment or
//! standing stop) on every surface point, with occlusion, stored sparse.
//!
//! Entry `a[i][j]` is the mean irradiance (W/m²) of emitter `j` on point
//! `i`, so that the dose of point `i` is `Σ_j a[i][j]·Δt_j` (J/m²).
//!
//! **Sparsity.** Per row, entries below `relative_drop × (row maximum)` are
//! dropped. Dropping only lowers `A·Δt`, so a plan that meets its targets
//! on the sparse matrix meets them on the full one too; a point's planned
//! dose under-states its true dose by at most `relative_drop × row_max × ΣΔt`.
//!
//! **Occlusion.** For every kept pair, each tube (at the emitter's middle
//! pose) is cut into sub-segments; a ray from the point to the middle of
//! each sub-segment's front part decides whether that sub-segment is seen.
//! The irradiance is then the exact closed form over the seen sub-segments
//! only, averaged over the emitter's motion. Far tubes (farther than
//! `far_field_m`) get one ray each.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use uvbot_core::{boxes_meet, LineOfSight, Point3, UnitVector3};

use crate::{DoseError, Emitter, PlacedEmitter};

/// Settings of the dose-matrix assembly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DoseMatrixSettings {
    /// Drop entries below this fraction of the row's largest entry. Default 1e-3.
    pub relative_drop: f64,
    /// Sub-segments per tube for the shadow test near the point. Default 6.
    pub occlusion_subsegments: usize,
    /// Beyond this distance a tube gets a single shadow ray. Default 1.0 m.
    pub far_field_m: f64,
    /// Ray origins are lifted off the surface by this much, m. Default 1e-4.
    pub ray_offset_m: f64,
    /// Whether to cast shadow rays at all. Default true.
    pub occlusion: bool,
}

impl Default for DoseMatrixSettings {
    fn default() -> Self {
        DoseMatrixSettings {
            relative_drop: 1e-3,
            occlusion_subsegments: 6,
            far_field_m: 1.0,
            ray_offset_m: 1e-4,
            occlusion: true,
        }
    }
}

impl DoseMatrixSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), DoseError> {
        if !(0.0..1.0).contains(&self.relative_drop) {
            return Err(DoseError::Setting {
                field: "relative_drop",
                expected: "a number in [0, 1)",
                value: self.relative_drop,
            });
        }
        if self.occlusion_subsegments == 0 || self.occlusion_subsegments > 1000 {
            return Err(DoseError::Setting {
                field: "occlusion_subsegments",
                expected: "an integer in 1..=1000",
                value: self.occlusion_subsegments as f64,
            });
        }
        for (field, value) in [
            ("far_field_m", self.far_field_m),
            ("ray_offset_m", self.ray_offset_m),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(DoseError::Setting {
                    field,
                    expected: "a finite number ≥ 0",
                    value,
                });
            }
        }
        Ok(())
    }
}

/// Sparse row-major (CSR) matrix of mean irradiances, W/m².
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DoseMatrix {
    /// Number of rows (surface points).
    pub rows: usize,
    /// Number of columns (emitters).
    pub cols: usize,
    /// Row `i` occupies `row_start[i]..row_start[i+1]`.
    pub row_start: Vec<usize>,
    /// Column of each stored entry, increasing within a row.
    pub col: Vec<u32>,
    /// Value of each stored entry, W/m².
    pub value_w_per_m2: Vec<f64>,
    /// Each row's drop threshold at assembly, W/m²: every entry left out
    /// of the row was under it (`relative_drop` × the row's largest entry
    /// then). Kept as it was when columns are removed; 0 for a dense build.
    pub drop_below_w_per_m2: Vec<f64>,
}

/// Counters of an assembly, for benchmarks and reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct AssemblyStats {
    /// Point–emitter pairs evaluated by the closed form.
    pub pairs_evaluated: u64,
    /// Pairs that were shadow-tested.
    pub pairs_ray_tested: u64,
    /// Shadow rays cast.
    pub rays_cast: u64,
}

impl DoseMatrix {
    /// Entries of row `i` as `(column, W/m²)`.
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.row_start[i]..self.row_start[i + 1];
        self.col[r.clone()]
            .iter()
            .zip(&self.value_w_per_m2[r])
            .map(|(&c, &v)| (c as usize, v))
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.col.len()
    }

    /// `A·x`: the dose (J/m²) of every point for dwell times `x` (s).
    pub fn mul(&self, dwell_s: &[f64]) -> Vec<f64> {
        (0..self.rows)
            .into_par_iter()
            .map(|i| self.row(i).map(|(j, v)| v * dwell_s[j]).sum())
            .collect()
    }

    /// Builds a matrix from dense rows (tests, small cases).
    pub fn from_dense(rows: &[Vec<f64>]) -> Self {
        let cols = rows.first().map_or(0, Vec::len);
        let mut m = DoseMatrix {
            rows: rows.len(),
            cols,
            row_start: vec![0],
            col: vec![],
            value_w_per_m2: vec![],
            drop_below_w_per_m2: vec![0.0; rows.len()],
        };
        for r in rows {
            for (j, &v) in r.iter().enumerate() {
                if v != 0.0 {
                    m.col.push(j as u32);
                    m.value_w_per_m2.push(v);
                }
            }
            m.row_start.push(m.col.len());
        }
        m
    }

    /// The matrix of the columns `keep` (increasing), renumbered in that
    /// order; the kept entries are unchanged.
    pub fn select_columns(&self, keep: &[usize]) -> DoseMatrix {
        let mut new_index = vec![u32::MAX; self.cols];
        for (n, &j) in keep.iter().enumerate() {
            new_index[j] = n as u32;
        }
        let mut m = DoseMatrix {
            rows: self.rows,
            cols: keep.len(),
            row_start: Vec::with_capacity(self.rows + 1),
            col: Vec::new(),
            value_w_per_m2: Vec::new(),
            drop_below_w_per_m2: self.drop_below_w_per_m2.clone(),
        };
        m.row_start.push(0);
        for i in 0..self.rows {
            for (j, v) in self.row(i) {
                if new_index[j] != u32::MAX {
                    m.col.push(new_index[j]);
                    m.value_w_per_m2.push(v);
                }
            }
            m.row_start.push(m.col.len());
        }
        m
    }

    /// Assembles the matrix for points (with unit normals) and emitters.
    /// `progress` is called with the number of rows finished (from many threads).
    pub fn assemble(
        points: &[Point3],
        normals: &[UnitVector3],
        emitters: &[Emitter],
        world: &dyn LineOfSight,
        settings: &DoseMatrixSettings,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(DoseMatrix, AssemblyStats), DoseError> {
        Self::assemble_kept_against(
            points,
            normals,
            emitters,
            emitters.len(),
            world,
            settings,
            progress,
        )
    }

    /// As [`DoseMatrix::assemble`], with each row's drop threshold taken
    /// against its largest entry among the first `reference` emitters only
    /// (against the whole row where those have none). Columns past
    /// `reference` may then be removed ([`DoseMatrix::select_columns`])
    /// without re-assembly: every entry left out stays under `relative_drop`
    /// of the largest entry the row keeps.
    pub fn assemble_kept_against(
        points: &[Point3],
        normals: &[UnitVector3],
        emitters: &[Emitter],
        reference: usize,
        world: &dyn LineOfSight,
        settings: &DoseMatrixSettings,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(DoseMatrix, AssemblyStats), DoseError> {
        settings.validate()?;
        if points.len() != normals.len() {
            return Err(DoseError::Mismatch {
                points: points.len(),
                normals: normals.len(),
            });
        }
        if emitters.len() > u32::MAX as usize {
            return Err(DoseError::TooManyEmitters(emitters.len()));
        }
        let placed: Vec<PlacedEmitter> = emitters.par_iter().map(Emitter::placed).collect();
        let rows: Vec<AssembledRow> = points
            .par_iter()
            .zip(normals.par_iter())
            .map(|(p, n)| {
                let r = assemble_row(p, n, &placed, reference, world, settings);
                progress(1);
                r
            })
            .collect();
        let mut m = DoseMatrix {
            rows: points.len(),
            cols: emitters.len(),
            row_start: Vec::with_capacity(points.len() + 1),
            col: vec![],
            value_w_per_m2: vec![],
            drop_below_w_per_m2: Vec::with_capacity(points.len()),
        };
        let mut stats = AssemblyStats::default();
        m.row_start.push(0);
        for (row, drop_below, s) in rows {
            m.drop_below_w_per_m2.push(drop_below);
            for (c, v) in row {
                if !v.is_finite() {
                    return Err(DoseError::PointOnTube {
                        emitter: c as usize,
                    });
                }
                m.col.push(c);
                m.value_w_per_m2.push(v);
            }
            m.row_start.push(m.col.len());
            stats.pairs_evaluated += s.pairs_evaluated;
            stats.pairs_ray_tested += s.pairs_ray_tested;
            stats.rays_cast += s.rays_cast;
        }
        Ok((m, stats))
    }
}

/// The margin of a tube's ray fan's box against the occluders' boxes, m:
/// more than the rounding of the rays' ends (the sub-segments' midpoints).
const FAN_MARGIN_M: f64 = 1e-9;

/// One row's kept entries (column, W/m²), its drop threshold (W/m²) and counters.
type AssembledRow = (Vec<(u32, f64)>, f64, AssemblyStats);

fn assemble_row(
    p: &Point3,
    n: &UnitVector3,
    emitters: &[PlacedEmitter],
    reference: usize,
    world: &dyn LineOfSight,
    settings: &DoseMatrixSettings,
) -> AssembledRow {
    let mut stats = AssemblyStats::default();
    let mut candidates: Vec<(u32, f64)> = emitters
        .iter()
        .enumerate()
        .filter_map(|(j, e)| {
            let v = e.mean_irradiance(p, n);
            (v > 0.0).then_some((j as u32, v))
        })
        .collect();
    stats.pairs_evaluated = emitters.len() as u64;
    // Largest first: occlusion only lowers a value, so once the unoccluded value
    // falls below the threshold of the running maximum, so does everything after it.
    candidates.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut kept = Vec::new();
    let mut seen = Vec::new();
    let mut occluders = Vec::new();
    if settings.occlusion {
        world.occluders_in_front(p, n, &mut occluders);
    }
    // the largest kept entry among the reference emitters (it only grows)
    let mut row_max = 0.0f64;
    for (j, unoccluded) in candidates {
        if unoccluded < settings.relative_drop * row_max {
            break;
        }
        let value = if settings.occlusion {
            stats.pairs_ray_tested += 1;
            occluded_mean(
                (p, n),
                &emitters[j as usize],
                unoccluded,
                (world, &occluders),
                settings,
                &mut stats,
                &mut seen,
            )
        } else {
            unoccluded
        };
        if value > 0.0 {
            kept.push((j, value));
            if (j as usize) < reference {
                row_max = row_max.max(value);
            }
        }
    }
    if row_max == 0.0 {
        row_max = kept.iter().fold(0.0, |m: f64, &(_, v)| m.max(v));
    }
    let drop_below = settings.relative_drop * row_max;
    kept.retain(|&(_, v)| v >= drop_below);
    kept.sort_by_key(|&(j, _)| j);
    (kept, drop_below, stats)
}

/// Mean irradiance of one emitter with shadows. A tube whose rays all lie
/// in a box that meets none of the point's `occluders`
/// ([`LineOfSight::occluders_in_front`]) is seen whole, with no ray cast.
fn occluded_mean(
    (p, n): (&Point3, &UnitVector3),
    e: &PlacedEmitter,
    unoccluded: f64,
    (world, occluders): (&dyn LineOfSight, &[[Point3; 2]]),
    settings: &DoseMatrixSettings,
    stats: &mut AssemblyStats,
    seen: &mut Vec<(usize, f64, f64)>,
) -> f64 {
    let origin = p + n.into_inner() * settings.ray_offset_m;
    // the seen (tube, a, b) axis ranges, by tube, then along it (one buffer
    // per row, not a vector per tube and pair: those allocations were a
    // tenth of the assembly)
    seen.clear();
    let mut all_seen = true;
    for (t, tube) in e.mid.iter().enumerate() {
        let half = 0.5 * tube.length_m;
        let far = (tube.center_m - p).norm() > settings.far_field_m;
        let k = if far {
            1
        } else {
            settings.occlusion_subsegments
        };
        // every ray of this tube ends on the front part of its axis: the
        // rays lie in the triangle of the origin and that part's ends
        let fan_clear = tube
            .front_interval(p, n, -half, half)
            .is_some_and(|(lo, hi)| {
                let (a, b) = (tube.point_at(lo), tube.point_at(hi));
                let fan = [
                    Point3::from(origin.coords.inf(&a.coords).inf(&b.coords)),
                    Point3::from(origin.coords.sup(&a.coords).sup(&b.coords)),
                ];
                !occluders.iter().any(|o| boxes_meet(o, &fan, FAN_MARGIN_M))
            });
        for s in 0..k {
            let a = -half + tube.length_m * s as f64 / k as f64;
            let b = -half + tube.length_m * (s + 1) as f64 / k as f64;
            let Some((lo, hi)) = tube.front_interval(p, n, a, b) else {
                continue; // behind the plane: contributes nothing either way
            };
            if fan_clear {
                seen.push((t, a, b));
                continue;
            }
            stats.rays_cast += 1;
            if world.is_clear(&origin, &tube.point_at(0.5 * (lo + hi))) {
                seen.push((t, a, b));
            } else {
                all_seen = false;
            }
        }
    }
    if all_seen {
        return unoccluded;
    }
    e.nodes
        .iter()
        .map(|(w, tubes)| {
            // each tube's ranges summed, then the tubes: the same order of
            // additions as ever, so the same numbers to the bit
            let mut rest = &seen[..];
            w * tubes
                .iter()
                .enumerate()
                .map(|(t, tb)| {
                    let k = rest.iter().take_while(|r| r.0 == t).count();
                    let (mine, after) = rest.split_at(k);
                    rest = after;
                    mine.iter()
                        .map(|&(_, a, b)| tb.irradiance_exact_range(p, n, a, b))
                        .sum::<f64>()
                })
                .sum::<f64>()
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::DoseMatrix;
    use rand::{Rng, SeedableRng};

    #[test]
    fn columns_past_the_reference_drop_out_within_the_threshold() {
        // 200 points on the floor, 12 tubes standing above it at random:
        // the first 6 the reference. Any columns past the reference removed,
        // every entry of the full (no-drop) matrix the selection lacks is
        // under the drop threshold of the selection's own row maximum
        use crate::{DoseMatrixSettings, Emitter, Tube};
        use uvbot_core::{EmptyWorld, Isometry3, Point3, UnitVector3, Vector3};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let points: Vec<Point3> = (0..200)
            .map(|_| Point3::new(rng.random_range(0.0..6.0), rng.random_range(0.0..6.0), 0.0))
            .collect();
        let normals = vec![UnitVector3::new_normalize(Vector3::z()); points.len()];
        let emitters: Vec<Emitter> = (0..12)
            .map(|_| {
                let tube = Tube {
                    center_m: Point3::new(0.0, 0.0, 0.0),
                    axis: UnitVector3::new_normalize(Vector3::z()),
                    length_m: 0.4,
                    uvc_flux_w: 10.0,
                };
                let at = Vector3::new(rng.random_range(0.0..6.0), rng.random_range(0.0..6.0), 0.5);
                Emitter::standing(vec![tube], Isometry3::translation(at.x, at.y, at.z))
            })
            .collect();
        let s = DoseMatrixSettings {
            relative_drop: 0.05,
            occlusion: false,
            ..Default::default()
        };
        let none = DoseMatrixSettings {
            relative_drop: 0.0,
            ..s.clone()
        };
        let (full, _) =
            DoseMatrix::assemble(&points, &normals, &emitters, &EmptyWorld, &none, &|_| {})
                .unwrap();
        let (plain, _) =
            DoseMatrix::assemble(&points, &normals, &emitters, &EmptyWorld, &s, &|_| {}).unwrap();
        let all = DoseMatrix::assemble_kept_against(
            &points,
            &normals,
            &emitters,
            12,
            &EmptyWorld,
            &s,
            &|_| {},
        )
        .unwrap()
        .0;
        assert_eq!(all, plain);
        let (m, _) = DoseMatrix::assemble_kept_against(
            &points,
            &normals,
            &emitters,
            6,
            &EmptyWorld,
            &s,
            &|_| {},
        )
        .unwrap();
        let mut checked = 0;
        for round in 0..30 {
            let keep: Vec<usize> = (0..12)
                .filter(|&j| j < 6 || (round >> (j - 6)) & 1 == 1)
                .collect();
            let sel = m.select_columns(&keep);
            for i in 0..points.len() {
                let got: Vec<(usize, f64)> = sel.row(i).collect();
                let row_max = got.iter().map(|e| e.1).fold(0.0, f64::max);
                for (n, &j) in keep.iter().enumerate() {
                    let want = full.row(i).find(|e| e.0 == j).map_or(0.0, |e| e.1);
                    match got.iter().find(|e| e.0 == n) {
                        Some(&(_, v)) => assert!((v - want).abs() <= 1e-12 * want),
                        None => {
                            assert!(
                                want < s.relative_drop * row_max * (1.0 + 1e-12) || row_max == 0.0,
                                "row {i} column {j}: {want} left out of {row_max}"
                            );
                            checked += usize::from(want > 0.0);
                        }
                    }
                }
            }
        }
        assert!(checked > 100, "{checked} entries left out");
    }

    #[test]
    fn selected_columns_are_the_dense_matrix_columns() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..20 {
            let (rows, cols) = (rng.random_range(1..30), rng.random_range(1..30));
            let dense: Vec<Vec<f64>> = (0..rows)
                .map(|_| {
                    (0..cols)
                        .map(|_| {
                            if rng.random_bool(0.4) {
                                rng.random_range(0.1..5.0)
                            } else {
                                0.0
                            }
                        })
                        .collect()
                })
                .collect();
            let keep: Vec<usize> = (0..cols).filter(|_| rng.random_bool(0.6)).collect();
            let picked: Vec<Vec<f64>> = dense
                .iter()
                .map(|r| keep.iter().map(|&j| r[j]).collect())
                .collect();
            let got = DoseMatrix::from_dense(&dense).select_columns(&keep);
            let mut want = DoseMatrix::from_dense(&picked);
            // an all-zero selection has no columns to tell from_dense
            want.cols = keep.len();
            assert_eq!(got, want);
        }
    }
}
