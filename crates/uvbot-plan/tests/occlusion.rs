//! Shadows: a point behind an opaque box gets nothing from a tube it cannot
//! see; a partial shadow gives the exact integral over the visible part.
#![allow(clippy::unwrap_used)]

use std::path::Path;

use uvbot_core::{Isometry3, LineOfSight, Point3, Vector3};
use uvbot_dose::{DoseMatrix, DoseMatrixSettings, Emitter, LampSpec};

/// A room with a 1 m wide opaque slab on the floor, top at z = 0.5, covering x ∈ [−1, 0].
fn scene_with_slab() -> uvbot_scene::Scene {
    let src = r#"name = "slab"
[room]
floor_polygon_m = [[-3, -3], [3, -3], [3, 3], [-3, 3]]
height_m = 3
[[objects]]
id = "slab"
class = "box"
target = false
position_m = [-0.5, 0, 0.45]
geometry = { type = "box", size_m = [1.0, 2.0, 0.05] }
"#;
    uvbot_scene::parse_scene(src, "slab.toml", Path::new(".")).unwrap()
}

fn one_tube(center: Point3) -> Emitter {
    let tube = LampSpec::PHILIPS_15W.tube(Point3::origin(), Vector3::x_axis());
    Emitter::standing(
        vec![tube],
        Isometry3::translation(center.x, center.y, center.z),
    )
}

#[test]
fn full_shadow_gives_zero_and_open_sky_gives_the_closed_form() {
    let scene = scene_with_slab();
    let up = Vector3::z_axis();
    // the tube (x ∈ [−0.2185, 0.2185]) hangs over the slab at z = 1; a point under
    // the slab's middle sees none of it, a point far to the right sees all of it
    let e = one_tube(Point3::new(-0.5, 0.0, 1.0));
    let hidden = Point3::new(-0.5, 0.0, 0.1);
    let open = Point3::new(2.0, 0.0, 0.1);
    let (m, _) = DoseMatrix::assemble(
        &[hidden, open],
        &[up, up],
        std::slice::from_ref(&e),
        &scene,
        &DoseMatrixSettings {
            relative_drop: 0.0,
            ..Default::default()
        },
        &|_| {},
    )
    .unwrap();
    assert_eq!(m.row(0).count(), 0, "the hidden point gets no dose");
    let v: f64 = m.row(1).map(|(_, v)| v).sum();
    let exact = e.tubes_at(0.5)[0].irradiance_exact(&open, &up);
    assert!((v - exact).abs() < 1e-12 * exact);
}

#[test]
fn partial_shadow_is_the_visible_fraction() {
    let scene = scene_with_slab();
    let up = Vector3::z_axis();
    // tube centred over the slab's right edge (x = 0); the point below at x = 0.05
    // sees the tube's part with x > x_c, where the ray grazes the slab's edge (0, 0.5)
    let e = one_tube(Point3::new(0.0, 0.0, 1.0));
    let p = Point3::new(0.05, 0.0, 0.1);
    let subsegments = 60;
    let settings = DoseMatrixSettings {
        relative_drop: 0.0,
        occlusion_subsegments: subsegments,
        far_field_m: 10.0,
        ..Default::default()
    };
    let (m, _) = DoseMatrix::assemble(
        &[p],
        &[up],
        std::slice::from_ref(&e),
        &scene,
        &settings,
        &|_| {},
    )
    .unwrap();
    let got: f64 = m.row(0).map(|(_, v)| v).sum();
    // ray from p to (x, 0, 1) passes z = 0.5 at x_p + (x − x_p)·(0.4/0.9); clear when that is > 0
    let x_c = 0.05 - 0.05 * 0.9 / 0.4;
    let tube = e.tubes_at(0.5)[0];
    let half = 0.5 * tube.length_m;
    let visible = tube.irradiance_exact_range(&p, &up, x_c, half);
    let whole = tube.irradiance_exact(&p, &up);
    assert!(got > 0.0 && got < whole, "{got} of {whole}");
    // resolution of the shadow test: one sub-segment of the tube
    let step = tube.length_m / subsegments as f64;
    let slack = tube.irradiance_exact_range(&p, &up, x_c - step, x_c + step);
    assert!(
        (got - visible).abs() <= slack,
        "{got} vs visible part {visible} (± {slack})"
    );
    // and the scene's own line of sight agrees on either side of x_c
    assert!(!scene.is_clear(&p, &Point3::new(x_c - 0.02, 0.0, 1.0)));
    assert!(scene.is_clear(&p, &Point3::new(x_c + 0.02, 0.0, 1.0)));
}

#[test]
fn beyond_the_far_field_a_tube_is_seen_or_hidden_whole_by_its_centre_ray() {
    // documented coarse path: a tube farther than `far_field_m` (1 m) gets one
    // shadow ray, to its centre. The point at x = 0.05 under a tube 2.4 m up
    // sees the tube's part with x > −0.25 (rays graze the slab's edge there).
    let scene = scene_with_slab();
    let up = Vector3::z_axis();
    let p = Point3::new(0.05, 0.0, 0.1);
    let x_c = 0.05 - 0.05 * 2.4 / 0.4;
    let settings = DoseMatrixSettings {
        relative_drop: 0.0,
        ..Default::default()
    };
    for (centre_x, centre_seen) in [(-0.05, true), (-0.30, false)] {
        let e = one_tube(Point3::new(centre_x, 0.0, 2.5));
        let (m, _) = DoseMatrix::assemble(
            &[p],
            &[up],
            std::slice::from_ref(&e),
            &scene,
            &settings,
            &|_| {},
        )
        .unwrap();
        let got: f64 = m.row(0).map(|(_, v)| v).sum();
        let tube = e.tubes_at(0.5)[0];
        let half = 0.5 * tube.length_m;
        let whole = tube.irradiance_exact(&p, &up);
        let visible = tube.irradiance_exact_range(&p, &up, x_c - centre_x, half);
        assert_eq!(scene.is_clear(&p, &tube.center_m), centre_seen);
        let want = if centre_seen { whole } else { 0.0 };
        assert!((got - want).abs() <= 1e-12 * whole, "{got} vs {want}");
        // its error is the part of the tube the centre ray misjudges: here
        // +4 % (a hidden end counted) and −39 % (a visible part dropped)
        eprintln!(
            "far field, centre {}: {got:.4e} W/m² against {visible:.4e} visible ({:+.0} % of the tube)",
            if centre_seen { "seen" } else { "hidden" },
            100.0 * (got - visible) / whole
        );
    }
}
