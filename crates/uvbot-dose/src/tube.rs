//! One UV-C tube as a uniform line source (paper Eq. 1–3).
//!
//! A tube of length `L` emitting UV-C flux `Φ` is modelled as a line of
//! isotropic point sources, `Φ/L` watts per metre (paper Eq. 1). The
//! irradiance on a surface element with unit normal `n̂` at `p` is
//!
//! ```text
//! E = Φ/(4πL) ∫ max(0, d(ℓ)·n̂) / |d(ℓ)|³ dℓ,   d(ℓ) = c + ℓ â − p
//! ```
//!
//! (paper Eq. 2 with the cosine inside the integral). Only the part of the
//! tube in front of the surface's plane (`d·n̂ > 0`) contributes. Writing
//! `u = ℓ + w·â` with `w = c − p`, `h² = |w|² − (w·â)²`, `α = (w − (w·â)â)·n̂`
//! and `β = â·n̂`, the integrand is `(α + βu)/(u² + h²)^{3/2}`, whose
//! antiderivative is `α u/(h² √(u²+h²)) − β/√(u²+h²)`. [`Tube::irradiance_exact`]
//! evaluates it in a cancellation-free form.

use serde::{Deserialize, Serialize};
use uvbot_core::{Isometry3, Point3, UnitVector3, Vector3};

/// A straight UV-C tube: a uniform line source.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tube {
    /// Centre of the tube.
    pub center_m: Point3,
    /// Unit direction of the tube's axis.
    pub axis: UnitVector3,
    /// Emitting length of the tube, m.
    pub length_m: f64,
    /// UV-C (253.7 nm) flux emitted by the whole tube, W.
    pub uvc_flux_w: f64,
}

impl Tube {
    /// The same tube moved by a rigid transform (`world_from_body * self`).
    pub fn transformed(&self, world_from_body: &Isometry3) -> Tube {
        Tube {
            center_m: world_from_body * self.center_m,
            axis: UnitVector3::new_unchecked(world_from_body.rotation * self.axis.into_inner()),
            length_m: self.length_m,
            uvc_flux_w: self.uvc_flux_w,
        }
    }

    /// Point on the axis at signed distance `l_m` from the centre.
    pub fn point_at(&self, l_m: f64) -> Point3 {
        self.center_m + self.axis.into_inner() * l_m
    }

    /// The interval of axis coordinates `[l0, l1] ⊂ [a, b]` in front of the
    /// plane through `point` with normal `normal` (where `d·n̂ > 0`), or `None`.
    pub fn front_interval(
        &self,
        point: &Point3,
        normal: &UnitVector3,
        a_m: f64,
        b_m: f64,
    ) -> Option<(f64, f64)> {
        let w = self.center_m - point;
        let wn = w.dot(normal);
        let an = self.axis.dot(normal);
        // d(ℓ)·n̂ = wn + ℓ·an > 0
        let (mut lo, mut hi) = (a_m, b_m);
        if an == 0.0 {
            if wn <= 0.0 {
                return None;
            }
        } else {
            let root = -wn / an;
            if an > 0.0 {
                lo = lo.max(root);
            } else {
                hi = hi.min(root);
            }
        }
        (hi > lo).then_some((lo, hi))
    }

    /// Exact irradiance (W/m²) at `point` on a surface with unit `normal`,
    /// cosine inside the integral, over the whole tube.
    pub fn irradiance_exact(&self, point: &Point3, normal: &UnitVector3) -> f64 {
        let half = 0.5 * self.length_m;
        self.irradiance_exact_range(point, normal, -half, half)
    }

    /// Exact irradiance (W/m²) from the part `[a_m, b_m]` of the tube (axis
    /// coordinates from its centre). The flux density stays `Φ/L`.
    ///
    /// Returns `+∞` only when the point lies on the emitting segment itself.
    pub fn irradiance_exact_range(
        &self,
        point: &Point3,
        normal: &UnitVector3,
        a_m: f64,
        b_m: f64,
    ) -> f64 {
        let Some((l0, l1)) = self.front_interval(point, normal, a_m, b_m) else {
            return 0.0;
        };
        let axis: Vector3 = self.axis.into_inner();
        let w = self.center_m - point;
        let wa = w.dot(&axis);
        let w_perp = w - axis * wa;
        let h2 = w_perp.norm_squared();
        let alpha = w_perp.dot(normal);
        let beta = axis.dot(normal);
        let (u1, u2) = (l0 + wa, l1 + wa);
        let s1 = (u1 * u1 + h2).sqrt();
        let s2 = (u2 * u2 + h2).sqrt();
        if s1 == 0.0 || s2 == 0.0 || (h2 == 0.0 && u1 < 0.0 && u2 > 0.0) {
            return f64::INFINITY;
        }
        // Both brackets rewritten so that no difference of nearly equal terms
        // is formed: (u2/s2 − u1/s1)/h² and (1/s1 − 1/s2).
        let du_su = (u2 - u1) * (u2 + u1);
        let g = du_su / (s1 * s2 * (s1 + s2));
        let f = if u1 * u2 > 0.0 {
            du_su / (s1 * s2 * (u2 * s1 + u1 * s2))
        } else {
            (u2 / s2 - u1 / s1) / h2
        };
        let value =
            self.uvc_flux_w / (4.0 * std::f64::consts::PI * self.length_m) * (alpha * f + beta * g);
        value.max(0.0)
    }

