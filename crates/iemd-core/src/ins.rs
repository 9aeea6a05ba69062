//! Strapdown inertial navigation in a local-level NED frame.
//!
//! # Frames, units and conventions
//!
//! - Navigation frame n: local level, x north, y east, z down (NED). Body frame b:
//!   forward, right, down (FRD), the axes of the IMU (the simulator's `vehicle`
//!   profile uses the same frames).
//! - Types: vectors are [`nalgebra::Vector3<f64>`] and attitudes
//!   [`nalgebra::UnitQuaternion<f64>`] (re-exported here as [`Vector3`] and
//!   [`UnitQuaternion`]), the types of the Rust navigation crates (the `ahrs` crate's
//!   filters take and return them). Inputs are `impl Into<Vector3<f64>>`, so `[f64; 3]`
//!   arrays are accepted as they are; `v.into()` (or `<[f64; 3]>::from(v)`) turns a
//!   vector back into an array. Beware nalgebra's `Quaternion::from([f64; 4])` and
//!   `coords` order the parts `[x, y, z, w]`; `Quaternion::new(w, x, y, z)` and the
//!   fields `q.w, q.i, q.j, q.k` are the `[w, x, y, z]` of this doc.
//! - Attitude: the unit quaternion `q = [w, x, y, z]` (Hamilton product) that takes
//!   body vectors into the navigation frame, `v_n = q v_b q*` (the DCM C_nb; `q * v_b`
//!   in nalgebra). `UnitQuaternion::from_euler_angles(roll, pitch, yaw)` and
//!   `q.euler_angles()` convert ZYX Euler angles (roll phi, pitch theta, yaw psi, rad):
//!   C_nb = Rz(psi) Ry(theta) Rx(phi).
//! - Inputs of [`Ins::step`]: the angular rate of the body in inertial space,
//!   omega_ib^b, in **rad/s** (or deg/s with [`InsConfig::gyro_unit`] = `deg_per_s`;
//!   the simulator writes deg/s) and the specific force f^b = a - g in **m/s^2** (an
//!   accelerometer at rest and level reads (0, 0, -g)). Each sample is the
//!   instantaneous value at its time t_k (as the simulator and most logs give them,
//!   not increments).
//! - Position ([`PositionFrame`]): `geodetic` (default) holds latitude and longitude
//!   in rad and height above the WGS-84 ellipsoid in m; `local` holds north, east and
//!   down in m from a fixed origin (a flat tangent plane at `origin_latitude_rad`,
//!   `origin_height_m`), where gravity and Earth rate are those of the origin.
//!   [`ned_offset`] turns two geodetic positions into north/east/down metres.
//!
//! # Mechanisation (one step from t_{k-1} to t_k, h = t_k - t_{k-1})
//!
//! Between two samples the rate and the specific force are taken linear in time,
//! omega(t) = omega_0 + (omega_1 - omega_0) t / h (likewise f). Then:
//!
//! ```text
//! body rotation vector      phi   = (omega_0 + omega_1) h / 2 + h^2 / 12 omega_0 x omega_1
//! half-interval             phi_m = omega_0 h / 2 + (omega_1 - omega_0) h / 8 + h^2 / 96 omega_0 x omega_1
//! velocity increment (b_{k-1} frame, Simpson's rule on the rotated specific force)
//!                           dv_b  = h / 6 (f_0 + 4 R(phi_m) (f_0 + f_1) / 2 + R(phi) f_1)
//! navigation-frame rotation zeta  = (omega_ie^n + omega_en^n) h
//! attitude                  q_k   = q(-zeta) q_{k-1} q(phi),   q(r) = [cos |r|/2, sin(|r|/2) r/|r|]
//! velocity                  v_k   = v_{k-1} + (I - [zeta x] / 2) C_nb,k-1 dv_b
//!                                   + (g^n - (2 omega_ie^n + omega_en^n) x v_{k-1}) h
//! position (geodetic)       lat  += h vN_m / (R_M + h_m),  lon += h vE_m / ((R_N + h_m) cos lat_m),
//!                           height -= h vD_m    (_m: mean of both ends, trapezoid)
//! position (local)          p_k   = p_{k-1} + h (v_{k-1} + v_k) / 2
//! ```
//!
//! The h^2/12 omega_0 x omega_1 term is the coning correction of the rotation vector
//! (the Bortz equation integrated under the linear-rate model); the attitude error
//! is third order per step, second order overall. The Simpson velocity increment
//! includes rotation (sculling) of the specific force during the interval.
//!
//! With Earth rate: omega_ie^n = Omega (cos lat, 0, -sin lat), Omega = 7.292115e-5
//! rad/s. With transport rate (geodetic frame only): omega_en^n = (vE / (R_N + h),
//! -vN / (R_M + h), -vE tan(lat) / (R_N + h)). WGS-84 radii R_M = a (1 - e^2) /
//! (1 - e^2 sin^2 lat)^1.5, R_N = a / (1 - e^2 sin^2 lat)^0.5. Normal gravity along
//! the down axis (Somigliana, with the second-order height term):
//!
//! ```text
//! gamma_0 = gamma_e (1 + k sin^2 lat) / sqrt(1 - e^2 sin^2 lat)
//! gamma   = gamma_0 (1 - 2 h / a (1 + f + m - 2 f sin^2 lat) + 3 h^2 / a^2)
//! ```
//!
//! gamma_e = 9.7803253359 m/s^2, k = 0.00193185265241, m = omega^2 a^2 b / GM =
//! 0.00344978600308, f = 1 / 298.257223563, a = 6378137 m. Normal gravity includes
//! the centrifugal acceleration of the Earth's rotation, so an IMU at rest reads
//! f^n = (0, 0, -gamma) and omega_ib^n = omega_ie^n, which the mechanisation with
//! Earth rate on keeps at rest. The plumb-line deflection of normal gravity above
//! the ellipsoid (a north component of order 1e-6 g per km of height) is left out.
//!
//! A flat-earth, non-rotating model (as the simulator's `vehicle` profile) is
//! [`InsConfig::flat`]: Earth rate and transport rate off, constant gravity, local
//! position.
//!
//! # Cost
//!
//! [`Ins::step`]: a fixed few hundred floating-point operations, three sine/cosine
//! pairs and four square roots (plus the trigonometry of gravity, Earth and transport
//! rate when they are on), no allocation; [`Ins::integrate`] O(N) time and the
//! O(N) trajectory it returns. The quaternion and vector arithmetic is nalgebra's
//! on fixed-size types (on the stack: a step allocates nothing); what is written
//! here is the navigation itself (the mechanisation, gravity, the Earth's radii).

