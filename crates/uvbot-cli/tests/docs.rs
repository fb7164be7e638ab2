//! The documentation's examples run: every full scene in `scenes/README.md`
//! parses and plans (at a low sampling density, to stay quick), every
//! fragment there parses inside the first scene, and the README's quick
//! commands (`irradiance` on the example CSV, `localize` on a real log,
//! `--help`) succeed as written.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The ```lang blocks of a Markdown file.
fn blocks(md: &str, lang: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur: Option<String> = None;
    for line in md.lines() {
        match &mut cur {
            None if line.trim_start() == format!("```{lang}") => cur = Some(String::new()),
            Some(b) if line.trim_start() == "```" => {
                out.push(std::mem::take(b));
                cur = None;
            }
            Some(b) => {
                b.push_str(line);
                b.push('\n');
            }
            None => {}
        }
    }
    out
}

fn uvbot(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_uvbot"))
        .current_dir(repo())
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn every_scene_in_the_scene_guide_parses_and_plans() {
    let md = std::fs::read_to_string(repo().join("scenes/README.md")).unwrap();
    let toml = blocks(&md, "toml");
    let (full, fragments): (Vec<&String>, Vec<&String>) = toml
        .iter()
        .partition(|b| b.contains("[room]") || b.contains("[room.mesh]"));
    assert!(!full.is_empty() && !fragments.is_empty());
    let dir = std::env::temp_dir().join(format!("uvbot-docs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (k, scene) in full.iter().enumerate() {
        if scene.contains("file = \"room.obj\"") {
            // the room-mesh example reads a scanned-like mesh of the clinic
            let source = uvbot_scene::builtin_source("clinic-room").unwrap();
            let clinic: uvbot_scene::format::SceneFile = toml::from_str(source).unwrap();
            let settings = uvbot_scene::synth::MeshedSettings {
                edge_m: 0.15,
                noise_m: 0.003,
                seed: 1,
                ..Default::default()
            };
            let (obj, _) = uvbot_scene::synth::room_mesh(&clinic, &settings).unwrap();
            std::fs::write(dir.join("room.obj"), obj).unwrap();
        }
        let file = dir.join(format!("scene-{k}.toml"));
        std::fs::write(&file, scene).unwrap();
        let out = dir.join(format!("out-{k}"));
        let (code, stdout, err) = uvbot(&[
            "plan",
            file.to_str().unwrap(),
            "--points-per-m2",
            "60",
            "--quiet",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(
            code, 0,
            "scene {k} of scenes/README.md does not plan: {err}{stdout}"
        );
    }
    for (k, fragment) in fragments.iter().enumerate() {
        let src = format!("{}\n{fragment}", full[0]);
        uvbot_scene::parse_scene(&src, "fragment.toml", Path::new("."))
            .unwrap_or_else(|e| panic!("fragment {k} of scenes/README.md: {e}"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_readme_s_quick_commands_run_as_written() {
    let md = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let lines: Vec<String> = blocks(&md, "sh")
        .iter()
        .flat_map(|b| b.lines().map(str::to_string).collect::<Vec<_>>())
        .filter(|l| l.starts_with("uvbot "))
        .collect();
    let dir = std::env::temp_dir().join(format!("uvbot-readme-{}", std::process::id()));
    let mut ran = 0;
    for line in &lines {
        let cmd = line.split('#').next().unwrap().trim();
        let mut args: Vec<String> = cmd.split_whitespace().skip(1).map(str::to_string).collect();
        // the quick ones; plan, compare, export-lp and bench run elsewhere
        // (tests/cli.rs and the mission tests on the same rooms)
        if !matches!(
            args[0].as_str(),
            "irradiance" | "localize" | "detect" | "--help"
        ) {
            continue;
        }
        // outputs into a scratch folder, not the checkout
        if let Some(k) = args.iter().position(|a| a == "-o") {
            args[k + 1] = dir.join(&args[k + 1]).display().to_string();
        }
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, out, err) = uvbot(&refs);
        assert_eq!(code, 0, "`{cmd}`: {err}");
        assert!(!out.is_empty(), "`{cmd}` printed nothing");
        if args[0] == "detect" {
            let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
            let chairs = v["detections"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| d["class"] == "chair");
            assert_eq!(chairs.count(), 2, "`{cmd}`: {out}");
        }
        ran += 1;
    }
    assert_eq!(
        ran, 4,
        "irradiance, localize, detect and --help in the README"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