    /// The paper's Eq. 3: the point-source line integral without the cosine,
    /// times the cosine taken outside, evaluated with `r̂` from the point to
    /// the tube's centre (clamped at zero when the centre is behind the
    /// surface). It integrates the whole tube, also the part behind the plane.
    pub fn irradiance_eq3(&self, point: &Point3, normal: &UnitVector3) -> f64 {
        let to_center = self.center_m - point;
        let r = to_center.norm();
        if r == 0.0 {
            return f64::INFINITY;
        }
        let cos = (to_center.dot(normal) / r).max(0.0);
        if cos == 0.0 {
            return 0.0;
        }
        let axis = self.axis.into_inner();
        // In the tube's frame: x along the axis (point's coordinate), ρ its
        // distance from the axis line.
        let x = (point - self.center_m).dot(&axis);
        let rho = ((point - self.center_m) - axis * x).norm();
        let half = 0.5 * self.length_m;
        let bracket = if rho == 0.0 {
            // limit of (atan(a/ρ)+atan(b/ρ))/ρ for a point on the axis line
            // beyond the tube: 1/(x−L/2) − 1/(x+L/2)
            let (a, b) = (x.abs() - half, x.abs() + half);
            if a <= 0.0 {
                return f64::INFINITY;
            }
            1.0 / a - 1.0 / b
        } else {
            (((half - x) / rho).atan() + ((half + x) / rho).atan()) / rho
        };
        self.uvc_flux_w / (4.0 * std::f64::consts::PI * self.length_m) * bracket * cos
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Eq. 2's integrand, evaluated literally (independent of the closed form).
    fn integrand(t: &Tube, p: &Point3, n: &UnitVector3, l: f64) -> f64 {
        let s = t.center_m + t.axis.into_inner() * l;
        let d = s - p;
        let r2 = d.norm_squared();
        let cos = d.dot(n) / r2.sqrt();
        t.uvc_flux_w / t.length_m / (4.0 * std::f64::consts::PI * r2) * cos.max(0.0)
    }

    /// One Simpson panel: its ends, the integrand at its ends and middle,
    /// and its Simpson estimate.
    #[derive(Clone, Copy)]
    struct Panel {
        a: f64,
        b: f64,
        fa: f64,
        fm: f64,
        fb: f64,
        whole: f64,
    }

    impl Panel {
        fn new(f: &dyn Fn(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64) -> Panel {
            let fm = f(0.5 * (a + b));
            Panel {
                a,
                b,
                fa,
                fm,
                fb,
                whole: (b - a) / 6.0 * (fa + 4.0 * fm + fb),
            }
        }
    }

    /// Adaptive Simpson quadrature with Richardson correction.
    fn adaptive_simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
        fn rec(f: &dyn Fn(f64) -> f64, p: Panel, tol: f64, depth: u32) -> f64 {
            let m = 0.5 * (p.a + p.b);
            let left = Panel::new(f, p.a, m, p.fa, p.fm);
            let right = Panel::new(f, m, p.b, p.fm, p.fb);
            let delta = left.whole + right.whole - p.whole;
            if depth == 0 || delta.abs() <= 15.0 * tol {
                return left.whole + right.whole + delta / 15.0;
            }
            rec(f, left, 0.5 * tol, depth - 1) + rec(f, right, 0.5 * tol, depth - 1)
        }
        rec(f, Panel::new(f, a, b, f(a), f(b)), tol, 40)
    }

    fn random_unit(rng: &mut ChaCha8Rng) -> UnitVector3 {
        loop {
            let v = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return UnitVector3::new_normalize(v);
            }
        }
    }

    fn random_tube(rng: &mut ChaCha8Rng) -> Tube {
        Tube {
            center_m: Point3::new(
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
            ),
            axis: random_unit(rng),
            length_m: rng.random_range(0.05..0.6),
            uvc_flux_w: rng.random_range(0.5..5.0),
        }
    }

