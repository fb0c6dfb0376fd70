//! A drive cycle as a 1 Hz NMEA 0183 stream, the way a receiver would print it.
//!
//! One epoch per cycle sample: `$GPRMC` (UTC time and date, position, speed in knots with two
//! decimals, course) then `$GPGGA` (position, quality 1, 8 satellites, HDOP 0.9, MSL altitude
//! with one decimal, geoid separation). The position advances along a great circle from an
//! origin by the cycle's travelled distance (trapezoidal, as `DriveCycle::distance_m`).
//! [`fixes`] gives the same epochs as decoded [`GpsFix`]es, built from the *printed* fields,
//! so a test of the kinematics sees exactly the rounding a decoder would pass on.

use evshadow::sim::cycle::DriveCycle;
use evshadow::sim::sample::{AltitudeDatum, FixQuality, GpsFix};
use evshadow::sim::time::{Timestamp, civil_from_days, timestamp_from_utc};
use evshadow::sim::units::MPS_PER_KNOT;

/// Mean Earth radius, m (the same sphere as the kinematics' haversine).
const EARTH_RADIUS_M: f64 = 6_371_008.8;

/// Altitude (m, MSL) as a function of travelled distance (m).
pub type AltitudeProfile = Box<dyn Fn(f64) -> f64>;

pub struct StreamOptions {
    /// UTC time of the cycle's first sample.
    pub start: Timestamp,
    pub origin_lat_deg: f64,
    pub origin_lon_deg: f64,
    /// Direction of travel, degrees from true north.
    pub heading_deg: f64,
    /// `None`: integrate the cycle's own grade column from `base_altitude_m`.
    pub altitude: Option<AltitudeProfile>,
    pub base_altitude_m: f64,
    /// GGA geoid separation, m (printed only).
    pub geoid_separation_m: f64,
}

impl StreamOptions {
    /// Where a stream with these options is after `distance_m` along its heading: the start
    /// of a drive that continues it.
    #[must_use]
    pub fn point_after(&self, distance_m: f64) -> (f64, f64) {
        destination(
            self.origin_lat_deg,
            self.origin_lon_deg,
            self.heading_deg,
            distance_m,
        )
    }
}

impl Default for StreamOptions {
    fn default() -> Self {
        StreamOptions {
            // 2024-05-01T10:00:00Z
            start: timestamp_from_utc(2024, 5, 1, 36_000.0),
            // Garching, where the paper's test drive was (48.2489 N, 11.6532 E)
            origin_lat_deg: 48.2489,
            origin_lon_deg: 11.6532,
            heading_deg: 60.0,
            altitude: None,
            base_altitude_m: 480.0,
            geoid_separation_m: 47.0,
        }
    }
}

/// One epoch as printed: every value at the precision of its NMEA field.
#[derive(Clone, Debug, PartialEq)]
pub struct Epoch {
    pub time: Timestamp,
    /// True travelled distance at this epoch (before rounding), m.
    pub distance_m: f64,
    /// Printed fields.
    pub hhmmss: String,
    pub ddmmyy: String,
    pub lat: String,
    pub ns: char,
    pub lon: String,
    pub ew: char,
    pub speed_knots: String,
    pub course_deg: String,
    pub altitude_m: String,
}

/// NMEA checksum: XOR of the bytes between `$` and `*`.
#[must_use]
pub fn checksum(body: &str) -> u8 {
    body.bytes().fold(0, |acc, b| acc ^ b)
}

/// `$body*CS\r\n`.
#[must_use]
pub fn sentence(body: &str) -> String {
    format!("${body}*{:02X}\r\n", checksum(body))
}

/// Destination on the sphere from (lat, lon) by `distance_m` along `bearing_deg`.
#[must_use]
pub fn destination(lat_deg: f64, lon_deg: f64, bearing_deg: f64, distance_m: f64) -> (f64, f64) {
    let d = distance_m / EARTH_RADIUS_M;
    let (p1, l1, b) = (
        lat_deg.to_radians(),
        lon_deg.to_radians(),
        bearing_deg.to_radians(),
    );
    let p2 = (p1.sin() * d.cos() + p1.cos() * d.sin() * b.cos()).asin();
    let l2 = l1 + (b.sin() * d.sin() * p1.cos()).atan2(d.cos() - p1.sin() * p2.sin());
    (p2.to_degrees(), l2.to_degrees())
}

#[expect(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    reason = "float to integer for display or an index, in range by construction; the value is non-negative by construction"
)]
fn ddmm(value_deg: f64, deg_width: usize) -> String {
    let a = value_deg.abs();
    let mut deg = a.trunc();
    let mut min = (a - deg) * 60.0;
    // Round the minutes first so 59.999995 does not print as 60.00000.
    min = (min * 1e5).round() / 1e5;
    if min >= 60.0 {
        deg += 1.0;
        min -= 60.0;
    }
    format!("{:0deg_width$}{:08.5}", deg as u32, min)
}

