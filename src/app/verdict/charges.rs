//! Charging sessions in time slices: the price of home charging depends on the time of day,
//! so each session is replayed with the vehicle's own charging limits (the same function the
//! state machine charged with, from the session's start SOC) in slices of [`SLICE_S`], and the
//! wall energy of every slice is priced at the slice's middle. The slices are scaled to the
//! session's recorded wall energy, so totals match the simulation exactly.

use crate::sim::run::ChargeStop;
use crate::sim::time::Timestamp;
use crate::sim::vehicle::battery::Battery;
use crate::sim::vehicle::charging::{ChargingLimits, Supply};

/// Slice length (s): tariffs change on the quarter hour at the finest.
pub const SLICE_S: f64 = 900.0;

/// One slice of a session.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Slice {
    pub start: Timestamp,
    pub duration_s: f64,
    pub wall_wh: f64,
    /// SOC at the end of the slice.
    pub soc: f64,
}

impl Slice {
    #[must_use]
    pub fn middle(&self) -> Timestamp {
        self.start.plus_secs(self.duration_s / 2.0)
    }
}

/// The slices of `stop` for a vehicle with these limits and this usable energy (Wh).
#[must_use]
pub fn slices(stop: &ChargeStop, limits: &ChargingLimits, usable_wh: f64) -> Vec<Slice> {
    let supply = Supply {
        power_w: stop.supply_kw * 1000.0,
        kind: stop.kind,
    };
    let mut battery = Battery::new(usable_wh, stop.soc_from);
    let mut out = Vec::new();
    let mut t = 0.0;
    while t < stop.duration_s {
        let dt = SLICE_S.min(stop.duration_s - t);
        let r = limits.charge(&mut battery, supply, stop.soc_to, dt);
        out.push(Slice {
            start: stop.start.plus_secs(t),
            duration_s: dt,
            wall_wh: r.wall_wh,
            soc: battery.soc(),
        });
        t += dt;
        if r.done {
            break;
        }
    }
    let sum: f64 = out.iter().map(|s| s.wall_wh).sum();
    if sum > 0.0 {
        let k = stop.wall_wh / sum;
        for s in &mut out {
            s.wall_wh *= k;
        }
    } else if let Some(first) = out.first_mut() {
        // Nothing to replay (a stop of a few Wh): all of it in the first slice.
        first.wall_wh = stop.wall_wh;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::charger::ChargerKind;
    use crate::sim::state::Reason;
    use crate::sim::vehicle::charging::ChargingCurve;
    use crate::sim::vehicle::params::ChargingParams;

    #[test]
    fn an_ac_night_is_flat_and_sums_to_the_session() {
        // 7.4 kW wall, 90 % efficient: 6.66 kW into the battery; 40 kWh battery from 20 % to
        // 80 % = 24 kWh → 24 / 6.66 = 3.604 h (hand). Flat curve: every full slice takes
        // 7.4 kW × 0.25 h = 1850 Wh from the wall.
        let limits = ChargingLimits {
            ac_max_w: 11_000.0,
            dc_max_w: 0.0,
            efficiency: 0.9,
            battery_max_w: 100_000.0,
            // Default taper: flat at the 100 kW peak up to 80 %.
            curve: ChargingCurve::from_params(&ChargingParams {
                ac_max_kw: 11.0,
                dc_max_kw: 100.0,
                ..ChargingParams::default()
            }),
            acceptance: 1.0,
        };
        let stop = ChargeStop {
            lat_deg: None,
            lon_deg: None,
            start: Timestamp::ZERO,
            duration_s: 24.0 / 6.66 * 3600.0,
            energy_wh: 24_000.0,
            wall_wh: 24_000.0 / 0.9,
            supply_kw: 7.4,
            kind: ChargerKind::Ac,
            reason: Reason::Charger,
            soc_from: 0.2,
            soc_to: 0.8,
            en_route: false,
        };
        let s = slices(&stop, &limits, 40_000.0);
        assert_eq!(s.len(), 15); // 3.604 h / 0.25 h = 14.4 → 15 slices
        assert!((s[0].wall_wh - 1850.0).abs() < 0.01, "{:?}", s[0]);
        let sum: f64 = s.iter().map(|x| x.wall_wh).sum();
        assert!((sum - stop.wall_wh).abs() < 1e-6);
        assert!((s.last().unwrap().soc - 0.8).abs() < 1e-6);
    }
}
