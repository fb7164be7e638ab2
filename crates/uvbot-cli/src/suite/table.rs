//! The suite's table: each room's rows in `DIR/<room>/suite.csv`, all of
//! them gathered into `DIR/suite.csv`, and the summary page per kind.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use uvbot_core::format_duration;

use super::access::Access;

/// The columns of `suite.csv`, in order.
pub const HEADER: &str = "room,kind,robot,hcr,ocr,hot_area,all_area,et_s,contacts,legs_reached,legs,unreachable_hot_area_m2";

/// One row: a robot's mission in one room (percentages 0–100; every
/// figure empty for a room with no mission).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Room name (`room-<index>-<kind>`).
    pub room: String,
    /// Its kind.
    pub kind: String,
    /// The robot (`none` for a room with no mission).
    pub robot: String,
    /// Hotspot cards at ≥ 25 mJ/cm², %.
    pub hcr: Option<f64>,
    /// Cards at their threshold, %.
    pub ocr: Option<f64>,
    /// Hotspot area at ≥ 25 mJ/cm², %.
    pub hot_area: Option<f64>,
    /// Target area at ≥ 5 mJ/cm², %.
    pub all_area: Option<f64>,
    /// Execution time, s.
    pub et_s: Option<f64>,
    /// Control steps at which the true chassis touched furniture.
    pub contacts: Option<usize>,
    /// Legs driven to their goal.
    pub legs_reached: Option<usize>,
    /// Legs of its tour.
    pub legs: Option<usize>,
    /// Hotspot surface no stop can bring to target, m².
    pub unreachable_hot_area_m2: Option<f64>,
}

impl Row {
    /// The row of a room with no mission.
    pub fn failed(room: &str, kind: &str) -> Row {
        Row {
            room: room.to_string(),
            kind: kind.to_string(),
            robot: "none".to_string(),
            hcr: None,
            ocr: None,
            hot_area: None,
            all_area: None,
            et_s: None,
            contacts: None,
            legs_reached: None,
            legs: None,
            unreachable_hot_area_m2: None,
        }
    }

    fn csv(&self) -> String {
        let f = |v: Option<f64>, d: usize| v.map_or(String::new(), |v| format!("{v:.d$}"));
        let u = |v: Option<usize>| v.map_or(String::new(), |v| v.to_string());
        [
            self.room.clone(),
            self.kind.clone(),
            self.robot.clone(),
            f(self.hcr, 1),
            f(self.ocr, 1),
            f(self.hot_area, 2),
            f(self.all_area, 2),
            f(self.et_s, 1),
            u(self.contacts),
            u(self.legs_reached),
            u(self.legs),
            f(self.unreachable_hot_area_m2, 4),
        ]
        .join(",")
    }

    fn parse(line: &str, file: &Path, n: usize) -> Result<Row> {
        let v = fields(line, HEADER, file, n)?;
        let cols: Vec<&str> = HEADER.split(',').collect();
        let num = |k: usize| -> Result<Option<f64>> {
            if v[k].is_empty() {
                return Ok(None);
            }
            v[k].parse::<f64>().map(Some).with_context(|| {
                format!(
                    "{}:{n}: field `{}` must be a number, got `{}`",
                    file.display(),
                    cols[k],
                    v[k]
                )
            })
        };
        let int = |k: usize| -> Result<Option<usize>> {
            if v[k].is_empty() {
                return Ok(None);
            }
            v[k].parse::<usize>().map(Some).with_context(|| {
                format!(
                    "{}:{n}: field `{}` must be a count, got `{}`",
                    file.display(),
                    cols[k],
                    v[k]
                )
            })
        };
        Ok(Row {
            room: v[0].to_string(),
            kind: v[1].to_string(),
            robot: v[2].to_string(),
            hcr: num(3)?,
            ocr: num(4)?,
            hot_area: num(5)?,
            all_area: num(6)?,
            et_s: num(7)?,
            contacts: int(8)?,
            legs_reached: int(9)?,
            legs: int(10)?,
            unreachable_hot_area_m2: num(11)?,
        })
    }
}

fn csv_text(rows: &[Row]) -> String {
    let mut s = format!("{HEADER}\n");
    for r in rows {
        s.push_str(&r.csv());
        s.push('\n');
    }
    s
}

