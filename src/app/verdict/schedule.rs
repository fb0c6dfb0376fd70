//! A schedule (TOML) places recordings on a calendar, so that drives recorded on other days,
//! or with no date at all, make one history: a fleet engineer's "this car did these drives
//! that week". It is given to `report` like a recording.
//!
//! ```toml
//! [places]                                   # optional names for LAT,LON
//! home = "48.1374,11.5755"
//! work = "48.2656,11.6712"
//!
//! [[drive]]
//! file = "realev-i3/tum-i3-TripA03.csv"      # relative to this file
//! start = "2026-03-02T07:40:00+01:00"        # its first fix is put here (with a UTC offset)
//! from = "home"                              # where it starts and ends: for drives without
//! to = "work"                                # positions; a name of [places] or "LAT,LON"
//!
//! [[drive]]
//! file = "genivi-z205-switzerland-20100403.nmea"
//! start = "2026-03-07T08:10:00+01:00"        # a dated recording moves by whole seconds
//! from = "home"                              # its own recorded start is a home
//! ```
//!
//! - `start` moves every sample of the recording by the same amount (its first fix lands
//!   on `start`); it is required for a recording without calendar dates (a drive log timed
//!   from 0) and optional for a dated one. The offset in `start` fixes the instant only; the
//!   report's local days are as always `--tz` or the solar offset of the first position.
//! - `from`/`to` on a drive **without positions** put its first fix at `from` and its last at
//!   `to` (between them the place is unknown and taken as `from`, as for any gap in
//!   positions): that is where it parks and can charge before and after. On a drive **with
//!   positions** only `"home"` is allowed: it marks the recorded start (`from`) or end (`to`)
//!   as a home.
//! - **Home.** Every place a drive starts or ends at `"home"` is a home charger of
//!   `--home KW` (the `[places]` entry `home` for drives without positions, the recorded place
//!   for the others), unless `--home-at` is given. A week assembled from drives recorded in
//!   several regions thus charges at home in each; without any `"home"` the report infers one
//!   place as for plain recordings.
//! - Scheduled drives must not overlap in time (an error naming both).
//!
//! Every check of a schedule is here: [`Schedule::parse`] (the file: syntax, fields, dates,
//! places, that each file exists and is a recording, not a schedule) and [`Schedule::arrange`] (the decoded drives: calendar
//! date, positions, overlap). Each error is one line naming the schedule and the drive.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::ingest::decode::iso::parse_iso8601;
use crate::sim::sample::Sample;
use crate::sim::time::Timestamp;

use super::Place;
use super::recording::{Recording, add_place};
use super::tz::{LocalOffset, clock_label, date_label};

/// The file as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScheduleFile {
    #[serde(default)]
    places: BTreeMap<String, String>,
    #[serde(default)]
    drive: Vec<DriveEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DriveEntry {
    file: String,
    /// A string or a TOML offset date-time.
    start: Option<toml::Value>,
    from: Option<String>,
    to: Option<String>,
}

/// One end of a drive: a place, and whether it is home.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Spot {
    /// `None`: `"home"` without a `[places]` entry (valid only on a drive with positions).
    pub place: Option<Place>,
    pub home: bool,
}

/// One scheduled drive.
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    /// 1-based, in the order of the file (for messages).
    pub number: usize,
    /// As written in the schedule, and resolved against the schedule's folder.
    pub file: String,
    pub path: PathBuf,
    /// Where its first fix goes, and the offset it was written in (for messages).
    pub start: Option<(Timestamp, LocalOffset)>,
    pub from: Option<Spot>,
    pub to: Option<Spot>,
}

/// A parsed and checked schedule.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    pub path: PathBuf,
    pub drives: Vec<Drive>,
}

/// Recordings placed on the calendar, and the homes the schedule names.
#[derive(Clone, Debug, Default)]
pub struct Arranged {
    pub recordings: Vec<Recording>,
    /// Home places (lat, lon), in order of first use, each once (within
    /// [`SAME_PLACE_M`](super::recording::SAME_PLACE_M)).
    pub homes: Vec<(f64, f64)>,
}