pub use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, check_finite};

/// WGS-84 semi-major axis, m.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS-84 first eccentricity squared.
pub const WGS84_E2: f64 = 6.694_379_990_14e-3;
/// Earth rotation rate, rad/s (WGS-84).
pub const EARTH_RATE: f64 = 7.292_115e-5;
/// Normal gravity at the equator, m/s^2.
pub const GAMMA_E: f64 = 9.780_325_335_9;
/// Somigliana's constant k.
pub const SOMIGLIANA_K: f64 = 0.001_931_852_652_41;
/// m = omega^2 a^2 b / GM.
pub const WGS84_M: f64 = 0.003_449_786_003_08;

/// Unit of the gyro samples given to [`Ins::step`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RateUnit {
    #[default]
    RadPerS,
    DegPerS,
}

/// The gravity model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Gravity {
    /// WGS-84 normal gravity (Somigliana with the height term), along down.
    #[default]
    Wgs84,
    /// A constant value along down, m/s^2 (flat-earth simulations).
    Constant { m_per_s2: f64 },
}

/// What the position of a [`State`] holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PositionFrame {
    /// [latitude rad, longitude rad, height m] on WGS-84.
    #[default]
    Geodetic,
    /// [north m, east m, down m] from the origin of [`InsConfig`], on a flat tangent plane.
    Local,
}

/// Options of the mechanisation (module doc). Default: WGS-84 gravity, Earth rate and
/// transport rate on, geodetic position, gyro in rad/s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InsConfig {
    /// Rotate the navigation frame with the Earth and add the Coriolis term.
    pub earth_rate: bool,
    /// Rotate the navigation frame with the motion over the ellipsoid (geodetic only).
    pub transport_rate: bool,
    pub gravity: Gravity,
    pub position: PositionFrame,
    /// Latitude of the origin of a `local` position, rad (also where a `local`
    /// frame takes gravity and Earth rate).
    pub origin_latitude_rad: f64,
    /// Height of that origin, m.
    pub origin_height_m: f64,
    pub gyro_unit: RateUnit,
}

impl Default for InsConfig {
    fn default() -> Self {
        InsConfig {
            earth_rate: true,
            transport_rate: true,
            gravity: Gravity::Wgs84,
            position: PositionFrame::Geodetic,
            origin_latitude_rad: 0.0,
            origin_height_m: 0.0,
            gyro_unit: RateUnit::RadPerS,
        }
    }
}

