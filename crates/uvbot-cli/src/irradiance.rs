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
    let text =
        std::fs::read_to_string(input).with_context(|| format!("reading {}", input.display()))?;
    let out = compute(&text, &input.display().to_string())?;
    match output {
        Some(p) => std::fs::write(p, out).with_context(|| format!("writing {}", p.display()))?,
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
        let line_no = ln + 1;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let mut v = [0.0f64; 14];
        for (k, c) in COLUMNS.iter().enumerate() {
            let cell = cells
                .get(index[k])
                .with_context(|| format!("{file}:{line_no}: column `{c}` is missing"))?;
            let x: f64 = cell
                .parse()
                .ok()
                .filter(|x: &f64| x.is_finite())
                .with_context(|| {
                    format!(
                        "{file}:{line_no}: column `{c}`: expected a finite number, got `{cell}`"
                    )
                })?;
            v[k] = x;
        }
        let axis = Vector3::new(v[3], v[4], v[5]);
        let normal = Vector3::new(v[11], v[12], v[13]);
        if axis.norm() < 1e-12 {
            bail!("{file}:{line_no}: columns `ax,ay,az`: expected a non-zero axis");
        }
        if normal.norm() < 1e-12 {
            bail!("{file}:{line_no}: columns `nx,ny,nz`: expected a non-zero normal");
        }
        if v[6] <= 0.0 {
            bail!(
                "{file}:{line_no}: column `length_m`: expected a length > 0, got {}",
                v[6]
            );
        }
        if v[7] < 0.0 {
            bail!(
                "{file}:{line_no}: column `uvc_flux_w`: expected a flux ≥ 0, got {}",
                v[7]
            );
        }
        let tube = Tube {
            center_m: Point3::new(v[0], v[1], v[2]),
            axis: UnitVector3::new_normalize(axis),
            length_m: v[6],
            uvc_flux_w: v[7],
        };
        let p = Point3::new(v[8], v[9], v[10]);
        let n = UnitVector3::new_normalize(normal);
        let exact = tube.irradiance_exact(&p, &n);
        let eq3 = tube.irradiance_eq3(&p, &n);
        if !exact.is_finite() || !eq3.is_finite() {
            bail!("{file}:{line_no}: the point lies on the tube; irradiance is undefined there");
        }
        let _ = writeln!(
            out,
            "{line_no},{exact:.9e},{eq3:.9e},{:.6},{:.6}",
            irradiance_uw_per_cm2(exact),
            irradiance_uw_per_cm2(eq3)
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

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