fn parse_ddmm(s: &str, deg_width: usize, negative: bool) -> f64 {
    let deg: f64 = s[..deg_width].parse().expect("degrees");
    let min: f64 = s[deg_width..].parse().expect("minutes");
    let v = deg + min / 60.0;
    if negative { -v } else { v }
}

/// Cumulative trapezoidal distance at each cycle sample.
#[must_use]
pub fn cumulative_distance_m(cycle: &DriveCycle) -> Vec<f64> {
    let mut d = vec![0.0];
    for i in 1..cycle.time_s.len() {
        let dt = cycle.time_s[i] - cycle.time_s[i - 1];
        let last = d[i - 1];
        d.push(last + 0.5 * (cycle.speed_mps[i - 1] + cycle.speed_mps[i]) * dt);
    }
    d
}

/// One epoch of the drive, exact (before any format's rounding).
#[derive(Clone, Debug, PartialEq)]
pub struct TruthFix {
    pub time: Timestamp,
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Above mean sea level, m.
    pub altitude_msl_m: f64,
    pub speed_mps: f64,
    pub course_deg: f64,
    /// Travelled distance at this epoch, m.
    pub distance_m: f64,
}

/// The epochs of the drive, exact: what [`epochs`] prints and the other formats carry.
#[must_use]
pub fn truth(cycle: &DriveCycle, opts: &StreamOptions) -> Vec<TruthFix> {
    let dist = cumulative_distance_m(cycle);
    let mut h_from_grade = opts.base_altitude_m;
    (0..cycle.time_s.len())
        .map(|i| {
            if i > 0 {
                let g = 0.5 * (cycle.grade[i - 1] + cycle.grade[i]);
                h_from_grade += g * (dist[i] - dist[i - 1]);
            }
            let altitude_msl_m = match &opts.altitude {
                Some(profile) => profile(dist[i]),
                None => h_from_grade,
            };
            let (lat_deg, lon_deg) = destination(
                opts.origin_lat_deg,
                opts.origin_lon_deg,
                opts.heading_deg,
                dist[i],
            );
            TruthFix {
                time: opts.start.plus_secs(cycle.time_s[i] - cycle.time_s[0]),
                lat_deg,
                lon_deg,
                altitude_msl_m,
                speed_mps: cycle.speed_mps[i],
                course_deg: opts.heading_deg.rem_euclid(360.0),
                distance_m: dist[i],
            }
        })
        .collect()
}

/// The epochs of the stream, one per cycle sample, printed at each field's precision.
#[must_use]
pub fn epochs(cycle: &DriveCycle, opts: &StreamOptions) -> Vec<Epoch> {
    truth(cycle, opts)
        .iter()
        .map(|t| {
            let us = t.time.micros();
            let days = us.div_euclid(86_400_000_000);
            let tod_cs = us.rem_euclid(86_400_000_000) / 10_000; // centiseconds
            let (y, m, d) = civil_from_days(days);
            Epoch {
                time: t.time,
                distance_m: t.distance_m,
                hhmmss: format!(
                    "{:02}{:02}{:02}.{:02}",
                    tod_cs / 360_000,
                    (tod_cs / 6000) % 60,
                    (tod_cs / 100) % 60,
                    tod_cs % 100
                ),
                ddmmyy: format!("{d:02}{m:02}{:02}", y.rem_euclid(100)),
                lat: ddmm(t.lat_deg, 2),
                ns: if t.lat_deg < 0.0 { 'S' } else { 'N' },
                lon: ddmm(t.lon_deg, 3),
                ew: if t.lon_deg < 0.0 { 'W' } else { 'E' },
                speed_knots: format!("{:.2}", t.speed_mps / MPS_PER_KNOT),
                course_deg: format!("{:.1}", t.course_deg),
                altitude_m: format!("{:.1}", t.altitude_msl_m),
            }
        })
        .collect()
}

impl Epoch {
    #[must_use]
    pub fn rmc(&self) -> String {
        sentence(&format!(
            "GPRMC,{},A,{},{},{},{},{},{},{},,,A",
            self.hhmmss,
            self.lat,
            self.ns,
            self.lon,
            self.ew,
            self.speed_knots,
            self.course_deg,
            self.ddmmyy
        ))
    }

    #[must_use]
    pub fn gga(&self, geoid_separation_m: f64) -> String {
        sentence(&format!(
            "GPGGA,{},{},{},{},{},1,08,0.9,{},M,{geoid_separation_m:.1},M,,",
            self.hhmmss, self.lat, self.ns, self.lon, self.ew, self.altitude_m
        ))
    }

    /// The fix a decoder reads from this epoch's RMC + GGA. GGA quality 1 with an altitude
    /// is a 3-D autonomous fix.
    #[must_use]
    pub fn fix(&self) -> GpsFix {
        GpsFix {
            time: self.time,
            lat_deg: Some(parse_ddmm(&self.lat, 2, self.ns == 'S')),
            lon_deg: Some(parse_ddmm(&self.lon, 3, self.ew == 'W')),
            altitude_m: Some(self.altitude_m.parse().expect("altitude")),
            altitude_datum: Some(AltitudeDatum::MeanSeaLevel),
            speed_mps: Some(self.speed_knots.parse::<f64>().expect("knots") * MPS_PER_KNOT),
            course_deg: Some(self.course_deg.parse().expect("course")),
            quality: Some(FixQuality::Fix3d),
            satellites_used: Some(8),
            hdop: Some(0.9),
            horizontal_accuracy_m: None,
            vertical_accuracy_m: None,
            vdop: None,
            terrain_elevation_m: None,
        }
    }
}