impl InsConfig {
    /// Flat earth, not rotating, constant gravity `g` along down, local position
    /// (the model of the simulator's `vehicle` profile with g = 9.80665).
    pub fn flat(g: f64) -> Self {
        InsConfig {
            earth_rate: false,
            transport_rate: false,
            gravity: Gravity::Constant { m_per_s2: g },
            position: PositionFrame::Local,
            ..InsConfig::default()
        }
    }

    /// Checks the options.
    pub fn validate(&self) -> Result<(), Error> {
        if self.transport_rate && self.position == PositionFrame::Local {
            return Err(Error::Config {
                field: "ins.transport_rate",
                value: "true".into(),
                reason: "a local (flat tangent plane) position has no transport rate; use geodetic",
            });
        }
        match self.gravity {
            Gravity::Constant { m_per_s2 } if !m_per_s2.is_finite() => {
                return Err(Error::Config {
                    field: "ins.gravity.m_per_s2",
                    value: m_per_s2.to_string(),
                    reason: "must be finite",
                });
            }
            _ => {}
        }
        if !(self.origin_latitude_rad.abs() < std::f64::consts::FRAC_PI_2) {
            return Err(Error::Config {
                field: "ins.origin_latitude_rad",
                value: self.origin_latitude_rad.to_string(),
                reason: "must be strictly between -pi/2 and pi/2",
            });
        }
        if !self.origin_height_m.is_finite() {
            return Err(Error::Config {
                field: "ins.origin_height_m",
                value: self.origin_height_m.to_string(),
                reason: "must be finite",
            });
        }
        Ok(())
    }
}

/// Navigation state at one instant, plus the last IMU sample (the linear-in-time
/// model of a step needs the sample at both ends of the interval).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// q_nb, body to NED.
    pub attitude: UnitQuaternion<f64>,
    /// NED velocity, m/s.
    pub velocity: Vector3<f64>,
    /// [lat rad, lon rad, height m] (geodetic) or [north, east, down] m (local).
    pub position: Vector3<f64>,
    /// (gyro rad/s, specific force m/s^2) at this state's time; `None` before the
    /// first sample, when the first step holds its sample constant over the interval.
    pub last_sample: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl State {
    /// A state with no sample yet (velocity and position as vectors or `[f64; 3]`).
    pub fn new(
        attitude: UnitQuaternion<f64>,
        velocity: impl Into<Vector3<f64>>,
        position: impl Into<Vector3<f64>>,
    ) -> Self {
        State {
            attitude,
            velocity: velocity.into(),
            position: position.into(),
            last_sample: None,
        }
    }

    /// Records the IMU sample taken at this state's time (gyro in the unit of the
    /// config), so the next step integrates the interval with both ends known.
    pub fn prime(
        &mut self,
        ins: &Ins,
        gyro: impl Into<Vector3<f64>>,
        accel: impl Into<Vector3<f64>>,
    ) {
        self.last_sample = Some((ins.to_rad(gyro.into()), accel.into()));
    }
}

/// A whole integrated record: one row per input sample (row 0 = the initial state).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub attitude: Vec<UnitQuaternion<f64>>,
    pub velocity: [Vec<f64>; 3],
    pub position: [Vec<f64>; 3],
}

/// The strapdown mechanisation with its options.
#[derive(Debug, Clone, PartialEq)]
pub struct Ins {
    cfg: InsConfig,
    gyro_scale: f64,
}

impl Ins {
    /// A mechanisation; the options are checked.
    pub fn new(cfg: InsConfig) -> Result<Self, Error> {
        cfg.validate()?;
        let gyro_scale = match cfg.gyro_unit {
            RateUnit::RadPerS => 1.0,
            RateUnit::DegPerS => std::f64::consts::PI / 180.0,
        };
        Ok(Ins { cfg, gyro_scale })
    }

    pub fn config(&self) -> &InsConfig {
        &self.cfg
    }

    fn to_rad(&self, w: Vector3<f64>) -> Vector3<f64> {
        w * self.gyro_scale
    }

    /// Latitude and height where gravity and Earth rate are evaluated.
    fn lat_height(&self, p: &Vector3<f64>) -> (f64, f64) {
        match self.cfg.position {
            PositionFrame::Geodetic => (p[0], p[2]),
            PositionFrame::Local => (
                self.cfg.origin_latitude_rad,
                self.cfg.origin_height_m - p[2],
            ),
        }
    }