    #[test]
    fn closed_form_matches_adaptive_quadrature_on_random_configurations() {
        let mut rng = ChaCha8Rng::seed_from_u64(20261213);
        let (mut near, mut crossing, mut checked) = (0, 0, 0);
        let mut worst = 0.0f64;
        while checked < 12_000 {
            let tube = random_tube(&mut rng);
            // distances from 2 mm to 3 m, log-uniform, so the near field is well covered
            let dist = 10f64.powf(rng.random_range(-2.7..0.5));
            let p = tube.center_m + random_unit(&mut rng).into_inner() * dist;
            let n = random_unit(&mut rng);
            let half = 0.5 * tube.length_m;
            let closed = tube.irradiance_exact(&p, &n);
            let f = |l: f64| integrand(&tube, &p, &n, l);
            // Split at the plane crossing and at the foot of the perpendicular so that the
            // quadrature sees smooth pieces (the split is a property of the integrand, not of
            // the closed form being tested).
            let mut cuts = vec![-half, half];
            let an = tube.axis.dot(&n);
            if an != 0.0 {
                let root = -(tube.center_m - p).dot(&n) / an;
                if root > -half && root < half {
                    cuts.push(root);
                    crossing += 1;
                }
            }
            let foot = (p - tube.center_m).dot(&tube.axis);
            if foot > -half && foot < half {
                cuts.push(foot);
            }
            cuts.sort_by(f64::total_cmp);
            let scale = tube.uvc_flux_w / (4.0 * std::f64::consts::PI * tube.length_m * dist);
            let quad: f64 = cuts
                .windows(2)
                .map(|w| adaptive_simpson(&f, w[0], w[1], 1e-10 * scale))
                .sum();
            if dist < tube.length_m {
                near += 1;
            }
            checked += 1;
            if quad <= 1e-12 * scale {
                assert!(closed <= 1e-9 * scale, "closed {closed} vs quad {quad}");
                continue;
            }
            let rel = (closed - quad).abs() / quad;
            worst = worst.max(rel);
            assert!(
                rel < 1e-3,
                "rel error {rel}: closed {closed} quad {quad} tube {tube:?} p {p} n {n:?}"
            );
        }
        assert!(near > 2_000, "near-field cases: {near}");
        assert!(crossing > 1_000, "plane-crossing cases: {crossing}");
        assert!(worst < 1e-5, "worst relative error {worst}");
    }