/// The whole stream as text (`\r\n` line ends, RMC then GGA per epoch).
#[must_use]
pub fn nmea_text(cycle: &DriveCycle, opts: &StreamOptions) -> String {
    epochs(cycle, opts)
        .iter()
        .map(|e| e.rmc() + &e.gga(opts.geoid_separation_m))
        .collect()
}

/// The stream's fixes, decoded (speed at 0.01 kn, altitude at 0.1 m, position at 1e-5 min).
#[must_use]
pub fn fixes(cycle: &DriveCycle, opts: &StreamOptions) -> Vec<GpsFix> {
    epochs(cycle, opts).iter().map(Epoch::fix).collect()
}

/// Up and down: from `base_m` climb `rise_m` over `run_m`, descend over the next `run_m`,
/// and repeat (a triangle wave of grade ±rise/run).
#[must_use]
pub fn hill_profile(base_m: f64, rise_m: f64, run_m: f64) -> AltitudeProfile {
    Box::new(move |x: f64| {
        let phase = x.rem_euclid(2.0 * run_m);
        if phase <= run_m {
            base_m + rise_m * phase / run_m
        } else {
            base_m + rise_m * (2.0 * run_m - phase) / run_m
        }
    })
}

/// A constant grade (fraction) from `base_m`.
#[must_use]
pub fn constant_grade(base_m: f64, grade: f64) -> AltitudeProfile {
    Box::new(move |x: f64| base_m + grade * x)
}

/// The hills of the stream tests (`tests/it/stream_cycles.rs`): +6 % for 500 m, −6 % for
/// 500 m, repeated (30 m of climb per kilometre).
pub const HILL_GRADE_PCT: f64 = 6.0;
pub const HILL_RUN_M: f64 = 500.0;

/// Whether `x` (m along the road) lies on an ascent of the hills.
fn on_hill_ascent(x: f64) -> bool {
    x.rem_euclid(2.0 * HILL_RUN_M) < HILL_RUN_M
}

/// The hills' road altitude at `x` m, from `base_m`.
#[allow(dead_code, reason = "only examples/altitude_figures.rs uses it")]
pub fn hills_m(base_m: f64) -> impl Fn(f64) -> f64 {
    let g = HILL_GRADE_PCT / 100.0;
    move |x: f64| {
        let r = x.rem_euclid(2.0 * HILL_RUN_M);
        base_m
            + if r < HILL_RUN_M {
                g * r
            } else {
                g * (2.0 * HILL_RUN_M - r)
            }
    }
}

/// The hills' grade (fraction) at `x` m.
#[must_use]
#[allow(dead_code, reason = "only examples/altitude_figures.rs uses it")]
pub fn hills_grade(x: f64) -> f64 {
    let g = HILL_GRADE_PCT / 100.0;
    if on_hill_ascent(x) { g } else { -g }
}

/// The cycle with the hills as its grade column (by travelled distance), written as the CSV a
/// user would give (`time_s,speed_kmh,grade_pct`) and parsed by the same parser.
#[must_use]
pub fn with_hills(c: &DriveCycle) -> DriveCycle {
    use std::fmt::Write as _;
    let dist = cumulative_distance_m(c);
    let mut csv = String::from("time_s,speed_kmh,grade_pct\n");
    for (i, d) in dist.iter().enumerate() {
        let g = if on_hill_ascent(*d) {
            HILL_GRADE_PCT
        } else {
            -HILL_GRADE_PCT
        };
        let _ = writeln!(csv, "{},{:.6},{g}", c.time_s[i], c.speed_mps[i] * 3.6);
    }
    evshadow::app::cycles::parse_cycle_csv(&format!("{}+hills", c.name), &csv)
        .expect("hilly cycle parses")
}

/// The cycles shipped in `recordings/cycles/`, parsed.
#[must_use]
pub fn shipped_cycle(name: &str) -> DriveCycle {
    let text = match name {
        "nedc" => include_str!("../../../recordings/cycles/nedc.csv"),
        "wltc_class3b" => include_str!("../../../recordings/cycles/wltc_class3b.csv"),
        "udds" => include_str!("../../../recordings/cycles/udds.csv"),
        "hwfet" => include_str!("../../../recordings/cycles/hwfet.csv"),
        "us06" => include_str!("../../../recordings/cycles/us06.csv"),
        "ece15" => include_str!("../../../recordings/cycles/ece15.csv"),
        "eudc" => include_str!("../../../recordings/cycles/eudc.csv"),
        other => panic!("no shipped cycle {other}"),
    };
    evshadow::app::cycles::parse_cycle_csv(name, text).expect("shipped cycle parses")
}