    /// Gravity along down at a state's position, m/s^2.
    pub fn gravity_at(&self, position: &Vector3<f64>) -> f64 {
        match self.cfg.gravity {
            Gravity::Constant { m_per_s2 } => m_per_s2,
            Gravity::Wgs84 => {
                let (lat, h) = self.lat_height(position);
                normal_gravity(lat, h)
            }
        }
    }

    /// Earth rate in NED at a state's position (zero when off), rad/s.
    pub fn earth_rate_at(&self, position: &Vector3<f64>) -> Vector3<f64> {
        if !self.cfg.earth_rate {
            return Vector3::zeros();
        }
        let (lat, _) = self.lat_height(position);
        Vector3::new(EARTH_RATE * lat.cos(), 0.0, -EARTH_RATE * lat.sin())
    }

    /// Transport rate in NED (zero when off), rad/s.
    fn transport_rate(&self, p: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        if !self.cfg.transport_rate {
            return Vector3::zeros();
        }
        let (rm, rn) = radii(p[0]);
        let (rm, rn) = (rm + p[2], rn + p[2]);
        Vector3::new(v[1] / rn, -v[0] / rm, -v[1] * p[0].tan() / rn)
    }

    /// Advances `state` by one interval of `dt` seconds to the sample (`gyro`, `accel`)
    /// taken at its end (module doc). No allocation, no checks: non-finite input
    /// propagates into the state.
    pub fn step(
        &self,
        state: &mut State,
        gyro: impl Into<Vector3<f64>>,
        accel: impl Into<Vector3<f64>>,
        dt: f64,
    ) {
        let w1 = self.to_rad(gyro.into());
        let f1 = accel.into();
        let (w0, f0) = state.last_sample.unwrap_or((w1, f1));
        let h = dt;

        // Body rotation over the interval and over its first half (coning included).
        let c01 = w0.cross(&w1);
        let phi = (w0 + w1) * (0.5 * h) + c01 * (h * h / 12.0);
        let phi_m = w0 * (0.5 * h) + (w1 - w0) * (0.125 * h) + c01 * (h * h / 96.0);
        let q_phi = UnitQuaternion::from_scaled_axis(phi);
        let q_half = UnitQuaternion::from_scaled_axis(phi_m);
        let f_m = (f0 + f1) * 0.5;
        let dv_b = (f0 + (q_half * f_m) * 4.0 + q_phi * f1) * (h / 6.0);

        // Navigation-frame rotation (previous state).
        let p0 = state.position;
        let v0 = state.velocity;
        let w_ie = self.earth_rate_at(&p0);
        let w_en = self.transport_rate(&p0, &v0);
        let zeta = (w_ie + w_en) * h;

        let dv_n0 = state.attitude * dv_b;
        let g = Vector3::new(0.0, 0.0, self.gravity_at(&p0));
        let cor = (w_ie * 2.0 + w_en).cross(&v0);
        let v1 = v0 + dv_n0 - zeta.cross(&dv_n0) * 0.5 + (g - cor) * h;

        let mut q = UnitQuaternion::from_scaled_axis(-zeta) * (state.attitude * q_phi);
        q.renormalize();
        state.attitude = q;

        let vm = (v0 + v1) * 0.5;
        match self.cfg.position {
            PositionFrame::Local => state.position += vm * h,
            PositionFrame::Geodetic => {
                let hgt_m = p0[2] - 0.5 * h * vm[2];
                let (rm, _) = radii(p0[0]);
                let lat1 = p0[0] + h * vm[0] / (rm + hgt_m);
                let lat_m = 0.5 * (p0[0] + lat1);
                let (_, rn) = radii(lat_m);
                state.position = Vector3::new(
                    lat1,
                    p0[1] + h * vm[1] / ((rn + hgt_m) * lat_m.cos()),
                    p0[2] - h * vm[2],
                );
            }
        }
        state.velocity = v1;
        state.last_sample = Some((w1, f1));
    }