    #[test]
    fn zero_behind_the_half_space() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..2_000 {
            let tube = random_tube(&mut rng);
            let n = random_unit(&mut rng);
            // put the point so that the whole tube lies behind its plane
            let half = 0.5 * tube.length_m;
            let reach = half * tube.axis.dot(&n).abs();
            let p = tube.center_m + n.into_inner() * (reach + rng.random_range(0.001..1.0));
            assert_eq!(tube.irradiance_exact(&p, &n), 0.0);
        }
    }

    #[test]
    fn far_field_limit_is_inverse_square_cosine() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..2_000 {
            let tube = random_tube(&mut rng);
            let dir = random_unit(&mut rng);
            let r = 200.0 * tube.length_m;
            let p = tube.center_m + dir.into_inner() * r;
            let n = random_unit(&mut rng);
            let cos = (-dir.dot(&n)).max(0.0);
            let expected = tube.uvc_flux_w * cos / (4.0 * std::f64::consts::PI * r * r);
            let got = tube.irradiance_exact(&p, &n);
            // relative deviations of order (L/r) where the cosine is not small
            if cos > 0.05 {
                assert!(
                    ((got - expected) / expected).abs() < 1e-3,
                    "{got} vs {expected}"
                );
            } else {
                // grazing: each source point's cosine differs from the
                // centre's by at most (L/2)/r, so the error is below E₀·L/r
                let e0 = tube.uvc_flux_w / (4.0 * std::f64::consts::PI * r * r);
                assert!(
                    (got - expected).abs() <= e0 * tube.length_m / r,
                    "grazing: {got} vs {expected}"
                );
            }
        }
    }

    fn philips_4w() -> Tube {
        Tube {
            center_m: Point3::origin(),
            axis: Vector3::x_axis(),
            length_m: 0.136,
            uvc_flux_w: 0.9,
        }
    }

    /// Both models by Simpson's rule over the tube (20 000 intervals), apart
    /// from the closed forms: the exact one weighs each source point by its
    /// own cosine, Eq. 3 by the cosine towards the centre.
    fn by_quadrature(tube: &Tube, p: &Point3, n: &UnitVector3) -> (f64, f64) {
        let k = 20_000;
        let half = 0.5 * tube.length_m;
        let c = tube.center_m - p;
        let cos_c = (c.dot(n) / c.norm()).max(0.0);
        let (mut exact, mut eq3) = (0.0, 0.0);
        for i in 0..=k {
            let l = -half + tube.length_m * i as f64 / k as f64;
            let w = if i == 0 || i == k {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let d = tube.center_m + tube.axis.into_inner() * l - p;
            let r2 = d.norm_squared();
            exact += w * (d.dot(n) / r2.sqrt()).max(0.0) / r2;
            eq3 += w * cos_c / r2;
        }
        let h = tube.length_m / k as f64 / 3.0;
        let scale = tube.uvc_flux_w / (4.0 * std::f64::consts::PI * tube.length_m);
        (scale * exact * h, scale * eq3 * h)
    }

    #[test]
    fn eq3_versus_exact_at_20_30_40_cm() {
        // A point facing the tube straight on, beneath its centre and 10 cm
        // along the axis, at the distances of the paper's meter validation
        // (Fig. 6); Eq. 3's excess over the exact model, in %, by quadrature.
        let tube = philips_4w();
        let n = UnitVector3::new_normalize(Vector3::new(0.0, 0.0, 1.0));
        for (z, centre_pct, off_pct) in [(0.2, 1.81, 0.45), (0.3, 0.83, 0.25), (0.4, 0.47, 0.27)] {
            let p = Point3::new(0.0, 0.0, -z);
            let exact = tube.irradiance_exact(&p, &n);
            let eq3 = tube.irradiance_eq3(&p, &n);
            // independent closed forms on the centre line:
            // exact = Φ/(4πL)·L/(z√(z²+L²/4)),  Eq. 3 = Φ/(4πL)·2·atan(L/2z)/z
            let half = 0.5 * tube.length_m;
            let exact_ref = tube.uvc_flux_w / (4.0 * std::f64::consts::PI * tube.length_m)
                * (2.0 * half / (z * (z * z + half * half).sqrt()));
            let eq3_ref = tube.uvc_flux_w / (4.0 * std::f64::consts::PI * tube.length_m)
                * (2.0 * (half / z).atan() / z);
            assert!(((exact - exact_ref) / exact_ref).abs() < 1e-12);
            assert!(((eq3 - eq3_ref) / eq3_ref).abs() < 1e-12);
            let rel = 100.0 * (eq3 / exact - 1.0);
            assert!(
                (rel - centre_pct).abs() < 0.005,
                "on-centre at {z} m: {rel} %"
            );
            // 10 cm sideways along the axis, against the quadrature of both models
            let p = Point3::new(0.1, 0.0, -z);
            let (exact_q, eq3_q) = by_quadrature(&tube, &p, &n);
            let exact = tube.irradiance_exact(&p, &n);
            let eq3 = tube.irradiance_eq3(&p, &n);
            assert!(
                ((exact - exact_q) / exact_q).abs() < 1e-9,
                "{exact} vs {exact_q}"
            );
            assert!(((eq3 - eq3_q) / eq3_q).abs() < 1e-9, "{eq3} vs {eq3_q}");
            let rel_off = 100.0 * (eq3 / exact - 1.0).abs();
            assert!(
                (rel_off - off_pct).abs() < 0.005,
                "off-axis at {z} m: {rel_off} %"
            );
        }
    }

    #[test]
    fn eq3_gives_light_from_behind_the_plane_where_exact_gives_none_of_it() {
        // Surface normal tilted along the tube: part of the tube is behind the plane.
        let tube = philips_4w();
        let n = UnitVector3::new_normalize(Vector3::new(1.0, 0.0, 0.05));
        let p = Point3::new(0.0, 0.0, -0.01);
        let exact = tube.irradiance_exact(&p, &n);
        let eq3 = tube.irradiance_eq3(&p, &n);
        assert!(exact > 0.0 && eq3 > 0.0);
        assert!((eq3 - exact).abs() / exact > 0.2);
    }

    #[test]
    fn ranges_add_up_to_the_whole() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..1_000 {
            let tube = random_tube(&mut rng);
            let p =
                tube.center_m + random_unit(&mut rng).into_inner() * rng.random_range(0.05..2.0);
            let n = random_unit(&mut rng);
            let half = 0.5 * tube.length_m;
            let k = 7;
            let parts: f64 = (0..k)
                .map(|i| {
                    let a = -half + tube.length_m * i as f64 / k as f64;
                    let b = -half + tube.length_m * (i + 1) as f64 / k as f64;
                    tube.irradiance_exact_range(&p, &n, a, b)
                })
                .sum();
            let whole = tube.irradiance_exact(&p, &n);
            assert!((parts - whole).abs() <= 1e-9 * whole.max(1e-12));
        }
    }
}
