//! `uvbot irradiance`: the exact model and Eq. 3 for tubes and points given in a CSV.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use uvbot_core::{irradiance_uw_per_cm2, Point3, UnitVector3, Vector3};
use uvbot_dose::Tube;

const COLUMNS: [&str; 14] = [
    "cx",
    "cy",
    "cz",
    "ax",
    "ay",
    "az",
    "length_m",
    "uvc_flux_w",
    "px",
    "py",
    "pz",
    "nx",
    "ny",
    "nz",
];

/// Reads the CSV, writes the results (to `output` or stdout).
pub fn run(input: &Path, output: Option<&Path>) -> Result<()> {
    let bytes = std::fs::read(input).with_context(|| format!("reading {}", input.display()))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let good = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..good].iter().filter(|&&b| b == b'\n').count() + 1;
        anyhow::anyhow!(
            "{}:{line}: byte {good} is not valid UTF-8; expected CSV text",
            input.display()
        )
    })?;
    let out = compute(&text, &input.display().to_string())?;
    match output {
        Some(p) => uvbot_core::write_atomic(p, out.as_bytes())
            .with_context(|| format!("writing {}", p.display()))?,
        None => print!("{out}"),
    }
    Ok(())
}

/// The calculation on CSV text; errors name the file, line and column.
pub fn compute(text: &str, file: &str) -> Result<String> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        bail!(
            "{file}: empty file; expected a header line `{}`",
            COLUMNS.join(",")
        );
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut index = [0usize; 14];
    for (k, c) in COLUMNS.iter().enumerate() {
        index[k] = names.iter().position(|n| n == c).with_context(|| {
            format!(
                "{file}:1: missing column `{c}`; expected columns {}",
                COLUMNS.join(",")
            )
        })?;
    }
    let mut out =
        String::from("line,exact_w_per_m2,eq3_w_per_m2,exact_uw_per_cm2,eq3_uw_per_cm2\n");
    for (ln, line) in lines {
        let at = format!("{file}:{}", ln + 1);
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() > names.len() {
            bail!(
                "{at}: {} cells, but the header names {} columns",
                cells.len(),
                names.len()
            );
        }
        let v = row_values(&cells, &index, &at)?;
        let (tube, p, n) = tube_and_point(&v, &at)?;
        let exact = tube.irradiance_exact(&p, &n);
        let eq3 = tube.irradiance_eq3(&p, &n);
        if !exact.is_finite() || !eq3.is_finite() {
            bail!("{at}: the point lies on the tube's axis segment; irradiance is undefined there");
        }
        let _ = writeln!(
            out,
            "{},{exact:.9e},{eq3:.9e},{:.6},{:.6}",
            ln + 1,
            irradiance_uw_per_cm2(exact),
            irradiance_uw_per_cm2(eq3)
        );
    }
    Ok(out)
}

/// A row's fourteen numbers in [`COLUMNS`]' order (`index`: their
/// positions in the row), each finite and within ±10⁶; `at` is `file:line`.
fn row_values(cells: &[&str], index: &[usize; 14], at: &str) -> Result<[f64; 14]> {
    let mut v = [0.0f64; 14];
    for (k, c) in COLUMNS.iter().enumerate() {
        let cell = cells
            .get(index[k])
            .with_context(|| format!("{at}: column `{c}` is missing"))?;
        v[k] = cell
            .parse()
            .ok()
            .filter(|x: &f64| x.is_finite() && x.abs() <= 1e6)
            .with_context(|| {
                format!("{at}: column `{c}`: expected a number in [-1e6, 1e6], got `{cell}`")
            })?;
    }
    Ok(v)
}

