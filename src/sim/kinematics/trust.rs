//! How much a fix's altitude is worth: its 1σ from what the source reports, or why it is not
//! trusted at all.

use super::config::GradeConfig;
use crate::sim::sample::{FixQuality, GpsFix};

/// Typical VDOP/HDOP ratio (satellites are above the horizon only, so the vertical geometry is
/// always weaker): used when a receiver reports HDOP but no VDOP.
pub(super) const VDOP_PER_HDOP: f64 = 1.6;

/// Smallest σ ever assumed, m: receivers claiming centimetres still print 0.1 m and the road
/// surface under a car varies by more.
const MIN_SIGMA_M: f64 = 0.5;

/// Why a fix's altitude is not used.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(super) enum Untrusted {
    /// No 3D fix (2D, dead reckoning, no quality).
    Quality,
    /// Fewer satellites than `min_satellites`.
    Satellites,
    /// HDOP above `max_hdop`.
    Hdop,
    /// σ above `max_vertical_accuracy_m`.
    Sigma,
}

/// The 1σ of a fix's GNSS altitude, or why it is not trusted. Order of evidence: a reported
/// vertical accuracy (phones, gpsd `epv`), else UERE × VDOP, else UERE × 1.6 × HDOP, else a
/// default.
pub(super) fn gnss_sigma_m(fix: &GpsFix, g: &GradeConfig) -> Result<f64, Untrusted> {
    if fix.quality.is_some_and(|q| !q.is_good()) {
        return Err(Untrusted::Quality);
    }
    if fix.satellites_used.is_some_and(|n| n < g.min_satellites) {
        return Err(Untrusted::Satellites);
    }
    if fix.hdop.is_some_and(|h| h > g.max_hdop) {
        return Err(Untrusted::Hdop);
    }
    let sigma = fix
        .vertical_accuracy_m
        .or(fix.vdop.map(|v| g.uere_m * v))
        .or(fix.hdop.map(|h| g.uere_m * VDOP_PER_HDOP * h))
        .unwrap_or(g.gnss_sigma_m)
        .max(MIN_SIGMA_M);
    if sigma > g.max_vertical_accuracy_m {
        return Err(Untrusted::Sigma);
    }
    Ok(sigma)
}

/// A position good enough to look up terrain elevation at.
pub(super) fn position_ok(fix: &GpsFix, g: &GradeConfig) -> bool {
    fix.quality
        .is_none_or(|q| q != FixQuality::DeadReckoning && q != FixQuality::NoFix)
        && fix.hdop.is_none_or(|h| h <= g.max_hdop)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fix() -> GpsFix {
        GpsFix {
            altitude_m: Some(500.0),
            quality: Some(FixQuality::Fix3d),
            ..GpsFix::default()
        }
    }

    #[test]
    fn sigma_by_hand() {
        let g = GradeConfig::default();
        // Nothing reported: the default 10 m.
        assert_eq!(gnss_sigma_m(&fix(), &g), Ok(10.0));
        // HDOP 1.5: 4 m · 1.6 · 1.5 = 9.6 m.
        let f = GpsFix {
            hdop: Some(1.5),
            ..fix()
        };
        assert!((gnss_sigma_m(&f, &g).unwrap() - 9.6).abs() < 1e-12);
        // VDOP 2.9 (the Z205's GSA) wins over HDOP: 4 · 2.9 = 11.6 m.
        let f = GpsFix {
            vdop: Some(2.9),
            ..f
        };
        assert!((gnss_sigma_m(&f, &g).unwrap() - 11.6).abs() < 1e-12);
        // A phone's vertical accuracy wins over both; an RTK claim is floored at 0.5 m.
        let f = GpsFix {
            vertical_accuracy_m: Some(0.02),
            ..f
        };
        assert_eq!(gnss_sigma_m(&f, &g), Ok(0.5));
    }

    #[test]
    fn a_starting_receiver_is_not_trusted() {
        let g = GradeConfig::default();
        // The cold start of issue 11: 4 satellites, HDOP 24.
        let f = GpsFix {
            satellites_used: Some(4),
            hdop: Some(24.0),
            ..fix()
        };
        assert_eq!(gnss_sigma_m(&f, &g), Err(Untrusted::Satellites));
        let f = GpsFix {
            satellites_used: Some(7),
            ..f
        };
        assert_eq!(gnss_sigma_m(&f, &g), Err(Untrusted::Hdop));
        let f = GpsFix {
            hdop: Some(4.0),
            ..f
        };
        // 4 · 1.6 · 4 = 25.6 m > 20 m.
        assert_eq!(gnss_sigma_m(&f, &g), Err(Untrusted::Sigma));
        let f = GpsFix {
            quality: Some(FixQuality::Fix2d),
            ..f
        };
        assert_eq!(gnss_sigma_m(&f, &g), Err(Untrusted::Quality));
    }
}
