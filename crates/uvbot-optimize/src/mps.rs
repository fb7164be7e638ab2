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
    let w = MpsWriter { problem, keep };
    w.header(unreachable_rows.len(), out)?;
    writeln!(out, "NAME {name}")?;
    w.rows(out)?;
    w.columns(out)?;
    w.rhs(out)?;
    w.bounds(out)?;
    writeln!(out, "ENDATA")?;
    Ok(())
}

/// The LP being written and which of its dose rows are kept.
struct MpsWriter<'a> {
    problem: &'a DwellProblem<'a>,
    keep: Vec<bool>,
}

impl MpsWriter<'_> {
    /// The kept dose rows' indices.
    fn kept(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.keep.len()).filter(|&i| self.keep[i])
    }

    /// The comment saying what the file holds and what was left out.
    fn header(&self, unreachable: usize, out: &mut dyn Write) -> std::io::Result<()> {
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
            self.kept().count(),
            self.problem.matrix.rows,
            unreachable
        )?;
        writeln!(
            out,
            "* to target, even at every upper bound) are left out, as uvbot's solve"
        )?;
        writeln!(
            out,
            "* leaves them out; points with no entry and no target are always met."
        )?;
        if self.problem.shortfall_price.iter().any(|p| p.is_finite()) {
            writeln!(
                out,
                "* Soft targets: U<i> is point i's shortfall (J/m^2), priced in TIME (s per J/m^2)."
            )?;
        }
        Ok(())
    }

    /// ROWS: the objective, the kept dose rows, the couplings and their caps.
    fn rows(&self, out: &mut dyn Write) -> std::io::Result<()> {
        writeln!(out, "ROWS")?;
        writeln!(out, " N TIME")?;
        for i in self.kept() {
            writeln!(out, " G P{i}")?;
        }
        let couplings = &self.problem.couplings;
        for k in 0..couplings.len() {
            writeln!(out, " G L{k}")?;
        }
        for (k, c) in couplings.iter().enumerate() {
            if c.cap_s.is_some() {
                writeln!(out, " G C{k}")?;
            }
        }
        Ok(())
    }

    /// Each column's coupling entries, by row: coupling `k` is row `k`, its
    /// cap row `n + k` (`n` couplings).
    fn links(&self) -> Vec<Vec<(usize, f64)>> {
        let couplings = &self.problem.couplings;
        let nc = couplings.len();
        let mut links: Vec<Vec<(usize, f64)>> = vec![Vec::new(); self.problem.matrix.cols];
        for (k, c) in couplings.iter().enumerate() {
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
        links
    }

    /// COLUMNS: each dwell column's cost, dose entries and coupling
    /// entries; then the soft targets' shortfall columns.
    fn columns(&self, out: &mut dyn Write) -> std::io::Result<()> {
        let (problem, m) = (self.problem, self.problem.matrix);
        // the transpose of the kept rows
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m.cols];
        for i in self.kept() {
            for (j, v) in m.row(i) {
                cols[j].push((i, v));
            }
        }
        let links = self.links();
        writeln!(out, "COLUMNS")?;
        for (j, c) in cols.iter().enumerate() {
            let cost = problem.cost_of(j);
            if cost != 0.0 {
                writeln!(out, " S{j} TIME {cost:e}")?;
            }
            for &(i, v) in c {
                writeln!(out, " S{j} P{i} {v:e}")?;
            }
            self.link_entries(j, &links[j], out)?;
        }
        // a soft target's shortfall U<i> ≥ 0 (MPS's default bounds), at its price
        for i in self.kept().filter(|&i| problem.price_of(i).is_finite()) {
            writeln!(out, " U{i} TIME {:e}", problem.price_of(i))?;
            writeln!(out, " U{i} P{i} 1")?;
        }
        Ok(())
    }

    /// Column `j`'s coupling entries (a column may appear twice in one
    /// coupling: its entries summed).
    fn link_entries(
        &self,
        j: usize,
        links: &[(usize, f64)],
        out: &mut dyn Write,
    ) -> std::io::Result<()> {
        let nc = self.problem.couplings.len();
        let mut l = links.to_vec();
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
        Ok(())
    }

    /// RHS: the dose targets and the caps.
    fn rhs(&self, out: &mut dyn Write) -> std::io::Result<()> {
        writeln!(out, "RHS")?;
        for i in self.kept() {
            let t = self.problem.target_j_per_m2[i];
            if t != 0.0 {
                writeln!(out, " RHS P{i} {t:e}")?;
            }
        }
        for (k, c) in self.problem.couplings.iter().enumerate() {
            if let Some(cap) = c.cap_s {
                writeln!(out, " RHS C{k} {:e}", -cap)?;
            }
        }
        Ok(())
    }

    /// BOUNDS: each dwell's lower and (finite) upper bound.
    fn bounds(&self, out: &mut dyn Write) -> std::io::Result<()> {
        writeln!(out, "BOUNDS")?;
        let p = self.problem;
        for (j, lb) in p.lower_bound_s.iter().enumerate() {
            writeln!(out, " LO BND S{j} {lb:e}")?;
            let ub = p.upper_bound_s[j];
            if ub.is_finite() {
                writeln!(out, " UP BND S{j} {ub:e}")?;
            }
        }
        Ok(())
    }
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
    let mut r = MpsReader::default();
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
        match section {
            "ROWS" => r.row(&f, &at)?,
            "COLUMNS" => r.column(&f, &at)?,
            "RHS" => r.rhs(&f, &at)?,
            "BOUNDS" => r.bound(&f, &at)?,
            _ => return Err(at("data outside a section")),
        }
    }
    Ok(r.lp)
}