/// The tube and the surface point (with its normal) of a row's numbers.
fn tube_and_point(v: &[f64; 14], at: &str) -> Result<(Tube, Point3, UnitVector3)> {
    let axis = Vector3::new(v[3], v[4], v[5]);
    let normal = Vector3::new(v[11], v[12], v[13]);
    if axis.norm() < 1e-12 {
        bail!("{at}: columns `ax,ay,az`: expected a non-zero axis");
    }
    if normal.norm() < 1e-12 {
        bail!("{at}: columns `nx,ny,nz`: expected a non-zero normal");
    }
    if v[6] <= 0.0 {
        bail!(
            "{at}: column `length_m`: expected a length > 0, got {}",
            v[6]
        );
    }
    if v[7] < 0.0 {
        bail!(
            "{at}: column `uvc_flux_w`: expected a flux ≥ 0, got {}",
            v[7]
        );
    }
    let tube = Tube {
        center_m: Point3::new(v[0], v[1], v[2]),
        axis: UnitVector3::new_normalize(axis),
        length_m: v[6],
        uvc_flux_w: v[7],
    };
    Ok((
        tube,
        Point3::new(v[8], v[9], v[10]),
        UnitVector3::new_normalize(normal),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// What an accepted CSV gives: a row per data row of the input, in its
    /// order, naming its line; every irradiance finite and ≥ 0; the µW/cm²
    /// columns 100 times the W/m² ones.
    fn check_accepted(input: &str, out: &str, case: usize) {
        let data = input.lines().filter(|l| !l.trim().is_empty()).count() - 1;
        let rows: Vec<Vec<f64>> = out
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|c| c.parse::<f64>().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), data, "case {case}");
        for w in rows.windows(2) {
            assert!(w[0][0] < w[1][0], "case {case}: lines out of order");
        }
        for r in &rows {
            assert!(
                r[1..].iter().all(|v| v.is_finite() && *v >= 0.0),
                "case {case}: {r:?}"
            );
            for (w, uw) in [(r[1], r[3]), (r[2], r[4])] {
                assert!(
                    (uw - 100.0 * w).abs() <= 1e-6 + 1e-9 * uw.abs(),
                    "case {case}: {r:?}"
                );
            }
        }
    }

    /// Seeded mutations of a good CSV (cells replaced by NaN, ∞, 1e308,
    /// text; cells and lines added or removed; bytes changed): every case
    /// is a result that keeps [`check_accepted`]'s promises or an error
    /// naming the file and the line.
    #[test]
    fn mutated_csv_ends_in_a_result_or_a_named_error() {
        let good = "cx,cy,cz,ax,ay,az,length_m,uvc_flux_w,px,py,pz,nx,ny,nz\n0,0,0,1,0,0,0.136,0.9,0,0,-0.3,0,0,1\n0.1,0,0,0,1,0,0.4,4,1,1,1,-1,0,0\n";
        let odd = [
            "nan", "inf", "-inf", "1e308", "1e-300", "0", "x", "", "1,2", "-0", "1e6",
        ];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let (mut ok, mut refused) = (0, 0);
        for case in 0..1500 {
            let mut lines: Vec<Vec<String>> = good
                .lines()
                .map(|l| l.split(',').map(str::to_string).collect())
                .collect();
            for _ in 0..rng.random_range(1..4) {
                let r = rng.random_range(0..lines.len());
                let c = rng.random_range(0..lines[r].len());
                match rng.random_range(0..5) {
                    0 | 1 => lines[r][c] = odd[rng.random_range(0..odd.len())].to_string(),
                    2 => lines[r].push("7".into()),
                    3 => {
                        lines[r].remove(c);
                    }
                    _ => lines.insert(r, lines[r].clone()),
                }
            }
            let mut text = lines
                .iter()
                .map(|l| l.join(","))
                .collect::<Vec<_>>()
                .join("\n");
            if case % 5 == 0 {
                let mut b = text.into_bytes();
                let at = rng.random_range(0..b.len());
                b[at] = rng.random();
                text = String::from_utf8_lossy(&b).into_owned();
            }
            match compute(&text, "t.csv") {
                Ok(out) => {
                    ok += 1;
                    check_accepted(&text, &out, case);
                }
                Err(e) => {
                    refused += 1;
                    let msg = e.to_string();
                    let named = msg.starts_with("t.csv:")
                        && msg[6..].chars().next().is_some_and(|c| c.is_ascii_digit());
                    assert!(
                        named || msg.starts_with("t.csv: empty"),
                        "case {case}: {msg}"
                    );
                }
            }
        }
        assert!(
            ok > 100 && refused > 500,
            "{ok} accepted, {refused} refused"
        );
    }

    #[test]
    fn far_field_row_and_bad_rows() {
        let csv = "cx,cy,cz,ax,ay,az,length_m,uvc_flux_w,px,py,pz,nx,ny,nz\n0,0,0,1,0,0,0.136,0.9,0,0,-10,0,0,1\n";
        let out = compute(csv, "t.csv").unwrap();
        let row: Vec<&str> = out.lines().nth(1).unwrap().split(',').collect();
        let exact: f64 = row[1].parse().unwrap();
        let far = 0.9 / (4.0 * std::f64::consts::PI * 100.0);
        assert!(((exact - far) / far).abs() < 1e-4);
        let bad = "cx,cy,cz,ax,ay,az,length_m,uvc_flux_w,px,py,pz,nx,ny,nz\n0,0,0,1,0,0,x,0.9,0,0,-1,0,0,1\n";
        let e = compute(bad, "t.csv").unwrap_err().to_string();
        assert!(e.contains("t.csv:2") && e.contains("length_m"), "{e}");
        let nan = "cx,cy,cz,ax,ay,az,length_m,uvc_flux_w,px,py,pz,nx,ny,nz\n0,0,0,1,0,0,0.1,NaN,0,0,-1,0,0,1\n";
        assert!(compute(nan, "t.csv")
            .unwrap_err()
            .to_string()
            .contains("uvc_flux_w"));
        let missing = "cx,cy\n1,2\n";
        assert!(compute(missing, "t.csv")
            .unwrap_err()
            .to_string()
            .contains("missing column `cz`"));
    }
}
