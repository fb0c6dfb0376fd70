//! Display formatting: the one place where SI values become text with units (STYLE §3).
//! A missing value prints [`NA`], never `0`.

use crate::sim::sample::FixQuality;
use crate::sim::snapshot::{Event, VehicleSnapshot};
use crate::sim::state::VehicleState;
use crate::sim::time::format_iso8601;
use crate::sim::units::mps_to_kmh;

/// What a missing value prints (as cgps does).
pub const NA: &str = "n/a";

/// `Some(v)` formatted, or [`NA`].
fn or_na<T>(value: Option<T>, f: impl FnOnce(T) -> String) -> String {
    value.map_or_else(|| NA.to_owned(), f)
}

/// Signed with one decimal; a value that rounds to zero prints without a sign (no `-0.0`).
fn signed1(x: f64) -> String {
    let r = (x * 10.0).round() / 10.0;
    if r == 0.0 {
        "0.0".to_owned()
    } else {
        format!("{r:+.1}")
    }
}

/// Battery power in kW with sign: `+23.4 kW` traction, `-8.2 kW` regeneration.
#[must_use]
pub fn power_kw(power_w: f64) -> String {
    format!("{} kW", signed1(power_w / 1000.0))
}

/// Unsigned power in kW, e.g. a charging rate: `7.4 kW`.
#[must_use]
pub fn power_kw_unsigned(power_w: f64) -> String {
    format!("{:.1} kW", power_w / 1000.0)
}

#[must_use]
pub fn speed_kmh(speed_mps: Option<f64>) -> String {
    or_na(speed_mps, |v| format!("{:.1} km/h", mps_to_kmh(v)))
}

#[must_use]
pub fn grade_pct(grade_pct: Option<f64>) -> String {
    or_na(grade_pct, |g| format!("{} %", signed1(g)))
}

#[must_use]
pub fn altitude_m(altitude_m: Option<f64>) -> String {
    or_na(altitude_m, |a| format!("{a:.0} m"))
}

#[must_use]
pub fn hdop(hdop: Option<f64>) -> String {
    or_na(hdop, |h| format!("{h:.1}"))
}

/// Satellites used/visible: `9/14`, `9/n/a`, or `n/a`. A visible count below the used one
/// is a partial sky view and prints `n/a`.
#[must_use]
pub fn satellites(used: Option<u32>, visible: Option<u32>) -> String {
    let visible = visible.filter(|v| used.is_none_or(|u| *v >= u));
    match (used, visible) {
        (None, None) => NA.to_owned(),
        (u, v) => format!(
            "{}/{}",
            or_na(u, |n| n.to_string()),
            or_na(v, |n| n.to_string())
        ),
    }
}

#[must_use]
pub fn fix_quality(quality: Option<FixQuality>) -> &'static str {
    match quality {
        None => NA,
        Some(FixQuality::NoFix) => "no fix",
        Some(FixQuality::Fix2d) => "2D fix",
        Some(FixQuality::Fix3d) => "3D fix",
        Some(FixQuality::Differential) => "DGPS",
        Some(FixQuality::RtkFixed) => "RTK",
        Some(FixQuality::RtkFloat) => "RTK float",
        Some(FixQuality::DeadReckoning) => "dead reckoning",
    }
}

/// A vehicle name in `width` columns: whole if it fits, else without its parenthesis
/// (`Chevrolet Bolt EV (2020, 66 kWh)` → `Chevrolet Bolt EV`), else cut with `…`.
#[must_use]
pub fn fit_name(name: &str, width: usize) -> String {
    let len = |s: &str| s.chars().count();
    if len(name) <= width {
        return name.to_owned();
    }
    let short = name.split(" (").next().unwrap_or(name).trim_end();
    if len(short) <= width {
        return short.to_owned();
    }
    if width == 0 {
        return String::new();
    }
    let mut cut: String = short.chars().take(width - 1).collect();
    cut.push('…');
    cut
}

/// Elapsed time as `H:MM:SS`.
#[must_use]
pub fn clock(seconds: f64) -> String {
    let s = seconds.max(0.0).floor() as u64;
    format!("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
}

/// A duration in words: `45 s`, `12 min`, `1 h 05 min`.
#[must_use]
pub fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0).floor() as u64;
    if s < 60 {
        format!("{s} s")
    } else if s < 3600 {
        format!("{} min", s / 60)
    } else {
        format!("{} h {:02} min", s / 3600, (s / 60) % 60)
    }
}

/// Age of a value: `0.4 s`, `12 s`, `3 min`.
#[must_use]
pub fn age(seconds: Option<f64>) -> String {
    or_na(seconds, |s| {
        if s < 10.0 {
            format!("{:.1} s", s.max(0.0))
        } else {
            duration(s)
        }
    })
}

/// Distance from metres: `840 m`, `8.42 km`, `123.4 km`.
#[must_use]
pub fn distance_m(metres: f64) -> String {
    if metres < 1000.0 {
        format!("{:.0} m", metres.max(0.0))
    } else if metres < 100_000.0 {
        format!("{:.2} km", metres / 1000.0)
    } else {
        format!("{:.1} km", metres / 1000.0)
    }
}

#[must_use]
pub fn range_km(km: f64) -> String {
    format!("{:.0} km", km.max(0.0))
}

