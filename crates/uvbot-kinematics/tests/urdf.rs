#![allow(clippy::unwrap_used)]
//! The project's TM5-700 chain against the manufacturer's URDF read by an
//! independent reader (urdf-rs), with transforms composed here from plain
//! matrices.

use nalgebra::{Matrix3, Matrix4, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_kinematics::{Chain, KinematicsError};

const URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/tm5-700-nominal.urdf"
);

fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}
/// Rotation by `angle` about a unit `axis` (Rodrigues).
fn rot_axis(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let k = axis.normalize();
    let kx = Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    Matrix3::identity() + kx * angle.sin() + kx * kx * (1.0 - angle.cos())
}
fn homogeneous(r: Matrix3<f64>, t: Vector3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&t);
    m
}

/// Link frames from the URDF: base → … → flange, every joint on the way.
fn urdf_frames(robot: &urdf_rs::Robot, q: &[f64; 6]) -> Vec<(String, Matrix4<f64>)> {
    let mut out = Vec::new();
    let mut link = "base".to_string();
    let mut t = Matrix4::identity();
    let mut k = 0;
    while let Some(j) = robot.joints.iter().find(|j| j.parent.link == link) {
        let o = &j.origin;
        let r = rot_z(o.rpy[2]) * rot_y(o.rpy[1]) * rot_x(o.rpy[0]);
        t *= homogeneous(r, Vector3::new(o.xyz[0], o.xyz[1], o.xyz[2]));
        if matches!(j.joint_type, urdf_rs::JointType::Revolute) {
            let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
            t *= homogeneous(rot_axis(a, q[k]), Vector3::zeros());
            k += 1;
        }
        link = j.child.link.clone();
        out.push((link.clone(), t));
    }
    out
}

#[test]
fn forward_kinematics_matches_the_manufacturers_urdf() {
    let robot = urdf_rs::read_file(URDF).unwrap();
    let chain = Chain::tm5_700();
    chain.validate().unwrap();
    // limits and speeds are the file's
    for j in &chain.joints {
        let u = robot.joints.iter().find(|u| u.name == j.name).unwrap();
        assert!((u.limit.lower - j.lower_rad).abs() < 1e-12, "{}", j.name);
        assert!((u.limit.upper - j.upper_rad).abs() < 1e-12, "{}", j.name);
        assert!(
            (u.limit.velocity - j.max_speed_rad_per_s).abs() < 1e-12,
            "{}",
            j.name
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let mut worst: f64 = 0.0;
    for _ in 0..10_000 {
        let q: [f64; 6] = std::array::from_fn(|k| {
            rng.random_range(chain.joints[k].lower_rad..chain.joints[k].upper_rad)
        });
        let ours = chain.link_frames(&q).unwrap();
        let theirs = urdf_frames(&robot, &q);
        for (name, m) in &theirs {
            let idx = match name.as_str() {
                "link_0" => 0,
                "flange" => 6,
                n => n.trim_start_matches("link_").parse::<usize>().unwrap(),
            };
            let h = ours[idx].to_homogeneous();
            let dp = (h.fixed_view::<3, 1>(0, 3) - m.fixed_view::<3, 1>(0, 3)).norm();
            let dr = (h.fixed_view::<3, 3>(0, 0) - m.fixed_view::<3, 3>(0, 0))
                .abs()
                .max();
            worst = worst.max(dp);
            assert!(dp < 1e-9 && dr < 1e-9, "{name} at {q:?}: {dp} m, {dr}");
        }
        assert_eq!(theirs.len(), 8, "base_fixed, six joints, flange_fixed");
    }
    eprintln!("worst position difference over 10 000 configurations: {worst:.2e} m");
}

#[test]
fn bad_joints_and_limits_are_refused() {
    let chain = Chain::tm5_700();
    assert!(matches!(
        chain.link_frames(&[0.0; 5]),
        Err(KinematicsError::BadJoints(_))
    ));
    assert!(matches!(
        chain.link_frames(&[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]),
        Err(KinematicsError::BadJoints(_))
    ));
    let mut bad = chain.clone();
    bad.joints[2].lower_rad = 3.0;
    let e = bad.validate().unwrap_err();
    assert!(e.to_string().contains("joint_3"), "{e}");
    let mut bad = chain.clone();
    bad.joints[4].max_speed_rad_per_s = 0.0;
    assert!(bad.validate().is_err());
    let mut bad = chain;
    bad.flange_from_head = uvbot_core::Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        bad.validate(),
        Err(KinematicsError::BadTransform(_))
    ));
}

#[test]
fn the_wrist_reaches_farthest_with_the_elbow_stretched() {
    // the wrist centre's distance from the shoulder (joint 2's origin) is
    // largest with the elbow straight (q3 = 0, the zero pose: links 2 and 3
    // in line), whatever the other joints: sampled over the joint limits it
    // never exceeds that and comes within 2 mm of it. (The datasheet's
    // "700 mm reach" lies between this wrist distance, 652 mm, and the
    // flange's.)
    let chain = Chain::tm5_700();
    let zero = chain.link_frames(&[0.0; 6]).unwrap();
    let shoulder = zero[2].translation.vector;
    let stretched = (zero[4].translation.vector - shoulder).norm();
    assert!((stretched - 0.652).abs() < 0.001, "{stretched}");
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut far: f64 = 0.0;
    for _ in 0..20_000 {
        let q: [f64; 6] = std::array::from_fn(|k| {
            rng.random_range(chain.joints[k].lower_rad..chain.joints[k].upper_rad)
        });
        let f = chain.link_frames(&q).unwrap();
        // joint 2's origin does not move with joints 2 to 6
        assert!(
            (f[2].translation.vector
                - chain.link_frames(&[q[0], 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap()[2]
                    .translation
                    .vector)
                .norm()
                < 1e-12
        );
        far = far.max((f[4].translation.vector - f[2].translation.vector).norm());
    }
    assert!(
        far <= stretched + 1e-9 && far > stretched - 0.002,
        "{far} vs {stretched}"
    );
}
