//! Lamp assemblies and their motion: the three-tube head, the back lamps,
//! and an [`Emitter`] — a rigid set of tubes moved along one path segment.

use serde::{Deserialize, Serialize};
use uvbot_core::{Isometry3, Point3, UnitVector3, Vector3};

use crate::Tube;

/// A lamp type: emitting length and UV-C output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LampSpec {
    /// Emitting length, m.
    pub length_m: f64,
    /// UV-C flux at 253.7 nm, W.
    pub uvc_flux_w: f64,
}

impl LampSpec {
    /// Philips TUV 4 W: ≈ 0.9 W UV-C over 0.136 m (a documented assumption:
    /// low-pressure mercury turns about a quarter of its input into 253.7 nm).
    pub const PHILIPS_4W: LampSpec = LampSpec {
        length_m: 0.136,
        uvc_flux_w: 0.9,
    };
    /// Philips TUV 15 W: ≈ 4.0 W UV-C over 0.437 m (same assumption).
    pub const PHILIPS_15W: LampSpec = LampSpec {
        length_m: 0.437,
        uvc_flux_w: 4.0,
    };

    /// A tube of this type at `center_m` along `axis`.
    pub fn tube(&self, center_m: Point3, axis: UnitVector3) -> Tube {
        Tube {
            center_m,
            axis,
            length_m: self.length_m,
            uvc_flux_w: self.uvc_flux_w,
        }
    }
}

/// The end-effector head (paper Fig. 4–5): tubes along the head's x axis at
/// `y = +d, 0, −d`, the head facing its +z axis towards the surface.
pub fn head_tubes(lamp: LampSpec, spacing_m: f64) -> Vec<Tube> {
    [spacing_m, 0.0, -spacing_m]
        .into_iter()
        .map(|y| lamp.tube(Point3::new(0.0, y, 0.0), Vector3::x_axis()))
        .collect()
}

/// A rigid set of tubes (given in its body frame) moved at constant speed
/// from `world_from_body_start` to `world_from_body_end` (linear in
/// position, spherical-linear in rotation). A standing emitter has equal
/// start and end poses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Emitter {
    /// Tubes in the body frame.
    pub tubes_in_body: Vec<Tube>,
    /// Body pose at the start of the segment.
    pub world_from_body_start: Isometry3,
    /// Body pose at the end of the segment.
    pub world_from_body_end: Isometry3,
}

/// An [`Emitter`]'s tubes placed in the world ([`Emitter::placed`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedEmitter {
    /// Each quadrature node's weight and the tubes there.
    pub nodes: Vec<(f64, Vec<Tube>)>,
    /// The tubes at the middle of the motion.
    pub mid: Vec<Tube>,
}

impl PlacedEmitter {
    /// As [`Emitter::mean_irradiance`], the same numbers.
    pub fn mean_irradiance(&self, point: &Point3, normal: &UnitVector3) -> f64 {
        self.nodes
            .iter()
            .map(|(w, tubes)| {
                w * tubes
                    .iter()
                    .map(|tb| tb.irradiance_exact(point, normal))
                    .sum::<f64>()
            })
            .sum()
    }
}

