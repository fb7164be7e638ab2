//! Tests of the dose matrix.
use super::DoseMatrix;
use rand::{Rng, SeedableRng};

/// A room with one opaque box in it.
struct BoxWorld([uvbot_core::Point3; 2]);

impl uvbot_core::LineOfSight for BoxWorld {
    fn is_clear(&self, from: &uvbot_core::Point3, to: &uvbot_core::Point3) -> bool {
        // the slab test on the open segment
        let (mut t0, mut t1) = (1e-9, 1.0 - 1e-9);
        for k in 0..3 {
            let d = to[k] - from[k];
            if d.abs() < 1e-15 {
                if from[k] < self.0[0][k] || from[k] > self.0[1][k] {
                    return true;
                }
                continue;
            }
            let (a, b) = ((self.0[0][k] - from[k]) / d, (self.0[1][k] - from[k]) / d);
            t0 = f64::max(t0, a.min(b));
            t1 = f64::min(t1, a.max(b));
        }
        t0 > t1
    }
}

#[test]
fn appended_columns_are_those_a_full_assembly_keeps_against_the_rows_thresholds() {
    // 300 points on the floor, 8 tubes standing and 8 moving above it,
    // a box casting shadows: the standing ones assembled, the moving
    // ones appended; each row keeps exactly the new entries of a full
    // no-drop assembly at or above its own threshold, to the bit
    use crate::{DoseMatrixSettings, Emitter, Tube};
    use uvbot_core::{Isometry3, Point3, UnitVector3, Vector3};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let points: Vec<Point3> = (0..300)
        .map(|_| Point3::new(rng.random_range(0.0..5.0), rng.random_range(0.0..5.0), 0.0))
        .collect();
    let normals = vec![UnitVector3::new_normalize(Vector3::z()); points.len()];
    let tube = Tube {
        center_m: Point3::origin(),
        axis: UnitVector3::new_normalize(Vector3::x()),
        length_m: 0.3,
        uvc_flux_w: 4.0,
    };
    let at = |rng: &mut rand_chacha::ChaCha8Rng| {
        Isometry3::translation(
            rng.random_range(0.0..5.0),
            rng.random_range(0.0..5.0),
            rng.random_range(0.2..1.0),
        )
    };
    let old: Vec<Emitter> = (0..8)
        .map(|_| Emitter::standing(vec![tube], at(&mut rng)))
        .collect();
    let new: Vec<Emitter> = (0..8)
        .map(|_| Emitter {
            tubes_in_body: vec![tube],
            world_from_body_start: at(&mut rng),
            world_from_body_end: at(&mut rng),
        })
        .collect();
    let world = BoxWorld([Point3::new(2.0, 2.0, 0.0), Point3::new(3.0, 3.0, 0.6)]);
    let s = DoseMatrixSettings {
        relative_drop: 0.02,
        ..Default::default()
    };
    let none = DoseMatrixSettings {
        relative_drop: 0.0,
        ..s.clone()
    };
    let (m, _) = DoseMatrix::assemble(&points, &normals, &old, &world, &s, &|_| {}).unwrap();
    let appended = m.with_columns(&points, &normals, &new, &world, &s).unwrap();
    let all: Vec<Emitter> = old.iter().chain(&new).cloned().collect();
    let (full, _) = DoseMatrix::assemble(&points, &normals, &all, &world, &none, &|_| {}).unwrap();
    assert_eq!(appended.cols, 16);
    let (mut kept, mut left) = (0, 0);
    for i in 0..points.len() {
        let got: Vec<(usize, f64)> = appended.row(i).collect();
        let own: Vec<(usize, f64)> = m.row(i).collect();
        assert_eq!(&got[..own.len()], &own[..], "row {i}: its own entries");
        let want: Vec<(usize, f64)> = full
            .row(i)
            .filter(|&(j, v)| j >= 8 && v >= m.drop_below_w_per_m2[i])
            .collect();
        assert_eq!(&got[own.len()..], &want[..], "row {i}: the new entries");
        kept += want.len();
        left += full.row(i).filter(|&(j, _)| j >= 8).count() - want.len();
    }
    assert!(
        kept > 300 && left >= 20,
        "{kept} kept, {left} under the thresholds"
    );
    // shadows were cast: the box darkens some new entries
    let (bare, _) = DoseMatrix::assemble(
        &points,
        &normals,
        &all,
        &uvbot_core::EmptyWorld,
        &none,
        &|_| {},
    )
    .unwrap();
    assert!(bare.nnz() > full.nnz() || bare.value_w_per_m2 != full.value_w_per_m2);
}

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
        DoseMatrix::assemble(&points, &normals, &emitters, &EmptyWorld, &none, &|_| {}).unwrap();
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
