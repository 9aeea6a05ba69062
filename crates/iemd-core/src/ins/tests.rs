use super::*;
use crate::simulate::{AccelErrorModel, GRAVITY, GyroErrorModel, Profile, Simulation, simulate};

fn euler(r: f64, p: f64, y: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(r, p, y)
}

/// The conventions of the module doc hold for nalgebra's quaternions: ZYX Euler
/// angles are Rz(yaw) Ry(pitch) Rx(roll), `q * v` takes body vectors to NED, and the
/// rotation vector gives the rotation of its length.
#[test]
fn quaternions_follow_the_module_conventions() {
    let (r, p, y) = (0.3, -0.2, 2.5);
    let q = euler(r, p, y);
    let (er, ep, ey) = q.euler_angles();
    assert!((er - r).abs() < 1e-12 && (ep - p).abs() < 1e-12 && (ey - y).abs() < 1e-12);
    let zyx = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, y))
        * UnitQuaternion::from_scaled_axis(Vector3::new(0.0, p, 0.0))
        * UnitQuaternion::from_scaled_axis(Vector3::new(r, 0.0, 0.0));
    assert!(q.angle_to(&zyx) < 1e-12);
    let [w, x, yq, z] = [q.w, q.i, q.j, q.k];
    assert!((w * w + x * x + yq * yq + z * z - 1.0).abs() < 1e-15 && w > 0.0);
    // Body x axis in NED: (cos y cos p, sin y cos p, -sin p).
    let x = q * Vector3::x();
    assert!((x[0] - y.cos() * p.cos()).abs() < 1e-12);
    assert!((x[1] - y.sin() * p.cos()).abs() < 1e-12);
    assert!((x[2] + p.sin()).abs() < 1e-12);
    assert!(
        (UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 3.0_f64)).angle() - 3.0).abs()
            < 1e-12
    );
    assert!(q.angle_to(&q) < 1e-12);
    // Small rotation vectors keep their full precision.
    let tiny = UnitQuaternion::from_scaled_axis(Vector3::new(3e-12_f64, -4e-12, 0.0));
    assert!((tiny.angle() - 5e-12).abs() < 1e-24);
}

#[test]
fn somigliana_gravity_matches_published_values() {
    // WGS-84 normal gravity on the ellipsoid: equator 9.7803253359, pole 9.8321849378.
    assert!((normal_gravity(0.0, 0.0) - 9.780_325_335_9).abs() < 1e-9);
    assert!(
        (normal_gravity(std::f64::consts::FRAC_PI_2 - 1e-12, 0.0) - 9.832_184_937_8).abs() < 1e-8
    );
    // Free-air gradient about 3.086e-6 s^-2 at mid latitudes.
    let d = normal_gravity(0.785, 0.0) - normal_gravity(0.785, 1000.0);
    assert!((d - 3.086e-3).abs() < 1e-5, "{d}");
}

/// The perfect readings of an IMU at rest with attitude `q` at latitude `lat`,
/// height `h`: omega_ib^b = C_bn omega_ie^n and f^b = C_bn (0, 0, -gamma).
fn at_rest(ins: &Ins, q: UnitQuaternion<f64>, pos: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let w = q.inverse() * ins.earth_rate_at(&pos);
    let f = q.inverse() * Vector3::new(0.0, 0.0, -ins.gravity_at(&pos));
    (w, f)
}