    /// Integrates whole records: `gyro[axis][k]`, `accel[axis][k]` sampled every `dt`
    /// seconds; sample 0 belongs to `initial` (it primes the state), samples 1..N
    /// are stepped. Row k of the result is the state at sample k. Errors on axes of
    /// different lengths, an empty record, a non-finite sample or a bad `dt`.
    pub fn integrate(
        &self,
        initial: &State,
        gyro: [&[f64]; 3],
        accel: [&[f64]; 3],
        dt: f64,
    ) -> Result<Trajectory, Error> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::SampleRate(1.0 / dt));
        }
        let n = gyro[0].len();
        if n == 0 {
            return Err(Error::EmptyInput);
        }
        for (a, s) in gyro.iter().chain(accel.iter()).enumerate() {
            if s.len() != n {
                return Err(Error::AxisLength {
                    first: n,
                    axis: a,
                    len: s.len(),
                });
            }
            check_finite(s, Some(a))?;
        }
        let sample = |k: usize| {
            (
                Vector3::new(gyro[0][k], gyro[1][k], gyro[2][k]),
                Vector3::new(accel[0][k], accel[1][k], accel[2][k]),
            )
        };
        let mut st = *initial;
        let (w, f) = sample(0);
        st.prime(self, w, f);
        let mut out = Trajectory {
            attitude: Vec::with_capacity(n),
            velocity: std::array::from_fn(|_| Vec::with_capacity(n)),
            position: std::array::from_fn(|_| Vec::with_capacity(n)),
        };
        let mut push = |s: &State| {
            out.attitude.push(s.attitude);
            for i in 0..3 {
                out.velocity[i].push(s.velocity[i]);
                out.position[i].push(s.position[i]);
            }
        };
        push(&st);
        for k in 1..n {
            let (w, f) = sample(k);
            self.step(&mut st, w, f, dt);
            push(&st);
        }
        Ok(out)
    }
}

/// One attitude step from gyros alone (no navigation-frame rotation): q q(phi) with
/// the coning-corrected rotation vector phi of the module doc for the rates `w0`
/// at the start and `w1` at the end of an interval of `dt` s (rad/s).
pub fn attitude_step(
    q: UnitQuaternion<f64>,
    w0: impl Into<Vector3<f64>>,
    w1: impl Into<Vector3<f64>>,
    dt: f64,
) -> UnitQuaternion<f64> {
    let (w0, w1) = (w0.into(), w1.into());
    let phi = (w0 + w1) * (0.5 * dt) + w0.cross(&w1) * (dt * dt / 12.0);
    let mut q = q * UnitQuaternion::from_scaled_axis(phi);
    q.renormalize();
    q
}

/// Attitude from gyros alone ([`attitude_step`] per interval); `gyro[axis][k]` in
/// rad/s, sampled every `dt`. Returns the final attitude. O(N), no allocation.
pub fn integrate_attitude(
    initial: UnitQuaternion<f64>,
    gyro: [&[f64]; 3],
    dt: f64,
) -> UnitQuaternion<f64> {
    let n = gyro.iter().map(|g| g.len()).min().unwrap_or(0);
    let w = |k: usize| Vector3::new(gyro[0][k], gyro[1][k], gyro[2][k]);
    (1..n).fold(initial, |q, k| attitude_step(q, w(k - 1), w(k), dt))
}

/// WGS-84 normal gravity at geodetic latitude `lat` (rad) and height `h` (m), m/s^2.
pub fn normal_gravity(lat: f64, h: f64) -> f64 {
    let s2 = lat.sin().powi(2);
    let g0 = GAMMA_E * (1.0 + SOMIGLIANA_K * s2) / (1.0 - WGS84_E2 * s2).sqrt();
    g0 * (1.0 - 2.0 * h / WGS84_A * (1.0 + WGS84_F + WGS84_M - 2.0 * WGS84_F * s2)
        + 3.0 * h * h / (WGS84_A * WGS84_A))
}

/// Meridian and prime-vertical radii of curvature (R_M, R_N) at latitude `lat`, m.
pub fn radii(lat: f64) -> (f64, f64) {
    let d = 1.0 - WGS84_E2 * lat.sin().powi(2);
    (
        WGS84_A * (1.0 - WGS84_E2) / (d * d.sqrt()),
        WGS84_A / d.sqrt(),
    )
}

/// North, east, down metres of geodetic `p` from geodetic `origin` ([lat rad, lon rad,
/// h m]), by the radii of curvature at the origin (accurate to a few parts in 1e6
/// of the distance over tens of kilometres).
pub fn ned_offset(origin: impl Into<Vector3<f64>>, p: impl Into<Vector3<f64>>) -> Vector3<f64> {
    let (origin, p) = (origin.into(), p.into());
    let (rm, rn) = radii(origin[0]);
    Vector3::new(
        (p[0] - origin[0]) * (rm + origin[2]),
        (p[1] - origin[1]) * (rn + origin[2]) * origin[0].cos(),
        origin[2] - p[2],
    )
}

#[cfg(test)]
mod tests;
