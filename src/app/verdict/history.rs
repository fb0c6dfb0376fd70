//! Recordings → one time-ordered history: each file decoded once (in parallel), put in order
//! of its first fix, and checked for overlap. The vehicles then run over it one after another
//! (`simulate.rs`), so the time between two recordings is parking, as the state machine sees
//! any gap in the data.

use std::path::PathBuf;

use rayon::prelude::*;

use crate::ingest::decode::DecodeOptions;

use super::recording::{Recording, add_place, decode, same_place};
use super::schedule::Schedule;
use super::tz::LocalOffset;

/// A recording left out, and why (reported, counted; the report goes on).
#[derive(Clone, Debug, PartialEq)]
pub struct Skipped {
    pub path: PathBuf,
    pub reason: String,
}

/// The history: recordings in time order, and those left out.
#[derive(Clone, Debug, Default)]
pub struct History {
    pub recordings: Vec<Recording>,
    pub skipped: Vec<Skipped>,
    /// Home places a schedule names (lat, lon), each once.
    pub homes: Vec<(f64, f64)>,
}

/// Decodes `paths` (already expanded) and the drives of `schedules`, and orders them. A
/// recording that cannot be read, has no fix or no calendar date, or starts before the
/// previous one ends (the same drive twice, or two loggers) is skipped with its reason; a
/// scheduled drive is never skipped: any such problem of a schedule is an error
/// ([`Schedule::arrange`]), and a plain recording overlapping a scheduled drive is skipped.
pub fn load(
    paths: &[PathBuf],
    schedules: &[Schedule],
    opts: &DecodeOptions,
) -> Result<History, String> {
    let decoded: Vec<Result<Recording, String>> =
        paths.par_iter().map(|p| decode(p, opts)).collect();
    let mut h = History::default();
    for s in schedules {
        let drives: Vec<_> = s.drives.par_iter().map(|d| decode(&d.path, opts)).collect();
        let arranged = s.arrange(drives)?;
        // Drives of two schedules must not overlap either.
        let mut all: Vec<&Recording> = h.recordings.iter().chain(&arranged.recordings).collect();
        all.sort_by_key(|r| r.first);
        if let Some(w) = all.windows(2).find(|w| w[1].first <= w[0].last) {
            return Err(format!(
                "{}: a drive ({}) overlaps a drive of another schedule ({})",
                s.path.display(),
                w[1].path.display(),
                w[0].path.display()
            ));
        }
        h.recordings.extend(arranged.recordings);
        for p in arranged.homes {
            add_place(&mut h.homes, p);
        }
    }
    let mut ok = Vec::new();
    for (p, r) in paths.iter().zip(decoded) {
        match r {
            Ok(r) if r.is_dated() => ok.push(r),
            Ok(_) => h.skipped.push(Skipped {
                path: p.clone(),
                reason: "its times have no calendar date (GGA-only NMEA, or a drive log timed from its start; a schedule can give it one)".to_owned(),
            }),
            Err(reason) => h.skipped.push(Skipped {
                path: p.clone(),
                reason,
            }),
        }
    }
    ok.sort_by(|a, b| a.first.cmp(&b.first).then_with(|| a.path.cmp(&b.path)));
    for r in ok {
        // The earliest kept recording it overlaps (scheduled drives were kept first).
        if let Some(prev) = h
            .recordings
            .iter()
            .filter(|k| k.first <= r.last && r.first <= k.last)
            .min_by_key(|k| k.first)
        {
            h.skipped.push(Skipped {
                reason: format!(
                    "overlaps {} in time (the same drive twice?)",
                    prev.path.display()
                ),
                path: r.path,
            });
            continue;
        }
        h.recordings.push(r);
    }
    h.recordings.sort_by_key(|r| r.first);
    Ok(h)
}

impl History {
    /// The first known position.
    #[must_use]
    pub fn first_place(&self) -> Option<(f64, f64)> {
        self.recordings.iter().find_map(|r| r.start_place)
    }

    /// Where the car spends the night: the start of each day's first recording and the end of
    /// each day's last one, grouped within [`SAME_PLACE_M`](super::recording::SAME_PLACE_M);
    /// the most frequent place wins (the earliest on a tie). `None` without positions.
    #[must_use]
    pub fn overnight_place(&self, tz: LocalOffset) -> Option<(f64, f64)> {
        let mut places = Vec::new();
        for (i, r) in self.recordings.iter().enumerate() {
            let day = tz.day(r.first);
            let first_of_day = i == 0 || tz.day(self.recordings[i - 1].last) < day;
            let last_of_day = self
                .recordings
                .get(i + 1)
                .is_none_or(|n| tz.day(n.first) > tz.day(r.last));
            if first_of_day && let Some(p) = r.start_place {
                places.push(p);
            }
            if last_of_day && let Some(p) = r.end_place {
                places.push(p);
            }
        }
        let count = |p: (f64, f64)| places.iter().filter(|&&q| same_place(p, q)).count();
        let mut best: Option<((f64, f64), usize)> = None;
        for &p in &places {
            let n = count(p);
            if best.is_none_or(|(_, b)| n > b) {
                best = Some((p, n));
            }
        }
        best.map(|(p, _)| p)
    }
}