/// Is this input a schedule (by its ending)?
#[must_use]
pub fn is_schedule(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
}

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// `2026-03-02T07:40:00+01:00` (seconds may be left out; `Z` for UTC). The offset is
/// required: a bare local time would mean different instants on different machines.
fn parse_start(s: &str) -> Result<(Timestamp, LocalOffset), String> {
    let t = s.trim();
    let bad = || {
        format!(
            "start `{s}`: expected a date and time with its UTC offset, e.g. 2026-03-02T07:40:00+01:00"
        )
    };
    let zone_len = if t.ends_with(['Z', 'z']) {
        1
    } else if t.len() > 6 && t.is_char_boundary(t.len() - 6) && {
        let z = &t.as_bytes()[t.len() - 6..];
        matches!(z[0], b'+' | b'-') && z[3] == b':'
    } {
        6
    } else {
        return Err(bad());
    };
    let (head, zone) = t.split_at(t.len() - zone_len);
    let offset = if zone_len == 1 {
        LocalOffset::UTC
    } else {
        LocalOffset::parse(zone).map_err(|_| bad())?
    };
    let full = if head.len() == 16 {
        format!("{head}:00{zone}")
    } else {
        t.to_owned()
    };
    let time = parse_iso8601(&full).ok_or_else(bad)?;
    Ok((time, offset))
}