/// Writes a room's rows into its folder.
pub fn write_room(rows: &[Row], dir: &Path) -> Result<()> {
    let path = dir.join("suite.csv");
    uvbot_core::write_atomic(&path, csv_text(rows).as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

/// The comma-separated fields of line `n` of `file`, as many as `header`
/// has (else an error naming the file, the line and the header).
pub(super) fn fields<'l>(
    line: &'l str,
    header: &str,
    file: &Path,
    n: usize,
) -> Result<Vec<&'l str>> {
    let v: Vec<&str> = line.split(',').collect();
    let want = header.split(',').count();
    if v.len() != want {
        bail!(
            "{}:{n}: expected {want} comma-separated fields ({header}), got {}",
            file.display(),
            v.len()
        );
    }
    Ok(v)
}

/// Every room folder's rows under `dir`, rooms in name order.
pub fn gather(dir: &Path) -> Result<Vec<Row>> {
    room_lines(dir, "suite.csv", HEADER)?
        .iter()
        .map(|(file, n, line)| Row::parse(line, file, *n))
        .collect()
}

/// The lines (file, line number, text) of the CSV file `name` in each
/// room folder under `dir` that has one, rooms in name order, each file's
/// header checked to be `header`.
pub(super) fn room_lines(
    dir: &Path,
    name: &str,
    header: &str,
) -> Result<Vec<(std::path::PathBuf, usize, String)>> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok())
        .map(|e| e.path().join(name))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    let mut out = Vec::new();
    for f in files {
        let text =
            std::fs::read_to_string(&f).with_context(|| format!("reading {}", f.display()))?;
        let mut lines = text.lines();
        if lines.next() != Some(header) {
            bail!("{}:1: expected the header `{header}`", f.display());
        }
        for (k, line) in lines.enumerate() {
            out.push((f.clone(), k + 2, line.to_string()));
        }
    }
    Ok(out)
}