/// The program read so far, with its rows and columns by name.
#[derive(Default)]
struct MpsReader {
    lp: MpsProgram,
    objective_row: Option<String>,
    row_index: std::collections::HashMap<String, usize>,
    col_index: std::collections::HashMap<String, usize>,
}

/// A line's error message, with its number and text.
type At<'a> = dyn Fn(&str) -> String + 'a;

/// A field as a number.
fn number(s: &str, at: &At) -> Result<f64, String> {
    s.parse::<f64>().map_err(|_| at("not a number"))
}

impl MpsReader {
    /// A ROWS line: `<N|G|L|E> <row>` (the first N row is the objective).
    fn row(&mut self, f: &[&str], at: &At) -> Result<(), String> {
        let [sense, name] = f[..] else {
            return Err(at("expected `<N|G|L|E> <row>`"));
        };
        match sense {
            "N" if self.objective_row.is_none() => self.objective_row = Some(name.to_string()),
            "N" => {}
            "G" | "L" | "E" => {
                self.row_index.insert(name.to_string(), self.lp.rows.len());
                self.lp.rows.push(MpsRow {
                    name: name.to_string(),
                    sense: sense.chars().next().unwrap_or('G'),
                    entries: Vec::new(),
                    rhs: 0.0,
                });
            }
            _ => return Err(at("unknown row sense")),
        }
        Ok(())
    }

    /// A COLUMNS line: `<column> <row> <value> [<row> <value>]`.
    fn column(&mut self, f: &[&str], at: &At) -> Result<(), String> {
        if f.len() < 3 || f.len().is_multiple_of(2) {
            return Err(at("expected `<column> <row> <value> [<row> <value>]`"));
        }
        let lp = &mut self.lp;
        let j = *self.col_index.entry(f[0].to_string()).or_insert_with(|| {
            lp.columns.push(f[0].to_string());
            lp.objective.push(0.0);
            lp.lower.push(0.0);
            lp.upper.push(f64::INFINITY);
            lp.columns.len() - 1
        });
        for pair in f[1..].chunks(2) {
            let v = number(pair[1], at)?;
            if self.objective_row.as_deref() == Some(pair[0]) {
                lp.objective[j] += v;
            } else if let Some(&r) = self.row_index.get(pair[0]) {
                lp.rows[r].entries.push((j, v));
            } else {
                return Err(at("unknown row"));
            }
        }
        Ok(())
    }

    /// An RHS line: `<set> <row> <value> [<row> <value>]`.
    fn rhs(&mut self, f: &[&str], at: &At) -> Result<(), String> {
        if f.len() < 3 || f.len().is_multiple_of(2) {
            return Err(at("expected `<set> <row> <value> [<row> <value>]`"));
        }
        for pair in f[1..].chunks(2) {
            let v = number(pair[1], at)?;
            match self.row_index.get(pair[0]) {
                Some(&r) => self.lp.rows[r].rhs = v,
                None if self.objective_row.as_deref() == Some(pair[0]) => {}
                None => return Err(at("unknown row")),
            }
        }
        Ok(())
    }

    /// A BOUNDS line: `<kind> <set> <column> [<value>]`.
    fn bound(&mut self, f: &[&str], at: &At) -> Result<(), String> {
        let (kind, col, value) = match f[..] {
            [k, _, c, v] => (k, c, Some(number(v, at)?)),
            [k, _, c] => (k, c, None),
            _ => return Err(at("expected `<kind> <set> <column> [<value>]`")),
        };
        let &j = self
            .col_index
            .get(col)
            .ok_or_else(|| at("unknown column"))?;
        let need = || value.ok_or_else(|| at("bound needs a value"));
        let lp = &mut self.lp;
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
        Ok(())
    }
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
