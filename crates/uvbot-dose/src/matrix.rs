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

impl DoseMatrix {
    /// This matrix with the columns of `emitters` after its own, each row
    /// keeping the new entries at or above its drop threshold (the row's
    /// own, unchanged): the same entries a full assembly would keep against
    /// that threshold. Pairs whose unshadowed value is under it cast no ray.
    pub fn with_columns(
        &self,
        points: &[Point3],
        normals: &[UnitVector3],
        emitters: &[Emitter],
        world: &dyn LineOfSight,
        settings: &DoseMatrixSettings,
    ) -> Result<DoseMatrix, DoseError> {
        settings.validate()?;
        if points.len() != self.rows || normals.len() != self.rows {
            return Err(DoseError::Mismatch {
                points: points.len(),
                normals: normals.len(),
            });
        }
        let placed: Vec<PlacedEmitter> = emitters.par_iter().map(Emitter::placed).collect();
        let base = self.cols as u32;
        let extra: Vec<Vec<(u32, f64)>> = (0..self.rows)
            .into_par_iter()
            .map(|i| {
                let (p, n) = (&points[i], &normals[i]);
                let floor = self.drop_below_w_per_m2[i];
                let mut occluders = Vec::new();
                if settings.occlusion {
                    world.occluders_in_front(p, n, &mut occluders);
                }
                let (mut stats, mut seen) = (AssemblyStats::default(), Vec::new());
                placed
                    .iter()
                    .enumerate()
                    .filter_map(|(j, e)| {
                        let v = e.mean_irradiance(p, n);
                        if v <= 0.0 || v < floor {
                            return None;
                        }
                        let v = if settings.occlusion {
                            occluded_mean(
                                (p, n),
                                e,
                                v,
                                (world, &occluders),
                                settings,
                                &mut stats,
                                &mut seen,
                            )
                        } else {
                            v
                        };
                        (v > 0.0 && v >= floor).then_some((base + j as u32, v))
                    })
                    .collect()
            })
            .collect();
        let mut m = DoseMatrix {
            rows: self.rows,
            cols: self.cols + emitters.len(),
            row_start: Vec::with_capacity(self.rows + 1),
            col: Vec::with_capacity(self.col.len()),
            value_w_per_m2: Vec::with_capacity(self.col.len()),
            drop_below_w_per_m2: self.drop_below_w_per_m2.clone(),
        };
        m.row_start.push(0);
        for (i, new) in extra.into_iter().enumerate() {
            let r = self.row_start[i]..self.row_start[i + 1];
            m.col.extend_from_slice(&self.col[r.clone()]);
            m.value_w_per_m2.extend_from_slice(&self.value_w_per_m2[r]);
            for (c, v) in new {
                if !v.is_finite() {
                    return Err(DoseError::PointOnTube {
                        emitter: (c - base) as usize,
                    });
                }
                m.col.push(c);
                m.value_w_per_m2.push(v);
            }
            m.row_start.push(m.col.len());
        }
        Ok(m)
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
mod tests;