impl Schedule {
    /// Reads and checks a schedule file.
    pub fn read(path: &Path) -> anyhow::Result<Schedule> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("{}: cannot read the schedule: {e}", path.display()))?;
        Schedule::parse(&text, path).map_err(anyhow::Error::msg)
    }

    /// Parses a schedule's text; `path` locates it (files are relative to its folder). Every
    /// error is one line: `SCHEDULE: drive N (FILE): why`, or `SCHEDULE: line L: why`.
    pub fn parse(text: &str, path: &Path) -> Result<Schedule, String> {
        let origin = path.display();
        let raw: ScheduleFile = toml::from_str(text).map_err(|e| match e.span() {
            Some(span) => format!(
                "{origin}: line {}: {}",
                line_of(text, span.start),
                e.message()
            ),
            None => format!("{origin}: {}", e.message()),
        })?;
        if raw.drive.is_empty() {
            return Err(format!(
                "{origin}: no [[drive]] entries (each needs file = \"…\" and start = \"…\")"
            ));
        }
        let mut places = BTreeMap::new();
        for (name, at) in &raw.places {
            let p: Place = at
                .parse()
                .map_err(|e| format!("{origin}: [places] {name} = \"{at}\": {e}"))?;
            places.insert(name.as_str(), p);
        }
        let folder = path.parent().unwrap_or(Path::new(""));
        let mut drives = Vec::new();
        for (i, d) in raw.drive.iter().enumerate() {
            let number = i + 1;
            let here = format!("{origin}: drive {number} ({})", d.file);
            let file_path = folder.join(&d.file);
            if !file_path.is_file() {
                return Err(format!("{here}: no such file ({})", file_path.display()));
            }
            if is_schedule(&file_path) {
                return Err(format!(
                    "{here}: is itself a schedule; a drive is a recording (schedules do not nest)"
                ));
            }
            let start = match &d.start {
                None => None,
                Some(toml::Value::String(s)) => {
                    Some(parse_start(s).map_err(|e| format!("{here}: {e}"))?)
                }
                Some(toml::Value::Datetime(dt)) => {
                    Some(parse_start(&dt.to_string()).map_err(|e| format!("{here}: {e}"))?)
                }
                Some(other) => {
                    return Err(format!(
                        "{here}: start = {other}: expected a date and time with its UTC offset, e.g. \"2026-03-02T07:40:00+01:00\""
                    ));
                }
            };
            let spot = |key: &str, v: &Option<String>| -> Result<Option<Spot>, String> {
                let Some(name) = v else { return Ok(None) };
                if let Some(p) = places.get(name.as_str()) {
                    return Ok(Some(Spot {
                        place: Some(*p),
                        home: name == "home",
                    }));
                }
                if name == "home" {
                    return Ok(Some(Spot {
                        place: None,
                        home: true,
                    }));
                }
                match name.parse::<Place>() {
                    Ok(p) => Ok(Some(Spot {
                        place: Some(p),
                        home: false,
                    })),
                    Err(_) if !name.contains(',') => Err(format!(
                        "{here}: {key} = \"{name}\": not a name in [places] nor LAT,LON"
                    )),
                    Err(e) => Err(format!("{here}: {key} = \"{name}\": {e}")),
                }
            };
            drives.push(Drive {
                number,
                file: d.file.clone(),
                path: file_path,
                start,
                from: spot("from", &d.from)?,
                to: spot("to", &d.to)?,
            });
        }
        Ok(Schedule {
            path: path.to_path_buf(),
            drives,
        })
    }

    fn here(&self, d: &Drive) -> String {
        format!("{}: drive {} ({})", self.path.display(), d.number, d.file)
    }

    /// Places the decoded drives (`decoded[i]` is `drives[i]`, or why it could not be read)
    /// on the calendar: moved to `start`, positions from `from`/`to`, homes collected, and no
    /// two overlapping. Sorted by time.
    pub fn arrange(&self, decoded: Vec<Result<Recording, String>>) -> Result<Arranged, String> {
        let mut out = Arranged::default();
        let mut placed: Vec<(Recording, &Drive)> = Vec::new();
        for (d, r) in self.drives.iter().zip(decoded) {
            let here = self.here(d);
            let mut r = r.map_err(|e| format!("{here}: {e}"))?;
            match d.start {
                Some((start, _)) => {
                    let delta_us = start.micros() - r.first.micros();
                    shift(&mut r, delta_us);
                }
                None if !r.is_dated() => {
                    return Err(format!(
                        "{here}: its times have no calendar date: give it a start = \"YYYY-MM-DDTHH:MM:SS+HH:MM\""
                    ));
                }
                None => {}
            }
            let positioned = r.start_place.is_some();
            for (key, s) in [("from", d.from), ("to", d.to)] {
                let Some(s) = s else { continue };
                if positioned && !s.home {
                    return Err(format!(
                        "{here}: {key}: the recording has its own positions; only {key} = \"home\" (its recorded {}) is allowed",
                        if key == "from" { "start" } else { "end" }
                    ));
                }
                if !positioned && s.place.is_none() {
                    return Err(format!(
                        "{here}: {key} = \"home\": the recording has no positions; say where home is: [places] home = \"LAT,LON\""
                    ));
                }
            }
            if positioned {
                if d.from.is_some_and(|s| s.home) {
                    push_home(&mut out.homes, r.start_place);
                }
                if d.to.is_some_and(|s| s.home) {
                    push_home(&mut out.homes, r.end_place);
                }
            } else {
                let at = |s: Option<Spot>| s.and_then(|s| s.place).map(|p| (p.lat_deg, p.lon_deg));
                stamp(&mut r, at(d.from), at(d.to));
                for s in [d.from, d.to].into_iter().flatten().filter(|s| s.home) {
                    push_home(&mut out.homes, s.place.map(|p| (p.lat_deg, p.lon_deg)));
                }
            }
            placed.push((r, d));
        }
        placed.sort_by_key(|(r, d)| (r.first, d.number));
        for w in placed.windows(2) {
            let ((a, da), (b, db)) = (&w[0], &w[1]);
            if b.first <= a.last {
                return Err(format!(
                    "{}: drive {} ({}, {}) overlaps drive {} ({}, {})",
                    self.path.display(),
                    db.number,
                    db.file,
                    span_text(b, db),
                    da.number,
                    da.file,
                    span_text(a, da)
                ));
            }
        }
        out.recordings = placed.into_iter().map(|(r, _)| r).collect();
        Ok(out)
    }
}