/// Writes `suite.csv` and `summary.html`.
pub fn write(rows: &[Row], access: &[Access], dir: &Path) -> Result<()> {
    let path = dir.join("suite.csv");
    uvbot_core::write_atomic(&path, csv_text(rows).as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let path = dir.join("summary.html");
    uvbot_core::write_atomic(&path, summary_html(rows, access).as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

/// One kind's (or the whole suite's) figures for one robot.
struct KindFigures {
    rooms: usize,
    full: usize,
    hot_median: f64,
    hot_worst: f64,
    contacts: usize,
    rooms_touching: usize,
    legs_missed: usize,
    et_median_s: f64,
    failed: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

fn figures<'a>(rows: impl Iterator<Item = &'a Row> + Clone, robot: &str) -> KindFigures {
    let of: Vec<&Row> = rows.clone().filter(|r| r.robot == robot).collect();
    let hot: Vec<f64> = of.iter().filter_map(|r| r.hot_area).collect();
    KindFigures {
        rooms: of.len(),
        full: of
            .iter()
            .filter(|r| r.hcr == Some(100.0) && r.ocr == Some(100.0))
            .count(),
        hot_median: median(hot.clone()),
        hot_worst: hot.iter().copied().fold(f64::INFINITY, f64::min),
        contacts: of.iter().filter_map(|r| r.contacts).sum(),
        rooms_touching: of.iter().filter(|r| r.contacts.unwrap_or(0) > 0).count(),
        legs_missed: of
            .iter()
            .map(|r| r.legs.unwrap_or(0) - r.legs_reached.unwrap_or(0))
            .sum(),
        et_median_s: median(of.iter().filter_map(|r| r.et_s).collect()),
        failed: rows.filter(|r| r.robot == "none").count(),
    }
}

/// One kind's (or the whole suite's) head-pose oracle figures, against
/// Armbot-H's rows.
struct AccessFigures {
    /// Rooms where every card Armbot-H leaves short is one no head pose
    /// sees (HCR = OCR = 100 % counts).
    explained: usize,
    /// Rooms with the oracle's figures.
    rooms: usize,
    /// Median share of the hotspot surface some head pose sees, %.
    seen_median: f64,
    /// Median share of it left short of 25 mJ/cm² that a head pose sees, %.
    short_seen_median: f64,
    /// Median of Armbot-H's ET per m² of hotspot surface, min/m².
    et_per_m2_median_min: f64,
}

fn access_figures(rows: &[Row], access: &[Access], kind: &str) -> AccessFigures {
    let of: Vec<&Access> = access
        .iter()
        .filter(|a| kind == "all" || a.kind == kind)
        .collect();
    let et_per_m2 = of
        .iter()
        .filter_map(|a| {
            let h = rows
                .iter()
                .find(|r| r.room == a.room && r.robot == "Armbot-H")?;
            let et_s = h.et_s?;
            (a.hot_surface_m2 > 0.0).then(|| et_s / 60.0 / a.hot_surface_m2)
        })
        .collect();
    AccessFigures {
        explained: of
            .iter()
            .filter(|a| a.explained_cards == a.short_cards)
            .count(),
        rooms: of.len(),
        seen_median: median(of.iter().map(|a| a.hot_area_seen).collect()),
        short_seen_median: median(of.iter().map(|a| a.hot_area_short_seen).collect()),
        et_per_m2_median_min: median(et_per_m2),
    }
}

fn kinds(rows: &[Row]) -> Vec<String> {
    let mut k: Vec<String> = Vec::new();
    for r in rows {
        if !k.contains(&r.kind) {
            k.push(r.kind.clone());
        }
    }
    k
}

/// Armbot-H's figures per kind, on stdout.
pub fn print_kinds(rows: &[Row], access: &[Access]) {
    println!(
        "{:<16} {:>5} {:>12} {:>10} {:>10} {:>9} {:>12} {:>10} {:>10} {:>10} {:>9} {:>11} {:>11}",
        "kind (Armbot-H)",
        "rooms",
        "HCR=OCR=100",
        "hot med",
        "hot worst",
        "contacts",
        "legs missed",
        "ET median",
        "no mission",
        "explained",
        "seen med",
        "short seen",
        "ET/hot m²"
    );
    let mut all = kinds(rows);
    all.push("all".to_string());
    for kind in all {
        let f = figures(
            rows.iter().filter(|r| kind == "all" || r.kind == kind),
            "Armbot-H",
        );
        let a = access_figures(rows, access, &kind);
        println!(
            "{:<16} {:>5} {:>12} {:>9.1}% {:>9.1}% {:>9} {:>12} {:>10} {:>10} {:>10} {:>8.1}% {:>10.1}% {:>6.1} min",
            kind,
            f.rooms,
            f.full,
            f.hot_median,
            f.hot_worst,
            f.contacts,
            f.legs_missed,
            if f.et_median_s.is_finite() {
                format_duration(f.et_median_s)
            } else {
                "—".into()
            },
            f.failed,
            format!("{}/{}", a.explained, a.rooms),
            a.seen_median,
            a.short_seen_median,
            a.et_per_m2_median_min
        );
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The summary page: per kind and robot, what the head-pose oracle says
/// per kind, then per room.
fn summary_html(rows: &[Row], access: &[Access]) -> String {
    let mut h = String::from(
        "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>uvbot room suite</title>\
         <style>body{font-family:sans-serif;margin:2em;max-width:80em}table{border-collapse:collapse;margin:1em 0}\
         td,th{border:1px solid #999;padding:.25em .6em;text-align:right}td:first-child,th:first-child{text-align:left}</style>\
         </head><body><h1>uvbot room suite (simulation)</h1>\
         <p>Every room was generated by <code>uvbot suite</code> and run by <code>uvbot compare</code>. Cards and area are \
         scored at the robot's true poses (it drove on its own localization). HCR: hotspot cards at ≥ 25 mJ/cm²; OCR: \
         all cards at their threshold (25 on hotspots, 5 elsewhere); contacts: control steps at which the true chassis \
         touched furniture.</p><h2>Per kind</h2><table><tr><th>kind</th><th>robot</th><th>rooms</th><th>HCR = OCR = 100 %</th>\
         <th>hot area median</th><th>hot area worst</th><th>contacts</th><th>rooms with contacts</th><th>legs missed</th>\
         <th>ET median</th><th>rooms with no mission</th></tr>",
    );
    let mut all = kinds(rows);
    all.push("all".to_string());
    for kind in &all {
        for robot in ["Armbot-H", "Armbot-F", "Towerbot"] {
            let f = figures(
                rows.iter().filter(|r| kind == "all" || &r.kind == kind),
                robot,
            );
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{robot}</td><td>{}</td><td>{}</td><td>{:.1} %</td><td>{:.1} %</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(kind), f.rooms, f.full, f.hot_median, f.hot_worst, f.contacts, f.rooms_touching, f.legs_missed,
                if f.et_median_s.is_finite() { format_duration(f.et_median_s) } else { "—".into() }, f.failed
            );
        }
    }
    h.push_str(
        "</table><h2>Access (Armbot-H)</h2><p>The head-pose oracle: a brute-force search over chassis poses \
         connected to the dock and head poses the arm holds clear of everything (not the planner's stops). A short \
         card (at the true poses) is <em>explained</em> when no head pose sees its face. <em>Seen</em>: the share of \
         the hotspot surface some head pose sees (the back lamps also dose low faces no head pose sees); <em>short \
         though seen</em>: the share the plan leaves below 25 mJ/cm² though a head pose sees it, what a better plan \
         could still dose (both on every 4th hotspot point).</p><table><tr><th>kind</th>\
         <th>rooms with every short card explained</th><th>hotspot area seen, median</th>\
         <th>short though seen, median</th><th>ET per m² of hotspot surface, median</th></tr>",
    );
    for kind in &all {
        let a = access_figures(rows, access, kind);
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{} of {}</td><td>{:.1} %</td><td>{:.1} %</td><td>{:.1} min</td></tr>",
            esc(kind),
            a.explained,
            a.rooms,
            a.seen_median,
            a.short_seen_median,
            a.et_per_m2_median_min
        );
    }
    h.push_str("</table><h2>Per room</h2><table><tr>");
    for c in HEADER.split(',') {
        let _ = write!(h, "<th>{c}</th>");
    }
    h.push_str("</tr>");
    for r in rows {
        h.push_str("<tr>");
        for (k, v) in r.csv().split(',').enumerate() {
            if k == 0 {
                let _ = write!(h, "<td><a href=\"{0}/report.html\">{0}</a></td>", esc(v));
            } else {
                let _ = write!(h, "<td>{}</td>", esc(v));
            }
        }
        h.push_str("</tr>");
    }
    h.push_str("</table></body></html>\n");
    h
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn rows_read_back_as_written() {
        let mut r = Row::failed("room-001-icu-bay", "icu-bay");
        let empty = Row::parse(&r.csv(), Path::new("x.csv"), 2).unwrap();
        assert_eq!(empty, r);
        r.robot = "Armbot-H".into();
        r.hcr = Some(85.7);
        r.et_s = Some(18000.5);
        r.contacts = Some(3);
        r.legs = Some(12);
        r.legs_reached = Some(11);
        r.unreachable_hot_area_m2 = Some(0.0125);
        assert_eq!(Row::parse(&r.csv(), Path::new("x.csv"), 2).unwrap(), r);
        let e = Row::parse("a,b,c", Path::new("x.csv"), 7).unwrap_err();
        assert!(e.to_string().contains("x.csv:7"), "{e}");
        let mut bad = r.csv();
        bad = bad.replacen(",3,", ",three,", 1);
        let e = Row::parse(&bad, Path::new("y.csv"), 3).unwrap_err();
        assert!(format!("{e:#}").contains("`contacts`"), "{e:#}");
    }

    #[test]
    fn a_kinds_figures_count_its_rows() {
        let mk = |room: &str, hcr: f64, hot: f64, c: usize| {
            let mut r = Row::failed(room, "icu-bay");
            r.robot = "Armbot-H".into();
            (r.hcr, r.ocr, r.hot_area, r.contacts) = (Some(hcr), Some(100.0), Some(hot), Some(c));
            (r.legs, r.legs_reached, r.et_s) = (Some(10), Some(9), Some(60.0));
            r
        };
        let rows = [
            mk("a", 100.0, 90.0, 0),
            mk("b", 80.0, 70.0, 5),
            mk("c", 100.0, 95.0, 0),
        ];
        let f = figures(rows.iter(), "Armbot-H");
        assert_eq!(
            (f.rooms, f.full, f.contacts, f.rooms_touching, f.legs_missed),
            (3, 2, 5, 1, 3)
        );
        assert_eq!((f.hot_median, f.hot_worst), (90.0, 70.0));
        // the oracle's figures joined to Armbot-H's rows by room
        let acc = |room: &str, short: usize, explained: usize, seen: f64| Access {
            room: room.into(),
            kind: "icu-bay".into(),
            hot_surface_m2: 2.0,
            short_cards: short,
            explained_cards: explained,
            hot_area_seen: seen,
            hot_area_short_seen: 1.0,
        };
        let access = [
            acc("a", 0, 0, 80.0),
            acc("b", 2, 1, 60.0),
            acc("c", 1, 1, 70.0),
        ];
        let a = access_figures(&rows, &access, "icu-bay");
        assert_eq!((a.explained, a.rooms), (2, 3));
        assert_eq!(a.seen_median, 70.0);
        // 60 s over 2 m² of hotspot surface in every room
        assert!((a.et_per_m2_median_min - 0.5).abs() < 1e-12);
        assert_eq!(access_figures(&rows, &access, "exam-room").rooms, 0);
    }
}
