//! Air density from temperature and altitude (ideal gas, ISA pressure).
//!
//! `ρ = p / (R_d · T)` with the dry-air gas constant and the pressure of the ICAO/ISO 2533
//! standard atmosphere at the altitude (troposphere: `p = p0 · (1 − L·h/T0)^(g/(R_d·L))`).
//! The model's reference density (`AIR_DENSITY_KG_PER_M3` = 1.2 kg/m³) is the air of the
//! type-approval hall (≈ 20 °C at sea level: 1.204 kg/m³), so road-load data stay valid at 20 °C.

use crate::sim::units::G_MPS2;
use crate::sim::vehicle::model::AIR_DENSITY_KG_PER_M3;

/// Specific gas constant of dry air, J/(kg·K) (ISO 2533).
pub const R_DRY_AIR_J_PER_KG_K: f64 = 287.052_87;
/// ISA sea-level pressure (Pa) and temperature (K), and tropospheric lapse rate (K/m).
pub const SEA_LEVEL_PRESSURE_PA: f64 = 101_325.0;
const SEA_LEVEL_TEMP_K: f64 = 288.15;
const LAPSE_K_PER_M: f64 = 0.006_5;
/// Zero of the Celsius scale, K.
pub const ZERO_C_IN_K: f64 = 273.15;

/// Standard-atmosphere pressure at `altitude_m` (valid in the troposphere, −500…11 000 m).
#[must_use]
pub fn pressure_pa(altitude_m: f64) -> f64 {
    let h = altitude_m.clamp(-500.0, 11_000.0);
    let exponent = G_MPS2 / (R_DRY_AIR_J_PER_KG_K * LAPSE_K_PER_M);
    SEA_LEVEL_PRESSURE_PA * (1.0 - LAPSE_K_PER_M * h / SEA_LEVEL_TEMP_K).powf(exponent)
}

/// Density of dry air at `temp_c` and `altitude_m`, kg/m³.
#[must_use]
pub fn density_kg_per_m3(temp_c: f64, altitude_m: f64) -> f64 {
    pressure_pa(altitude_m) / (R_DRY_AIR_J_PER_KG_K * (temp_c.clamp(-60.0, 60.0) + ZERO_C_IN_K))
}

/// Density relative to the model's reference density (multiplies the aerodynamic term).
#[must_use]
pub fn density_factor(temp_c: f64, altitude_m: f64) -> f64 {
    density_kg_per_m3(temp_c, altitude_m) / AIR_DENSITY_KG_PER_M3
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cold_air_is_denser_by_the_temperature_ratio() {
        // Same pressure: ρ(0 °C)/ρ(20 °C) = 293.15/273.15 = 1.0732 (hand), the issue's +7.3 %.
        let r = density_kg_per_m3(0.0, 0.0) / density_kg_per_m3(20.0, 0.0);
        assert!((r - 293.15 / 273.15).abs() < 1e-12);
        assert!((r - 1.073).abs() < 0.001);
    }

    #[test]
    fn sea_level_and_altitude_match_the_standard_atmosphere() {
        // ISA tables: 1.225 kg/m³ at 15 °C, sea level; 89 875 Pa at 1000 m; 79 495 Pa at 2000 m.
        assert!((density_kg_per_m3(15.0, 0.0) - 1.225).abs() < 0.001);
        assert!((pressure_pa(1000.0) - 89_875.0).abs() < 10.0);
        assert!((pressure_pa(2000.0) - 79_495.0).abs() < 10.0);
        // The reference hall: 20 °C at sea level is the model's 1.2 kg/m³ within 0.4 %.
        assert!((density_factor(20.0, 0.0) - 1.0).abs() < 0.004);
    }
}