/// Consumption; a missing one keeps its unit (`n/a Wh/km`) so the figure reads on its own.
#[must_use]
pub fn wh_per_km(consumption: Option<f64>) -> String {
    or_na(consumption, |c| format!("{c:.0}")) + " Wh/km"
}

#[must_use]
pub fn kwh(energy_wh: f64) -> String {
    format!("{:.2} kWh", energy_wh / 1000.0)
}

/// State of charge 0..1 as `76 %`.
#[must_use]
pub fn soc_pct(soc: f64) -> String {
    format!("{:.0} %", (soc * 100.0).clamp(0.0, 100.0))
}

#[must_use]
pub fn rate(messages_per_s: Option<f64>) -> String {
    or_na(messages_per_s, |r| format!("{r:.1} msg/s"))
}

/// Heating / air-conditioning level words (MODEL.md: off / low / medium / high).
#[must_use]
pub fn aux_level(level: u8) -> &'static str {
    match level {
        0 => "off",
        1 => "low",
        2 => "med",
        3 => "high",
        _ => "max",
    }
}

/// The text of a vehicle's state badge: `DRIVING 12 min`, `PARKED 12 min`, `CHARGING 7.4 kW`,
/// `DEPLETED 3 min`.
#[must_use]
pub fn state_badge(v: &VehicleSnapshot) -> String {
    let d = duration(v.state_duration_s);
    match v.state {
        VehicleState::Driving => format!("DRIVING {d}"),
        VehicleState::Parked => format!("PARKED {d}"),
        VehicleState::Charging => format!("CHARGING {}", power_kw_unsigned(v.charging_power_w)),
        VehicleState::Depleted => format!("DEPLETED {d}"),
    }
}

/// An event as the header shows it: `10:42:07 Nissan LEAF: PARKED`.
#[must_use]
pub fn event_line(e: &Event, vehicles: &[VehicleSnapshot]) -> String {
    let iso = format_iso8601(e.time);
    let clock = iso.get(11..19).unwrap_or("");
    let who = e
        .vehicle
        .and_then(|i| vehicles.get(i))
        .map_or(String::new(), |v| format!("{}: ", v.name));
    format!("{clock} {who}{}", e.message)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_signs() {
        assert_eq!(power_kw(23_449.0), "+23.4 kW");
        assert_eq!(power_kw(-8_250.0), "-8.3 kW");
        // -40 W rounds to zero: no "-0.0"
        assert_eq!(power_kw(-40.0), "0.0 kW");
        assert_eq!(power_kw_unsigned(7_400.0), "7.4 kW");
    }

    #[test]
    fn missing_values_print_na() {
        assert_eq!(speed_kmh(None), "n/a");
        assert_eq!(grade_pct(None), "n/a");
        assert_eq!(altitude_m(None), "n/a");
        assert_eq!(hdop(None), "n/a");
        assert_eq!(satellites(None, None), "n/a");
        assert_eq!(satellites(Some(9), None), "9/n/a");
        assert_eq!(fix_quality(None), "n/a");
        assert_eq!(age(None), "n/a");
        assert_eq!(wh_per_km(None), "n/a Wh/km");
        assert_eq!(rate(None), "n/a");
    }

    #[test]
    fn units() {
        // 13.4167 m/s × 3.6 = 48.3 km/h
        assert_eq!(speed_kmh(Some(13.4167)), "48.3 km/h");
        assert_eq!(grade_pct(Some(2.14)), "+2.1 %");
        assert_eq!(grade_pct(Some(-0.04)), "0.0 %");
        assert_eq!(distance_m(840.4), "840 m");
        assert_eq!(distance_m(8_424.0), "8.42 km");
        assert_eq!(distance_m(123_456.0), "123.5 km");
        assert_eq!(kwh(2_314.0), "2.31 kWh");
        assert_eq!(soc_pct(0.764), "76 %");
        assert_eq!(soc_pct(1.2), "100 %");
        assert_eq!(wh_per_km(Some(153.6)), "154 Wh/km");
    }

    #[test]
    fn names_fit() {
        let bolt = "Chevrolet Bolt EV (2020, 66 kWh)";
        assert_eq!(fit_name(bolt, 40), bolt);
        assert_eq!(fit_name(bolt, 20), "Chevrolet Bolt EV");
        assert_eq!(fit_name(bolt, 10), "Chevrolet…");
        assert_eq!(fit_name(bolt, 0), "");
    }

    #[test]
    fn durations() {
        assert_eq!(clock(754.9), "0:12:34");
        assert_eq!(clock(3_600.0 * 2.0 + 5.0), "2:00:05");
        assert_eq!(duration(45.2), "45 s");
        assert_eq!(duration(12.0 * 60.0 + 59.0), "12 min");
        assert_eq!(duration(3_900.0), "1 h 05 min");
        assert_eq!(age(Some(0.42)), "0.4 s");
        assert_eq!(age(Some(12.0)), "12 s");
    }

    #[test]
    fn badges() {
        let mut v = VehicleSnapshot {
            state: VehicleState::Parked,
            state_duration_s: 12.0 * 60.0 + 3.0,
            ..VehicleSnapshot::default()
        };
        assert_eq!(state_badge(&v), "PARKED 12 min");
        v.state = VehicleState::Charging;
        v.charging_power_w = 7_400.0;
        assert_eq!(state_badge(&v), "CHARGING 7.4 kW");
    }
}
