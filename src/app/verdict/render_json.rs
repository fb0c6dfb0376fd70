//! `--format json`: `{"days": N, "vehicles": [{"name", "file", "verdict", "days_home_only",
//! "days_public_charging", "days_failed", "public_stops", "energy_wall_wh", "cost", "co2_kg",
//! "reference_wh_per_km_110", …detail}], …context}`. `cost` is `null` without a tariff.

use super::judge::Report;

pub fn json(report: &Report) -> anyhow::Result<String> {
    let mut s = serde_json::to_string_pretty(report)?;
    s.push('\n');
    Ok(s)
}
