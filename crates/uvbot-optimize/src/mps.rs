//! Free-format MPS export of the dwell-time LP, so it can be re-solved by
//! other solvers (HiGHS, GLPK, CPLEX read it).

use std::io::Write;

use crate::DwellProblem;

/// Writes `min c·x  s.t.  A x ≥ b, couplings, lb ≤ x ≤ ub` in free MPS.
/// Rows with no entry are left out; dose rows are named `P<i>`, coupling
/// rows `L<k>`, columns `S<j>`.
pub fn write_mps(problem: &DwellProblem, name: &str, out: &mut dyn Write) -> std::io::Result<()> {
    let m = problem.matrix;
    writeln!(out, "NAME {name}")?;
    writeln!(out, "ROWS")?;
    writeln!(out, " N TIME")?;
    let keep: Vec<bool> = (0..m.rows)
        .map(|i| m.row_start[i] < m.row_start[i + 1])
        .collect();
    for i in (0..m.rows).filter(|&i| keep[i]) {
        writeln!(out, " G P{i}")?;
    }
    for k in 0..problem.couplings.len() {
        writeln!(out, " G L{k}")?;
    }
    // columns: gather the transpose
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m.cols];
    for i in (0..m.rows).filter(|&i| keep[i]) {
        for (j, v) in m.row(i) {
            cols[j].push((i, v));
        }
    }
    let mut links: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m.cols];
    for (k, c) in problem.couplings.iter().enumerate() {
        links[c.total].push((k, 1.0));
        for &(j, w) in &c.parts {
            links[j].push((k, -w));
        }
    }
    writeln!(out, "COLUMNS")?;
    for (j, c) in cols.iter().enumerate() {
        let cost = problem.cost_of(j);
        if cost != 0.0 {
            writeln!(out, " S{j} TIME {cost:e}")?;
        }
        for &(i, v) in c {
            writeln!(out, " S{j} P{i} {v:e}")?;
        }
        // a column may appear twice in one coupling: sum its entries
        let mut l = links[j].clone();
        l.sort_by_key(|e| e.0);
        let mut k = 0;
        while k < l.len() {
            let (row, mut v) = l[k];
            while k + 1 < l.len() && l[k + 1].0 == row {
                k += 1;
                v += l[k].1;
            }
            writeln!(out, " S{j} L{row} {v:e}")?;
            k += 1;
        }
    }
    writeln!(out, "RHS")?;
    for i in (0..m.rows).filter(|&i| keep[i]) {
        let t = problem.target_j_per_m2[i];
        if t != 0.0 {
            writeln!(out, " RHS P{i} {t:e}")?;
        }
    }
    writeln!(out, "BOUNDS")?;
    for (j, lb) in problem.lower_bound_s.iter().enumerate() {
        writeln!(out, " LO BND S{j} {lb:e}")?;
        let ub = problem.upper_bound_s[j];
        if ub.is_finite() {
            writeln!(out, " UP BND S{j} {ub:e}")?;
        }
    }
    writeln!(out, "ENDATA")?;
    Ok(())
}