/// Gauss–Legendre 3-point rule on [0, 1]: exact for polynomials of degree 5.
const GAUSS3: [(f64, f64); 3] = [
    (0.112_701_665_379_258_3, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];

impl Emitter {
    /// A standing emitter.
    pub fn standing(tubes_in_body: Vec<Tube>, world_from_body: Isometry3) -> Self {
        Emitter {
            tubes_in_body,
            world_from_body_start: world_from_body,
            world_from_body_end: world_from_body,
        }
    }

    /// `true` when start and end poses coincide.
    pub fn is_standing(&self) -> bool {
        self.world_from_body_start == self.world_from_body_end
    }

    /// The body pose at fraction `t ∈ [0, 1]` of the segment.
    pub fn pose_at(&self, t: f64) -> Isometry3 {
        self.world_from_body_start
            .lerp_slerp(&self.world_from_body_end, t)
    }

    /// The tubes in the world at fraction `t` of the segment.
    pub fn tubes_at(&self, t: f64) -> Vec<Tube> {
        let pose = self.pose_at(t);
        self.tubes_in_body
            .iter()
            .map(|tb| tb.transformed(&pose))
            .collect()
    }

    /// Quadrature nodes `(t, weight)` used to average over the segment.
    pub fn nodes(&self) -> &'static [(f64, f64)] {
        if self.is_standing() {
            &[(0.5, 1.0)]
        } else {
            &GAUSS3
        }
    }

    /// Mean irradiance (W/m²) over the segment, exact model, no occlusion.
    pub fn mean_irradiance(&self, point: &Point3, normal: &UnitVector3) -> f64 {
        self.nodes()
            .iter()
            .map(|&(t, w)| {
                w * self
                    .tubes_at(t)
                    .iter()
                    .map(|tb| tb.irradiance_exact(point, normal))
                    .sum::<f64>()
            })
            .sum()
    }

    /// The emitter's world tubes at each quadrature node and at its middle,
    /// computed once (a matrix assembly evaluates each emitter on every
    /// point; placing its tubes per pair was a fifth of the work).
    pub fn placed(&self) -> PlacedEmitter {
        PlacedEmitter {
            nodes: self
                .nodes()
                .iter()
                .map(|&(t, w)| (w, self.tubes_at(t)))
                .collect(),
            mid: self.tubes_at(0.5),
        }
    }

    /// Length travelled by the body origin, m.
    pub fn travel_m(&self) -> f64 {
        (self.world_from_body_end.translation.vector
            - self.world_from_body_start.translation.vector)
            .norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uvbot_core::UnitQuaternion;

    #[test]
    fn moving_mean_matches_fine_riemann_average() {
        let tubes = head_tubes(LampSpec::PHILIPS_4W, 0.04);
        let facing_down =
            uvbot_core::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let e = Emitter {
            tubes_in_body: tubes,
            world_from_body_start: Isometry3::from_parts(
                Vector3::new(-0.05, 0.0, 0.3).into(),
                facing_down,
            ),
            world_from_body_end: Isometry3::from_parts(
                Vector3::new(0.05, 0.0, 0.3).into(),
                facing_down,
            ),
        };
        let p = Point3::new(0.02, 0.03, 0.0);
        let n = Vector3::z_axis();
        let k = 20_000;
        let riemann: f64 = (0..k)
            .map(|i| {
                let t = (i as f64 + 0.5) / k as f64;
                e.tubes_at(t)
                    .iter()
                    .map(|tb| tb.irradiance_exact(&p, &n))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / k as f64;
        let mean = e.mean_irradiance(&p, &n);
        assert!(
            ((mean - riemann) / riemann).abs() < 1e-5,
            "{mean} vs {riemann}"
        );
    }

    #[test]
    fn placed_tubes_give_the_same_numbers() {
        // moving and standing emitters at seeded poses, on seeded points:
        // the tubes placed once give every irradiance to the last bit
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let pose = |rng: &mut rand_chacha::ChaCha8Rng| {
            let axis = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            Isometry3::from_parts(
                Vector3::new(
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                    rng.random_range(0.2..0.8),
                )
                .into(),
                UnitQuaternion::from_scaled_axis(axis),
            )
        };
        for k in 0..50 {
            let start = pose(&mut rng);
            let e = Emitter {
                tubes_in_body: head_tubes(LampSpec::PHILIPS_4W, 0.04),
                world_from_body_start: start,
                world_from_body_end: if k % 5 == 0 { start } else { pose(&mut rng) },
            };
            let placed = e.placed();
            assert_eq!(placed.mid, e.tubes_at(0.5));
            for _ in 0..20 {
                let p = Point3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    0.0,
                );
                let n = UnitVector3::new_normalize(Vector3::new(
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                    1.0,
                ));
                let (a, b) = (e.mean_irradiance(&p, &n), placed.mean_irradiance(&p, &n));
                assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
            }
        }
    }

    #[test]
    fn a_turning_head_is_averaged_over_its_turn() {
        // the head faces down and turns 30° about its facing while it moves
        // 10 cm: the pose at t is built here by hand (translation linear, the
        // turn's angle linear), the tubes placed from it, and the mean
        // irradiance compared with a fine Riemann average over that motion
        let lamp = LampSpec::PHILIPS_4W;
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let turn = 30f64.to_radians();
        let (a, b) = (Vector3::new(-0.05, 0.0, 0.3), Vector3::new(0.05, 0.02, 0.3));
        let by_hand = |t: f64| {
            let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn * t) * down;
            Isometry3::from_parts((a + (b - a) * t).into(), r)
        };
        let e = Emitter {
            tubes_in_body: head_tubes(lamp, 0.035),
            world_from_body_start: by_hand(0.0),
            world_from_body_end: by_hand(1.0),
        };
        for t in [0.0, 0.25, 0.5, 0.9, 1.0] {
            let (got, want) = (e.pose_at(t), by_hand(t));
            assert!((got.translation.vector - want.translation.vector).norm() < 1e-12);
            assert!(got.rotation.angle_to(&want.rotation) < 1e-12, "t = {t}");
        }
        let n = Vector3::z_axis();
        for p in [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.06, -0.04, 0.0),
            Point3::new(-0.1, 0.1, 0.1),
        ] {
            let k = 20_000;
            let riemann: f64 = (0..k)
                .map(|i| {
                    let pose = by_hand((i as f64 + 0.5) / k as f64);
                    [0.035, 0.0, -0.035]
                        .iter()
                        .map(|&y| {
                            let tube = lamp.tube(
                                pose * Point3::new(0.0, y, 0.0),
                                UnitVector3::new_normalize(pose.rotation * Vector3::x()),
                            );
                            tube.irradiance_exact(&p, &n)
                        })
                        .sum::<f64>()
                })
                .sum::<f64>()
                / k as f64;
            let mean = e.mean_irradiance(&p, &n);
            // three Gauss nodes over a turning, moving head: within 0.1 %
            assert!(
                ((mean - riemann) / riemann).abs() < 1e-3,
                "{p}: {mean} vs {riemann}"
            );
        }
    }
}
