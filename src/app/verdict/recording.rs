//! One recording decoded for the report: its samples, first and last fix, and where it
//! starts and ends. Shared by the plain history (`history.rs`) and the schedules that place
//! drives on a calendar (`schedule.rs`).

use std::path::{Path, PathBuf};

use crate::ingest::decode::{DecodeOptions, Decoders};
use crate::ingest::source::file::open_input;
use crate::sim::charger;
use crate::sim::sample::Sample;
use crate::sim::time::Timestamp;

/// Places closer than this are one place (m): a car park, and GPS error.
pub const SAME_PLACE_M: f64 = 200.0;

/// Two positions (lat, lon) within [`SAME_PLACE_M`] of each other.
#[must_use]
pub fn same_place(a: (f64, f64), b: (f64, f64)) -> bool {
    charger::distance_m(a.0, a.1, b.0, b.1) <= SAME_PLACE_M
}

/// Adds `p` to `places` unless one of them is already the same place.
pub fn add_place(places: &mut Vec<(f64, f64)>, p: (f64, f64)) {
    if !places.iter().any(|&q| same_place(q, p)) {
        places.push(p);
    }
}

/// 1980-01-06T00:00:00Z, the start of GPS time: no GNSS fix with a date is older.
const GPS_EPOCH: Timestamp = Timestamp(315_964_800_000_000);

/// One decoded recording.
#[derive(Clone, Debug)]
pub struct Recording {
    pub path: PathBuf,
    pub samples: Vec<Sample>,
    /// First and last fix time.
    pub first: Timestamp,
    pub last: Timestamp,
    /// First and last known position (lat, lon).
    pub start_place: Option<(f64, f64)>,
    pub end_place: Option<(f64, f64)>,
    pub frames: u64,
    pub rejected: u64,
}

pub(super) fn decode(path: &Path, opts: &DecodeOptions) -> Result<Recording, String> {
    let frames = open_input(path).map_err(|e| format!("cannot open: {e}"))?;
    let mut decoders = Decoders::with_options(opts.clone());
    let mut samples = Vec::new();
    let mut n = 0u64;
    for frame in frames {
        let frame = frame.map_err(|e| format!("cannot read: {e}"))?;
        n += 1;
        decoders.push(&frame, &mut samples);
    }
    decoders.flush(&mut samples);
    let fixes = || {
        samples.iter().filter_map(|s| match s {
            Sample::Fix(f) => Some(f),
            _ => None,
        })
    };
    let place = |f: &crate::sim::sample::GpsFix| f.lat_deg.zip(f.lon_deg);
    let (Some(first), Some(last)) = (fixes().next(), fixes().next_back()) else {
        return Err(format!(
            "no usable fix in {n} frames ({} rejected)",
            decoders.stats().total.rejected_total()
        ));
    };
    Ok(Recording {
        path: path.to_path_buf(),
        first: first.time,
        last: last.time,
        start_place: fixes().find_map(place),
        end_place: fixes().filter_map(place).next_back(),
        frames: n,
        rejected: decoders.stats().total.rejected_total(),
        samples,
    })
}

impl Recording {
    /// Its times are calendar times (GGA-only logs carry the time of day without a date, a
    /// drive log may be timed from its start: such a drive goes on a calendar only by a
    /// schedule).
    #[must_use]
    pub fn is_dated(&self) -> bool {
        self.first >= GPS_EPOCH
    }
}