/// `2026-03-02 07:40–07:51` in the offset the drive's start was written in (UTC otherwise).
fn span_text(r: &Recording, d: &Drive) -> String {
    let tz = d.start.map_or(LocalOffset::UTC, |(_, o)| o);
    let end_day = if tz.day(r.last) == tz.day(r.first) {
        String::new()
    } else {
        format!("{} ", date_label(tz.day(r.last)))
    };
    format!(
        "{} {}–{end_day}{}",
        date_label(tz.day(r.first)),
        clock_label(tz.time_of_day_s(r.first)),
        clock_label(tz.time_of_day_s(r.last))
    )
}

fn push_home(homes: &mut Vec<(f64, f64)>, p: Option<(f64, f64)>) {
    if let Some(p) = p {
        add_place(homes, p);
    }
}

/// Every sample `delta_us` later (negative: earlier).
fn shift(r: &mut Recording, delta_us: i64) {
    let by = |t: &mut Timestamp| *t = Timestamp::from_micros(t.micros() + delta_us);
    for s in &mut r.samples {
        match s {
            Sample::Fix(f) => by(&mut f.time),
            Sample::Pressure(p) => by(&mut p.time),
            Sample::Sky(k) => by(&mut k.time),
            Sample::Climate(c) => by(&mut c.time),
            Sample::Pause(p) => by(&mut p.time),
        }
    }
    by(&mut r.first);
    by(&mut r.last);
}

/// A drive without positions gets `from` on its first fix and `to` on its last (its speed
/// stays the logged one: a vehicle log's fixes carry their own speed).
fn stamp(r: &mut Recording, from: Option<(f64, f64)>, to: Option<(f64, f64)>) {
    let mut fixes = r.samples.iter_mut().filter_map(|s| match s {
        Sample::Fix(f) => Some(f),
        _ => None,
    });
    if let (Some(p), Some(f)) = (from, fixes.next()) {
        (f.lat_deg, f.lon_deg) = (Some(p.0), Some(p.1));
    }
    if let (Some(p), Some(f)) = (to, fixes.next_back()) {
        (f.lat_deg, f.lon_deg) = (Some(p.0), Some(p.1));
    }
    r.start_place = from.or(to);
    r.end_place = to.or(from);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::time::timestamp_from_utc;

    #[test]
    fn starts_need_their_offset() {
        // 07:40 at +01:00 is 06:40 UTC; seconds may be left out; Z is UTC.
        let t = timestamp_from_utc(2026, 3, 2, 6.0 * 3600.0 + 40.0 * 60.0);
        assert_eq!(parse_start("2026-03-02T07:40:00+01:00").unwrap().0, t);
        assert_eq!(parse_start("2026-03-02T07:40+01:00").unwrap().0, t);
        assert_eq!(parse_start("2026-03-02T06:40:00Z").unwrap().0, t);
        assert_eq!(
            parse_start("2026-03-01T22:40:00-08:00").unwrap(),
            (t, LocalOffset { minutes: -480 })
        );
        for bad in [
            "2026-03-02T07:40:00",
            "2026-03-02T07:40",
            "2026-03-02",
            "2026-13-02T07:40:00+01:00",
            "2026-03-02T07:40:00+15:00",
            "07:40+01:00",
            "",
        ] {
            assert!(parse_start(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn home_places_are_kept_once() {
        let mut homes = Vec::new();
        push_home(&mut homes, Some((48.0, 11.0)));
        // 0.001° of latitude is 111 m: the same place.
        push_home(&mut homes, Some((48.001, 11.0)));
        push_home(&mut homes, Some((48.01, 11.0)));
        push_home(&mut homes, None);
        assert_eq!(homes, [(48.0, 11.0), (48.01, 11.0)]);
    }
}