#[test]
fn stationary_imu_with_perfect_data_stays_put() {
    let ins = Ins::new(InsConfig::default()).unwrap();
    let pos = Vector3::new(0.8, 0.2, 250.0);
    let q0 = euler(0.05, -0.1, 1.2);
    let (w, f) = at_rest(&ins, q0, pos);
    let mut st = State::new(q0, [0.0; 3], pos);
    let fs = 100.0;
    st.prime(&ins, w, f);
    for _ in 0..(60.0 * fs) as usize {
        ins.step(&mut st, w, f, 1.0 / fs);
    }
    let d = ned_offset(pos, st.position);
    let dist = d.norm();
    assert!(dist < 1e-3, "moved {dist} m: {d:?}");
    let att = q0.angle_to(&st.attitude);
    assert!(att < 1e-9, "attitude moved {att} rad");
    // Without Earth rate in the mechanisation the same readings do drift: the test
    // can fail.
    let off = Ins::new(InsConfig {
        earth_rate: false,
        transport_rate: false,
        ..InsConfig::default()
    })
    .unwrap();
    let mut st = State::new(q0, [0.0; 3], pos);
    st.prime(&off, w, f);
    for _ in 0..(60.0 * fs) as usize {
        off.step(&mut st, w, f, 1.0 / fs);
    }
    let d = ned_offset(pos, st.position);
    assert!(d[0].hypot(d[1]) > 0.01, "{d:?}");
}

#[test]
fn constant_rate_turn_gives_the_right_heading() {
    let ins = Ins::new(InsConfig {
        gyro_unit: RateUnit::DegPerS,
        ..InsConfig::flat(GRAVITY)
    })
    .unwrap();
    // Level, 10 deg/s about body down for 9 s -> heading 90 deg; then 36 s more -> 450.
    let mut st = State::new(UnitQuaternion::identity(), [0.0; 3], [0.0; 3]);
    let f = [0.0, 0.0, -GRAVITY];
    let w = [0.0, 0.0, 10.0];
    st.prime(&ins, w, f);
    let fs = 200.0;
    for _ in 0..(9.0 * fs) as usize {
        ins.step(&mut st, w, f, 1.0 / fs);
    }
    let e = st.attitude.euler_angles();
    assert!((e.2 - std::f64::consts::FRAC_PI_2).abs() < 1e-10, "{e:?}");
    assert!(e.0.abs() < 1e-12 && e.1.abs() < 1e-12);
    assert!(
        st.position.iter().all(|p| p.abs() < 1e-9),
        "{:?}",
        st.position
    );
}

/// A rotation about a moving axis (coning-like): q(t) = qz(a t) qx(b t) has the body
/// rate (b, a sin bt, a cos bt). The error falls about 4x when the step halves
/// (second order), and the coning term matters.
#[test]
fn rotation_about_a_moving_axis_is_second_order() {
    let (a, b) = (0.7, 1.3);
    let truth = |t: f64| {
        UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, a * t))
            * UnitQuaternion::from_scaled_axis(Vector3::new(b * t, 0.0, 0.0))
    };
    let dur = 30.0;
    let err = |fs: f64, coning: bool| {
        let n = (dur * fs) as usize + 1;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / fs).collect();
        let wx: Vec<f64> = t.iter().map(|_| b).collect();
        let wy: Vec<f64> = t.iter().map(|&t| a * (b * t).sin()).collect();
        let wz: Vec<f64> = t.iter().map(|&t| a * (b * t).cos()).collect();
        let q = if coning {
            integrate_attitude(UnitQuaternion::identity(), [&wx, &wy, &wz], 1.0 / fs)
        } else {
            let mut q = UnitQuaternion::identity();
            for k in 1..n {
                let phi = Vector3::new(
                    0.5 * (wx[k - 1] + wx[k]) / fs,
                    0.5 * (wy[k - 1] + wy[k]) / fs,
                    0.5 * (wz[k - 1] + wz[k]) / fs,
                );
                q *= UnitQuaternion::from_scaled_axis(phi);
                q.renormalize();
            }
            q
        };
        truth(t[n - 1]).angle_to(&q)
    };
    let (e1, e2) = (err(50.0, true), err(100.0, true));
    // Measured: 1.18e-3 and 2.96e-4 rad after 30 s at |omega| = 1.5 rad/s; 2.37e-3
    // without the coning term.
    assert!(e1 < 2e-3, "{e1}");
    assert!(e1 / e2 > 3.5, "{e1} {e2}");
    let plain = err(50.0, false);
    assert!(plain > 1.5 * e1, "without coning {plain}, with {e1}");
}

