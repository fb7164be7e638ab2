#![allow(clippy::unwrap_used)]
//! The report of the three robots on the clinic room: a complete,
//! self-contained page whose every plot has axes, units and a legend.

use uvbot_mission::mission::{run, MissionSettings, RobotKind, Room};

#[test]
fn report_is_self_contained_with_labelled_plots() {
    let mut scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    scene.points_per_m2 = 40.0;
    let room = Room::new(&scene).unwrap();
    let settings = MissionSettings::default();
    let missions: Vec<_> = RobotKind::ALL
        .iter()
        .map(|&r| run(&scene, &room, r, &settings, &()).unwrap())
        .collect();
    let html = uvbot_report::render(&scene, &missions).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.trim_end().ends_with("</html>"));
    // nothing fetched from elsewhere
    for bad in [
        "href=\"http",
        "url(http",
        "<script",
        "<link",
        "src=",
        "<img",
    ] {
        assert!(!html.contains(bad), "report refers to {bad}");
    }
    // localization is on by default: the true-pose table, one row per robot;
    // no people in the clinic: no interlock section
    let truth = html
        .split("<section id=\"truth\">")
        .nth(1)
        .expect("truth section");
    let truth = truth.split("</section>").next().unwrap();
    for m in &missions {
        assert!(truth.contains(&format!("<tr><td>{}</td>", m.robot.name())));
    }
    assert!(!html.contains("<section id=\"safety\">"));
    // the first screen: a verdict per robot and a row per target object
    let verdict = html
        .split("<section id=\"verdict\">")
        .nth(1)
        .expect("verdict first");
    assert!(html.find("id=\"verdict\"") < html.find("id=\"table\""));
    for m in &missions {
        assert!(verdict.contains(&format!("<li><b>{}</b>", m.robot.name())));
    }
    for o in &missions[0].objects {
        assert!(
            verdict.contains(&format!(">{}</td>", o.object)),
            "{}",
            o.object
        );
    }
    assert!(verdict.contains("HCR</b>: the share"));
    for id in ["table", "maps", "cards", "objects", "timeline"] {
        assert!(
            html.contains(&format!("<section id=\"{id}\">")),
            "section {id}"
        );
    }
    let svgs: Vec<&str> = html
        .split("<svg")
        .skip(1)
        .map(|s| s.split("</svg>").next().unwrap())
        .collect();
    assert_eq!(
        svgs.len(),
        missions.len() + 3,
        "one top view per robot + cards, objects, timeline"
    );
    // axes with units, and a legend naming what is drawn
    let expect: Vec<(&str, Vec<&str>)> = vec![
        (
            "top view",
            vec!["x (m)", "y (m)", "driven path", "stops", "cards"],
        ),
        (
            "cards",
            vec![
                "dose (mJ/cm²)",
                "HCR threshold",
                "OCR threshold",
                "Armbot-H",
            ],
        ),
        ("objects", vec!["time (min)", "object", "Armbot-F"]),
        (
            "timeline",
            vec!["time (min)", "driving", "lamps on", "Towerbot"],
        ),
    ];
    for (k, svg) in svgs.iter().enumerate() {
        let (name, words) = &expect[k.saturating_sub(missions.len() - 1).min(3)];
        for w in words {
            assert!(svg.contains(w), "{name} plot {k} lacks `{w}`");
        }
        assert!(
            svg.contains("<line") || svg.contains("<polyline") || svg.contains("<rect"),
            "{name} draws nothing"
        );
    }
    // one table row per robot, its cells under the header's columns: HCR,
    // OCR and ET in that robot's own row
    let table = html
        .split("<section id=\"table\">")
        .nth(1)
        .unwrap()
        .split("</table>")
        .next()
        .unwrap();
    let header: Vec<&str> = table
        .split("<th>")
        .skip(1)
        .map(|c| c.split("</th>").next().unwrap())
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for m in &missions {
        let row = table
            .split("<tr>")
            .find(|r| r.starts_with(&format!("<td>{}</td>", m.robot.name())))
            .unwrap_or_else(|| panic!("no row for {}", m.robot.name()));
        let cells: Vec<&str> = row
            .split("<td>")
            .skip(1)
            .map(|c| c.split("</td>").next().unwrap())
            .collect();
        assert_eq!(cells.len(), header.len(), "{}", m.robot.name());
        assert_eq!(
            cells[col("ET")],
            uvbot_core::format_duration(m.execution_time_s)
        );
        assert!(cells[col("HCR")].starts_with(&format!("{:.1} %", m.coverage.hcr_percent())));
        assert!(cells[col("OCR")].starts_with(&format!("{:.1} %", m.coverage.ocr_percent())));
    }
    // every card below its threshold is named with its reason, and only those
    let notes = html
        .split("<table id=\"card-notes\">")
        .nth(1)
        .unwrap()
        .split("</table>")
        .next()
        .unwrap();
    let rows = notes.matches("<tr><td>").count();
    let mut below = 0;
    for m in &missions {
        for (card, d) in scene.cards.iter().zip(&m.card_dose_j_per_m2) {
            let thr = if scene.objects[card.object].hotspot {
                scene.standards.hcr_threshold_j_per_m2
            } else {
                scene.standards.ocr_threshold_j_per_m2
            };
            if *d < thr {
                below += 1;
                assert!(notes.contains(&format!(
                    "<td>{}</td><td>{}</td><td>{}</td>",
                    m.robot.name(),
                    card.id,
                    scene.objects[card.object].id
                )));
            }
        }
    }
    assert_eq!(rows, below);
    assert!(below > 0, "the Towerbot leaves cards in shadow");
    // every unswept part of every arm robot's plan is listed, one row per
    // robot and object, each reason with its count
    let unswept = html
        .split("<table id=\"unswept\">")
        .nth(1)
        .unwrap()
        .split("</table>")
        .next()
        .unwrap();
    let mut rows = 0;
    for m in &missions {
        let mut objects: Vec<&str> = m.unswept.iter().map(|(o, _, _)| o.as_str()).collect();
        objects.sort_unstable();
        objects.dedup();
        rows += objects.len();
        for (o, why, n) in &m.unswept {
            let row = format!("<tr><td>{}</td><td>{o}</td>", m.robot.name());
            let line = unswept.lines().find(|l| l.starts_with(&row)).unwrap();
            assert!(line.contains(&format!("{n} {why}")), "{line}");
        }
    }
    assert!(rows > 0);
    assert_eq!(unswept.matches("<tr><td>").count(), rows);
    // deterministic
    assert_eq!(html, uvbot_report::render(&scene, &missions).unwrap());
}
