//! The first working set of constraint generation, against a brute-force pick.

use super::*;

#[test]
fn the_first_working_set_is_the_hardest_rows_and_each_columns_hardest() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for case in 0..50 {
        let (m, n) = (rng.random_range(5..80), rng.random_range(2..20));
        let dense: Vec<Vec<f64>> = (0..m)
            .map(|_| {
                (0..n)
                    .map(|_| {
                        if rng.random_bool(0.4) {
                            rng.random_range(0.01..5.0)
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        let matrix = DoseMatrix::from_dense(&dense);
        let active: Vec<(usize, f64)> = (0..m)
            .filter(|i| dense[*i].iter().any(|v| *v > 0.0))
            .map(|i| (i, rng.random_range(1.0..300.0)))
            .collect();
        let settings = LpSettings {
            initial_rows: rng.random_range(0..6),
            spread_share: rng.random_range(0.0..1.0),
            ..LpSettings::default()
        };
        let got: std::collections::BTreeSet<usize> =
            crate::rows::first_working_set(&matrix, &active, &settings)
                .into_iter()
                .collect();
        // brute force: hardness by the dense rows, each column's rows by their argmax
        let hard = |k: usize| active[k].1 / dense[active[k].0].iter().sum::<f64>();
        let mut order: Vec<usize> = (0..active.len()).collect();
        order.sort_by(|&a, &b| hard(b).total_cmp(&hard(a)).then(a.cmp(&b)));
        let mut want: std::collections::BTreeSet<usize> =
            order.iter().take(settings.initial_rows).copied().collect();
        let argmax = |k: usize| {
            let row = &dense[active[k].0];
            (0..n).fold(0, |b, j| if row[j] > row[b] { j } else { b })
        };
        let mut per_column: Vec<usize> = (0..n)
            .filter_map(|j| order.iter().copied().find(|&k| argmax(k) == j))
            .collect();
        per_column.sort_by(|&a, &b| hard(b).total_cmp(&hard(a)).then(a.cmp(&b)));
        let keep = (per_column.len() as f64 * settings.spread_share).round() as usize;
        want.extend(&per_column[..keep]);
        assert_eq!(got, want, "case {case}");
    }
}