#[test]
fn simulated_vehicle_with_perfect_sensors_reproduces_its_trajectory() {
    // The simulator's vehicle is flat-earth, non-rotating, g = 9.80665 along down:
    // the INS runs with the same model (Earth and transport rate off, constant g).
    let fs = 300.0;
    let sim = Simulation {
        profile: Profile::Vehicle,
        gyro: GyroErrorModel::default(),
        accel: AccelErrorModel::default(),
        fs,
        duration_s: 600.0,
        axes: 3,
        seed: 1,
    };
    let out = simulate(&sim).unwrap();
    let nav = out.nav.as_ref().unwrap();
    let acc = out.accel.as_ref().unwrap();
    assert_eq!(&out.gyro, &out.truth_gyro);
    let ins = Ins::new(InsConfig {
        gyro_unit: RateUnit::DegPerS,
        ..InsConfig::flat(GRAVITY)
    })
    .unwrap();
    let a0 = [0, 1, 2].map(|i| nav.attitude_deg[i][0].to_radians());
    let st = State::new(
        euler(a0[0], a0[1], a0[2]),
        [0, 1, 2].map(|i| nav.velocity_m_per_s[i][0]),
        [0, 1, 2].map(|i| nav.position_m[i][0]),
    );
    let tr = ins
        .integrate(
            &st,
            [&out.gyro[0], &out.gyro[1], &out.gyro[2]],
            [&acc[0], &acc[1], &acc[2]],
            1.0 / fs,
        )
        .unwrap();
    let n = out.time.len();
    let mut max_err: f64 = 0.0;
    for k in 0..n {
        let e = (0..3)
            .map(|i| (tr.position[i][k] - nav.position_m[i][k]).powi(2))
            .sum::<f64>()
            .sqrt();
        max_err = max_err.max(e);
    }
    let last = n - 1;
    let dist = nav.position_m[0][last].hypot(nav.position_m[1][last]);
    let path: f64 = (1..n)
        .map(|k| {
            (nav.position_m[0][k] - nav.position_m[0][k - 1])
                .hypot(nav.position_m[1][k] - nav.position_m[1][k - 1])
        })
        .sum();
    println!("max position error {max_err} m over {path} m driven");
    assert!(max_err < 0.1, "max position error {max_err} m");
    assert!(path > 3000.0 && dist > 100.0, "{path} {dist}");
    let yaw = tr.attitude[last].euler_angles().2;
    let dyaw =
        (yaw - nav.attitude_deg[2][last].to_radians()).rem_euclid(2.0 * std::f64::consts::PI);
    assert!(dyaw.min(2.0 * std::f64::consts::PI - dyaw) < 1e-6, "{dyaw}");
}

#[test]
fn bad_options_and_records_are_errors() {
    assert!(
        Ins::new(InsConfig {
            position: PositionFrame::Local,
            ..InsConfig::default()
        })
        .is_err()
    );
    assert!(Ins::new(InsConfig::flat(f64::NAN)).is_err());
    let ins = Ins::new(InsConfig::flat(GRAVITY)).unwrap();
    let st = State::new(UnitQuaternion::identity(), [0.0; 3], [0.0; 3]);
    let a = [0.0; 4];
    let b = [0.0; 3];
    assert!(matches!(
        ins.integrate(&st, [&a, &a, &b], [&a, &a, &a], 0.01),
        Err(Error::AxisLength { axis: 2, .. })
    ));
    let nan = [0.0, f64::NAN, 0.0, 0.0];
    assert!(matches!(
        ins.integrate(&st, [&a, &a, &a], [&a, &nan, &a], 0.01),
        Err(Error::NonFinite { index: 1, .. })
    ));
    assert!(ins.integrate(&st, [&a, &a, &a], [&a, &a, &a], 0.0).is_err());
    assert!(
        ins.integrate(&st, [&[], &[], &[]], [&[], &[], &[]], 0.01)
            .is_err()
    );
    let json = serde_json::to_string(&InsConfig::default()).unwrap();
    let back: InsConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, InsConfig::default());
    assert!(serde_json::from_str::<InsConfig>(r#"{"earth_rat": true}"#).is_err());
}
