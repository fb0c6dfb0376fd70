//! Synthetic receiver altitude for the altitude-estimator acceptance (issue 11): a drive cycle
//! at 1 Hz as GNSS fixes (Doppler speed, no positions) whose altitude is the true road plus a
//! receiver error of a chosen kind. Shared by `tests/it/altitude.rs` and
//! `examples/altitude_figures.rs`. Deterministic (fixed seeds).

use evshadow::sim::cycle::DriveCycle;
use evshadow::sim::engine::{Engine, Input, RunSummary};
use evshadow::sim::sample::{AltitudeDatum, FixQuality, GpsFix, Sample};
use evshadow::sim::time::Timestamp;

use super::fleet::{engine_config, setups_without_aux};
use super::nmea_stream::cumulative_distance_m;
use super::streams::Jitter;
use evshadow::app::cycles::CYCLE_PAYLOAD_KG;
use evshadow::app::vehicles::LoadedVehicle;
use evshadow::sim::kinematics::KinematicsConfig;

/// A receiver's altitude error.
#[derive(Clone, Copy, Debug)]
pub enum Receiver {
    /// Exact altitude (printed at 0.1 m as GGA does).
    Exact,
    /// Independent Gaussian noise of σ (m) on every fix.
    White { sigma_m: f64 },
    /// σ (m) plus a slow drift: two sinusoids of `drift_m` total amplitude (periods 7 and
    /// 17 min, as a receiver's altitude wanders with the satellite geometry).
    Drift { sigma_m: f64, drift_m: f64 },
    /// σ 3 m + drift 10 m, plus a spike of `spike_m` on one fix in 60.
    Spikes { spike_m: f64 },
    /// σ 3 m + drift 10 m, smoothed over 5 s and quantised to 1 m (as the i3 logger stores
    /// its elevation).
    Quantised,
    /// Issue 11's cold start: altitude from −700 m with 4 satellites and HDOP 24, converging
    /// to the road within ≈ 100 s (HDOP falling, satellites rising), then wandering ±50 m.
    ColdStart,
}

impl Receiver {
    #[must_use]
    pub fn label(self) -> String {
        match self {
            Receiver::Exact => "noiseless".to_owned(),
            Receiver::White { sigma_m } => format!("σ {sigma_m} m"),
            Receiver::Drift { sigma_m, drift_m } => format!("σ {sigma_m} m + drift {drift_m} m"),
            Receiver::Spikes { spike_m } => format!("σ 3 m + drift + {spike_m} m spikes"),
            Receiver::Quantised => "σ 3 m + drift, 1 m steps".to_owned(),
            Receiver::ColdStart => "cold start −700 m, ±50 m wander".to_owned(),
        }
    }
}

