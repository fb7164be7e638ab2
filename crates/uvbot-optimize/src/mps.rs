//! Free-format MPS export of the dwell-time LP, so it can be re-solved by
//! other solvers (HiGHS, GLPK, CPLEX read it).

use std::io::Write;

use crate::DwellProblem;

/// Writes the LP that [`crate::solve`] solves, `min c·x  s.t.  A x ≥ b,
/// couplings, lb ≤ x ≤ ub`, in free MPS: every dose row except the
/// `unreachable_rows` (those no column can bring to target; the solve
/// leaves them out and reports them apart, and a header comment says so).
/// Its optimum is the solution's `total_s`. Rows with no entry and zero
/// target are left out too (always met); dose rows are named `P<i>` by
/// their point's index, coupling rows `L<k>`, columns `S<j>`.
pub fn write_mps(
    problem: &DwellProblem,
    name: &str,
    unreachable_rows: &[usize],
    out: &mut dyn Write,
) -> std::io::Result<()> {
    let m = problem.matrix;
    let mut keep: Vec<bool> = (0..m.rows)
        .map(|i| m.row_start[i] < m.row_start[i + 1])
        .collect();
    for &i in unreachable_rows {
        keep[i] = false;
    }
    let kept = keep.iter().filter(|&&k| k).count();
    writeln!(
        out,
        "* uvbot dwell-time LP: minimise the total time (s) so that every"
    )?;
    writeln!(
        out,
        "* kept point gets its dose target (J/m^2); matrix entries in W/m^2."
    )?;
    writeln!(
        out,
        "* {} of {} points are rows P<i>; {} unreachable points (that the plan's arm stops cannot bring",
        kept,
        m.rows,
        unreachable_rows.len()
    )?;
    writeln!(
        out,
        "* to target, even at every upper bound) are left out, as uvbot's solve"
    )?;
    writeln!(
        out,
        "* leaves them out; points with no entry and no target are always met."
    )?;
    if problem.shortfall_price.iter().any(|p| p.is_finite()) {
        writeln!(
            out,
            "* Soft targets: U<i> is point i's shortfall (J/m^2), priced in TIME (s per J/m^2)."
        )?;
    }
    writeln!(out, "NAME {name}")?;
    writeln!(out, "ROWS")?;
    writeln!(out, " N TIME")?;
    for i in (0..m.rows).filter(|&i| keep[i]) {
        writeln!(out, " G P{i}")?;
    }
    for k in 0..problem.couplings.len() {
        writeln!(out, " G L{k}")?;
    }
    for (k, c) in problem.couplings.iter().enumerate() {
        if c.cap_s.is_some() {
            writeln!(out, " G C{k}")?;
        }
    }
    // columns: gather the transpose
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m.cols];
    for i in (0..m.rows).filter(|&i| keep[i]) {
        for (j, v) in m.row(i) {
            cols[j].push((i, v));
        }
    }
    // link rows by number: coupling k is row k, its cap row n + k
    let nc = problem.couplings.len();
    let mut links: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m.cols];
    for (k, c) in problem.couplings.iter().enumerate() {
        links[c.total].push((k, 1.0));
        for &(j, w) in &c.parts {
            links[j].push((k, -w));
        }
        if c.cap_s.is_some() {
            links[c.total].push((nc + k, -1.0));
            for &(j, w) in &c.parts {
                links[j].push((nc + k, w));
            }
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
            if row < nc {
                writeln!(out, " S{j} L{row} {v:e}")?;
            } else {
                writeln!(out, " S{j} C{} {v:e}", row - nc)?;
            }
            k += 1;
        }
    }
    // a soft target's shortfall U<i> ≥ 0 (MPS's default bounds), at its price
    for i in (0..m.rows).filter(|&i| keep[i] && problem.price_of(i).is_finite()) {
        writeln!(out, " U{i} TIME {:e}", problem.price_of(i))?;
        writeln!(out, " U{i} P{i} 1")?;
    }
    writeln!(out, "RHS")?;
    for i in (0..m.rows).filter(|&i| keep[i]) {
        let t = problem.target_j_per_m2[i];
        if t != 0.0 {
            writeln!(out, " RHS P{i} {t:e}")?;
        }
    }
    for (k, c) in problem.couplings.iter().enumerate() {
        if let Some(cap) = c.cap_s {
            writeln!(out, " RHS C{k} {:e}", -cap)?;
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

/// A linear program as read from a free-MPS file: `min c·x` subject to
/// each row's `sense` against its right-hand side and `lower ≤ x ≤ upper`.
#[derive(Debug, Clone, Default)]
pub struct MpsProgram {
    /// Column names, in the order first met.
    pub columns: Vec<String>,
    /// Objective coefficient of each column.
    pub objective: Vec<f64>,
    /// Constraint rows (the objective row excluded).
    pub rows: Vec<MpsRow>,
    /// Lower bound of each column (MPS default 0).
    pub lower: Vec<f64>,
    /// Upper bound of each column (default `∞`).
    pub upper: Vec<f64>,
}

/// One constraint row of an [`MpsProgram`].
#[derive(Debug, Clone)]
pub struct MpsRow {
    /// Its name.
    pub name: String,
    /// `'G'` (≥), `'L'` (≤) or `'E'` (=).
    pub sense: char,
    /// `(column, coefficient)` entries.
    pub entries: Vec<(usize, f64)>,
    /// Right-hand side (default 0).
    pub rhs: f64,
}

/// Reads a free-MPS LP (sections ROWS, COLUMNS, RHS, BOUNDS with LO, UP, FX,
/// FR, MI, PL; `*` comments), written by uvbot or by another tool, so an
/// exported LP can be re-solved independently. Errors name the line.
pub fn read_mps(text: &str) -> Result<MpsProgram, String> {
    use std::collections::HashMap;
    let mut lp = MpsProgram::default();
    let mut objective_row: Option<String> = None;
    let mut row_index: HashMap<String, usize> = HashMap::new();
    let mut col_index: HashMap<String, usize> = HashMap::new();
    let mut section = "";
    for (n, line) in text.lines().enumerate() {
        let at = |msg: &str| format!("line {}: {msg}: `{line}`", n + 1);
        if line.starts_with('*') || line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if !line.starts_with(' ') && !line.starts_with('\t') {
            section = f[0];
            if section == "ENDATA" {
                break;
            }
            continue;
        }
        let num = |s: &str| s.parse::<f64>().map_err(|_| at("not a number"));
        match section {
            "ROWS" => {
                let [sense, name] = f[..] else {
                    return Err(at("expected `<N|G|L|E> <row>`"));
                };
                match sense {
                    "N" if objective_row.is_none() => objective_row = Some(name.to_string()),
                    "N" => {}
                    "G" | "L" | "E" => {
                        row_index.insert(name.to_string(), lp.rows.len());
                        lp.rows.push(MpsRow {
                            name: name.to_string(),
                            sense: sense.chars().next().unwrap_or('G'),
                            entries: Vec::new(),
                            rhs: 0.0,
                        });
                    }
                    _ => return Err(at("unknown row sense")),
                }
            }
            "COLUMNS" => {
                if f.len() < 3 || f.len().is_multiple_of(2) {
                    return Err(at("expected `<column> <row> <value> [<row> <value>]`"));
                }
                let j = *col_index.entry(f[0].to_string()).or_insert_with(|| {
                    lp.columns.push(f[0].to_string());
                    lp.objective.push(0.0);
                    lp.lower.push(0.0);
                    lp.upper.push(f64::INFINITY);
                    lp.columns.len() - 1
                });
                for pair in f[1..].chunks(2) {
                    let v = num(pair[1])?;
                    if objective_row.as_deref() == Some(pair[0]) {
                        lp.objective[j] += v;
                    } else if let Some(&r) = row_index.get(pair[0]) {
                        lp.rows[r].entries.push((j, v));
                    } else {
                        return Err(at("unknown row"));
                    }
                }
            }
            "RHS" => {
                if f.len() < 3 || f.len().is_multiple_of(2) {
                    return Err(at("expected `<set> <row> <value> [<row> <value>]`"));
                }
                for pair in f[1..].chunks(2) {
                    let v = num(pair[1])?;
                    match row_index.get(pair[0]) {
                        Some(&r) => lp.rows[r].rhs = v,
                        None if objective_row.as_deref() == Some(pair[0]) => {}
                        None => return Err(at("unknown row")),
                    }
                }
            }
            "BOUNDS" => {
                let (kind, col, value) = match f[..] {
                    [k, _, c, v] => (k, c, Some(num(v)?)),
                    [k, _, c] => (k, c, None),
                    _ => return Err(at("expected `<kind> <set> <column> [<value>]`")),
                };
                let &j = col_index.get(col).ok_or_else(|| at("unknown column"))?;
                let need = || value.ok_or_else(|| at("bound needs a value"));
                match kind {
                    "LO" => lp.lower[j] = need()?,
                    "UP" => lp.upper[j] = need()?,
                    "FX" => {
                        lp.lower[j] = need()?;
                        lp.upper[j] = lp.lower[j];
                    }
                    "FR" => {
                        lp.lower[j] = f64::NEG_INFINITY;
                        lp.upper[j] = f64::INFINITY;
                    }
                    "MI" => lp.lower[j] = f64::NEG_INFINITY,
                    "PL" => lp.upper[j] = f64::INFINITY,
                    _ => return Err(at("unknown bound kind")),
                }
            }
            _ => return Err(at("data outside a section")),
        }
    }
    Ok(lp)
}

/// Solves an [`MpsProgram`] as it stands, by one plain clarabel
/// interior-point solve: no screening, no constraint generation, no repair
/// of the solution. A second opinion on an exported LP; returns the optimum
/// `c·x` and `x`.
pub fn solve_program(lp: &MpsProgram) -> Result<(f64, Vec<f64>), String> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
    };
    let n = lp.columns.len();
    // equality rows first (zero cone), then every inequality as a ≤ row
    let mut rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    for r in lp.rows.iter().filter(|r| r.sense == 'E') {
        rows.push((r.entries.clone(), r.rhs));
    }
    let equalities = rows.len();
    for r in lp.rows.iter().filter(|r| r.sense != 'E') {
        let sign = if r.sense == 'G' { -1.0 } else { 1.0 };
        rows.push((
            r.entries.iter().map(|&(j, v)| (j, sign * v)).collect(),
            sign * r.rhs,
        ));
    }
    for j in 0..n {
        if lp.lower[j].is_finite() {
            rows.push((vec![(j, -1.0)], -lp.lower[j]));
        }
        if lp.upper[j].is_finite() {
            rows.push((vec![(j, 1.0)], lp.upper[j]));
        }
    }
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for (i, (entries, _)) in rows.iter().enumerate() {
        for &(j, v) in entries {
            cols[j].push((i, v));
        }
    }
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for c in &mut cols {
        c.sort_by_key(|e| e.0);
        for &(i, v) in c.iter() {
            rowval.push(i);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(rows.len(), n, colptr, rowval, nzval);
    let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let p = CscMatrix::<f64>::zeros((n, n));
    let mut cones = Vec::new();
    if equalities > 0 {
        cones.push(ZeroConeT(equalities));
    }
    cones.push(NonnegativeConeT(rows.len() - equalities));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-9)
        .tol_gap_rel(1e-9)
        .tol_feas(1e-9)
        .max_iter(500)
        .build()
        .map_err(|e| format!("{e:?}"))?;
    let mut solver = DefaultSolver::new(&p, &lp.objective, &a, &b, &cones, settings)
        .map_err(|e| format!("{e:?}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = solver.solution.x.clone();
            let obj = x.iter().zip(&lp.objective).map(|(x, c)| x * c).sum();
            Ok((obj, x))
        }
        s => Err(format!("{s:?}")),
    }
}
