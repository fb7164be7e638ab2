#![allow(clippy::unwrap_used)]
//! The report of the three robots on the clinic room: a complete,
//! self-contained page whose every plot has axes, units and a legend, with
//! labelled top views and the dose on every object's surface.

use uvbot_mission::{run, MissionSettings, RobotKind, Room};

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
    let html = uvbot_report::render(&scene, &missions, &uvbot_report::Sections::default()).unwrap();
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
    let section = |id: &str| -> &str {
        html.split(&format!("<section id=\"{id}\">"))
            .nth(1)
            .unwrap_or_else(|| panic!("section {id}"))
            .split("</section>")
            .next()
            .unwrap()
    };
    // every plot with axes and units, its legend (HTML, outside the plot)
    // naming what is drawn
    let robots: Vec<&str> = missions.iter().map(|m| m.robot.name()).collect();
    let expect: Vec<(&str, usize, Vec<&str>)> = vec![
        (
            "maps",
            missions.len(),
            vec![
                "x (m)",
                "y (m)",
                "driven path",
                "stop",
                "card at its threshold",
                "hotspot object",
            ],
        ),
        (
            "cards",
            1,
            vec!["dose (mJ/cm²)", "HCR threshold", "OCR threshold"],
        ),
        ("objects", 1, vec!["time (min)", "Armbot-F", "Armbot-H"]),
        (
            "timeline",
            1,
            vec!["time (min)", "driving", "lamps on", "Towerbot"],
        ),
    ];
    for (id, plots, words) in &expect {
        let s = section(id);
        let drawn: Vec<&str> = s
            .split("<svg")
            .skip(1)
            .filter(|p| !p.starts_with(" width=\"14\""))
            .collect();
        assert_eq!(drawn.len(), *plots, "{id}");
        for w in words {
            assert!(s.contains(w), "{id} lacks `{w}`");
        }
        for p in drawn {
            assert!(
                p.contains("<line") || p.contains("<polyline") || p.contains("<rect"),
                "{id} draws nothing"
            );
        }
    }
    for r in &robots {
        assert!(section("cards").contains(r), "cards legend lacks {r}");
    }
    // the top views label every object the chassis could meet, and every card
    let maps = section("maps");
    // plotters writes a text element's words on a line of their own
    let labelled = |id: &str| maps.contains(&format!(">\n{id}\n</text>"));
    for o in &scene.objects {
        if o.bounds().0.z < scene.robot.chassis_size_m.z {
            assert!(labelled(&o.id), "{}", o.id);
        }
    }
    for c in &scene.cards {
        assert!(labelled(&c.id), "card {}", c.id);
    }
    // the dose on the surfaces: one figure per object with points, a pair
    // of views per robot, each robot's share at the threshold as computed
    // here from its cloud; and every drawn point not facing down is seen in
    // one of the two views at least
    let surfaces = section("surfaces");
    let figures: Vec<&str> = surfaces.split("<svg xmlns").skip(1).collect();
    let cloud = missions[0].dose_cloud.as_ref().unwrap();
    let with_points: Vec<usize> = (0..scene.objects.len())
        .filter(|&o| cloud.points.points.iter().any(|p| p.object as usize == o))
        .collect();
    assert_eq!(figures.len(), with_points.len());
    for (fig, &o) in figures.iter().zip(&with_points) {
        let object = &scene.objects[o];
        assert!(fig.contains(&format!(">{} (", object.id)), "{}", object.id);
        let mut facing_up = 0;
        for m in &missions {
            let c = m.dose_cloud.as_ref().unwrap();
            let need = if object.hotspot { 25.0 } else { 5.0 };
            let (mut ok, mut all) = (0.0, 0.0);
            let mut mine = Vec::new();
            for (p, d) in c.points.points.iter().zip(&c.dose_j_per_m2) {
                if p.object as usize == o {
                    all += p.area_m2;
                    if uvbot_core::dose_mj_per_cm2(*d) >= need {
                        ok += p.area_m2;
                    }
                    mine.push(p);
                }
            }
            let line = format!(
                "{} · {:.0} % at {}",
                m.robot.name(),
                100.0 * ok / all,
                if object.hotspot { 25 } else { 5 }
            );
            assert!(fig.contains(&line), "{}: {line}", object.id);
            let stride = mine.len().div_ceil(900).max(1);
            facing_up += mine
                .iter()
                .step_by(stride)
                .filter(|p| p.normal.z >= 0.0)
                .count();
        }
        let dots = fig.matches("<circle").count();
        assert!(
            dots >= facing_up,
            "{}: {dots} dots for {facing_up} points",
            object.id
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
            uvbot_core::format_duration(m.execution_time_s())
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
    assert_eq!(
        html,
        uvbot_report::render(&scene, &missions, &uvbot_report::Sections::default()).unwrap()
    );
    // the room-preparation list, after the verdict, each move a row
    assert!(!html.contains("id=\"preparation\""));
    let prep = uvbot_mission::Preparation {
        moves: vec![uvbot_mission::Move {
            piece: "bin".into(),
            parts: vec!["bin".into()],
            shift_m: [0.6, 0.8],
            direction: "toward the door".into(),
            to: "against a wall".into(),
            unlocks_hotspot_m2: 0.42,
            cards: vec!["7".into(), "9".into()],
        }],
        blocked_m2: 1.5,
        blocked_prepared_m2: 1.08,
    };
    let sections = uvbot_report::Sections {
        preparation: Some(&prep),
        ..Default::default()
    };
    let with = uvbot_report::render(&scene, &missions, &sections).unwrap();
    let at = with.find("id=\"preparation\"").unwrap();
    assert!(at > with.find("<h2>").unwrap());
    let section = &with[at..at + with[at..].find("</section>").unwrap()];
    assert!(section.contains("<td class=\"words\">bin</td><td class=\"words\">1.0 m toward the door, against a wall</td><td>0.42 m²</td><td class=\"words\">7, 9</td>"), "{section}");
    assert!(
        section.contains("1.50 m²") && section.contains("1.08 m²"),
        "{section}"
    );
}