/// A standard normal from two uniforms (Box–Muller).
fn gauss(rng: &mut Jitter) -> f64 {
    let u1 = rng.unit().max(1e-12);
    let u2 = rng.unit();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn drift(t: f64, amplitude_m: f64) -> f64 {
    use std::f64::consts::TAU;
    // 60 % / 40 % of the amplitude, phases chosen so the drift starts at 0.
    amplitude_m * (0.6 * (TAU * t / 420.0).sin() + 0.4 * (TAU * t / 1020.0).sin())
}

/// The fixes of `cycle` at 1 Hz over the road `road_m(x)` (x = travelled distance, m), with
/// the receiver's error; `altitude_every` keeps the altitude on one fix in n (0: never).
#[must_use]
pub fn fixes(
    cycle: &DriveCycle,
    road_m: &dyn Fn(f64) -> f64,
    receiver: Receiver,
    altitude_every: usize,
    seed: u64,
) -> Vec<GpsFix> {
    let x = cumulative_distance_m(cycle);
    let mut rng = Jitter::new(seed);
    let mut smooth = 0.0;
    let t0 = 1_600_000_000.0;
    (0..cycle.time_s.len())
        .map(|i| {
            let t = cycle.time_s[i];
            let (err, sats, hdop) = match receiver {
                Receiver::Exact => (0.0, 8, 0.9),
                Receiver::White { sigma_m } => (sigma_m * gauss(&mut rng), 8, 0.9),
                Receiver::Drift { sigma_m, drift_m } => {
                    (sigma_m * gauss(&mut rng) + drift(t, drift_m), 8, 0.9)
                }
                Receiver::Spikes { spike_m } => {
                    let spike = if i % 60 == 59 { spike_m } else { 0.0 };
                    (3.0 * gauss(&mut rng) + drift(t, 10.0) + spike, 8, 0.9)
                }
                Receiver::Quantised => {
                    let e = 3.0 * gauss(&mut rng) + drift(t, 10.0);
                    smooth += (e - smooth) / 5.0;
                    (smooth, 8, 0.9)
                }
                Receiver::ColdStart => cold_start(t, &mut rng),
            };
            let mut h = road_m(x[i]) + err;
            h = if matches!(receiver, Receiver::Quantised) {
                h.round()
            } else {
                (h * 10.0).round() / 10.0
            };
            let with_alt = altitude_every > 0 && i % altitude_every == 0;
            GpsFix {
                time: Timestamp::from_secs_f64(t0 + t),
                speed_mps: Some(
                    ((cycle.speed_mps[i] / 0.514_444 * 100.0).round() / 100.0) * 0.514_444,
                ),
                altitude_m: with_alt.then_some(h),
                altitude_datum: with_alt.then_some(AltitudeDatum::MeanSeaLevel),
                quality: Some(FixQuality::Fix3d),
                satellites_used: Some(sats),
                hdop: Some(hdop),
                ..GpsFix::default()
            }
        })
        .collect()
}

/// Error, satellites and HDOP of the cold start at `t` s.
#[expect(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    reason = "float to integer for display or an index, in range by construction; the value is non-negative by construction"
)]
fn cold_start(t: f64, rng: &mut Jitter) -> (f64, u32, f64) {
    // Road at 500 m: the first fix says −700 m (error −1200 m), decaying with τ = 20 s (within
    // 1 m after ≈ 140 s); 4 satellites / HDOP 24 for 20 s, then 5–9 satellites as HDOP falls
    // to 1.2 by 100 s. After that the ±50 m wander (and σ 3 m).
    let converging = -1200.0 * (-t / 20.0).exp();
    let (sats, hdop) = if t < 20.0 {
        (4, 24.0)
    } else if t < 100.0 {
        let f = (t - 20.0) / 80.0;
        (5 + (4.0 * f) as u32, 24.0 - (24.0 - 1.2) * f.sqrt())
    } else {
        (9, 1.2)
    };
    let wander = drift((t - 100.0).max(0.0), 50.0);
    (converging + wander + 3.0 * gauss(rng), sats, hdop)
}

/// Runs the fixes through the engine (every vehicle, no auxiliaries, regulation payload).
#[must_use]
pub fn run(
    fixes: &[GpsFix],
    vehicles: &[LoadedVehicle],
    kin: &KinematicsConfig,
) -> (RunSummary, Engine) {
    let mut e = Engine::new(
        &engine_config(kin.clone()),
        setups_without_aux(vehicles, CYCLE_PAYLOAD_KG),
    );
    for f in fixes {
        e.handle(Input::Sample(Sample::Fix(f.clone())));
    }
    (e.summary(), e)
}

/// The cycle with the road's grade as its grade column (for `run_cycle`, the exact physics),
/// written as the CSV a user would give and parsed by the same parser.
#[must_use]
pub fn with_road(cycle: &DriveCycle, grade_at: &dyn Fn(f64) -> f64) -> DriveCycle {
    use std::fmt::Write as _;
    let x = cumulative_distance_m(cycle);
    let mut csv = String::from("time_s,speed_kmh,grade_pct\n");
    for (i, xi) in x.iter().enumerate() {
        // The grade over the step that ends at this sample (the cycle's convention: the grade
        // column applies to the step into the sample).
        let g = grade_at(if i == 0 { *xi } else { 0.5 * (x[i - 1] + xi) });
        let _ = writeln!(
            csv,
            "{},{:.6},{:.6}",
            cycle.time_s[i],
            cycle.speed_mps[i] * 3.6,
            g * 100.0
        );
    }
    evshadow::app::cycles::parse_cycle_csv(&format!("{}+road", cycle.name), &csv)
        .expect("cycle with road parses")
}
