//! Vehicle loggers' CSV drive logs (OBD/CAN loggers, research data sets): one row per sample,
//! columns found by header name, so order is free and extra columns are ignored.
//!
//! | column | unit | |
//! |---|---|---|
//! | `time_s` | s | **required**, rising; relative or epoch seconds |
//! | `speed_kmh` | km/h | **required**: the vehicle's own speed |
//! | `elevation_m` | m | road or GNSS elevation (grade comes from it through the kinematics) |
//! | `latitude`, `longitude` | degrees WGS84 | position (chargers, map) |
//! | `ambient_temp_c` | °C | outside temperature |
//! | `heating_power_kw`, `aircon_power_kw` | kW | measured electrical power of heater and A/C |
//!
//! The header is recognised by `time_s` and `speed_kmh` among its cells; every later line of
//! the same source is a row. An empty cell is a value not logged. A row whose time or speed is
//! missing or bad is rejected (counted, with the row number and the column in the message); a
//! bad optional cell is rejected on its own and the rest of the row is used.
//!
//! A heater reading at an ambient of 21 °C or more ([`NO_HEATING_FROM_C`]) is taken as 0 W: no
//! cabin needs heat there, and such readings were measured not to reach the battery.
//!
//! Each row gives a [`GpsFix`] (speed, elevation, position) and, when the row has any of the
//! climate columns, a [`ClimateSample`] just after it: the row's HVAC power is then the
//! auxiliary load of the step that *starts* at the row (rows of per-second loggers hold the
//! mean over the following second).

use super::{Ctx, Excerpt, Format, IgnoreReason, RejectReason};
use crate::sim::sample::{ClimateSample, FixQuality, GpsFix, Sample};
use crate::sim::thermal::cabin::DEFAULT_SET_POINT_C;
use crate::sim::time::Timestamp;

/// Column positions of one drive log (from its header), and the reader of its rows.
#[derive(Debug, Default)]
pub struct DriveLogState {
    time_s: usize,
    speed_kmh: usize,
    elevation_m: Option<usize>,
    latitude: Option<usize>,
    longitude: Option<usize>,
    ambient_temp_c: Option<usize>,
    heating_power_kw: Option<usize>,
    aircon_power_kw: Option<usize>,
    /// Data rows seen since the header (for messages).
    rows: u64,
    reader: RowReader,
}

/// Physical bounds of the optional columns: a value outside is a logger fault, not data.
const ELEVATION_RANGE_M: std::ops::RangeInclusive<f64> = -500.0..=9000.0;
const AMBIENT_RANGE_C: std::ops::RangeInclusive<f64> = -60.0..=70.0;
/// A car's heater or A/C draws at most ~10 kW; 50 kW leaves room for buses and trucks.
const HVAC_RANGE_KW: std::ops::RangeInclusive<f64> = 0.0..=50.0;
/// Faster than any road vehicle; the kinematics apply the tighter configured limit.
const SPEED_RANGE_KMH: std::ops::RangeInclusive<f64> = 0.0..=500.0;
/// ±10¹⁰ s (317 years): relative times and epoch seconds both fit.
const TIME_LIMIT_S: f64 = 1e10;

/// A CSV reader refilled for each line, kept with its source's columns: building a reader
/// (its state machine) costs more than the row it reads, which made decoding a drive log
/// mostly reader construction.
#[derive(Debug)]
struct RowReader(csv::Reader<std::io::Cursor<Vec<u8>>>);

impl Default for RowReader {
    fn default() -> Self {
        RowReader(
            csv::ReaderBuilder::new()
                .has_headers(false)
                .trim(csv::Trim::All)
                .flexible(true)
                .from_reader(std::io::Cursor::new(Vec::new())),
        )
    }
}

impl RowReader {
    /// The first record of `line` (`None`: no record, or not CSV).
    fn cells(&mut self, line: &[u8]) -> Option<csv::StringRecord> {
        let buf = self.0.get_mut().get_mut();
        buf.clear();
        buf.extend_from_slice(line);
        // Back to the start: clears the reader's buffer, parser and end-of-input state
        // (`seek_raw`: `seek` skips all that when the position is already 0, as after an
        // empty line).
        self.0
            .seek_raw(std::io::SeekFrom::Start(0), csv::Position::new())
            .ok()?;
        let mut rec = csv::StringRecord::new();
        self.0.read_record(&mut rec).ok()?.then_some(rec)
    }
}

impl DriveLogState {
    /// The columns of a header line, if it is a drive log header.
    #[must_use]
    pub fn from_header(line: &[u8]) -> Option<Self> {
        let mut reader = RowReader::default();
        let rec = reader.cells(line)?;
        let find = |name: &str| rec.iter().position(|c| c == name);
        Some(DriveLogState {
            time_s: find("time_s")?,
            speed_kmh: find("speed_kmh")?,
            elevation_m: find("elevation_m"),
            latitude: find("latitude"),
            longitude: find("longitude"),
            ambient_temp_c: find("ambient_temp_c"),
            heating_power_kw: find("heating_power_kw"),
            aircon_power_kw: find("aircon_power_kw"),
            rows: 0,
            reader,
        })
    }

    /// True when the log has a measured HVAC power column.
    #[must_use]
    pub fn has_hvac(&self) -> bool {
        self.heating_power_kw.is_some() || self.aircon_power_kw.is_some()
    }
}

/// Cheap pre-check before a CSV parse: a header names `time_s` and `speed_kmh`.
pub(crate) fn looks_like_header(payload: &[u8]) -> bool {
    let has = |needle: &[u8]| payload.windows(needle.len()).any(|w| w == needle);
    payload.len() < 4096 && has(b"time_s") && has(b"speed_kmh")
}

/// One line of a source whose drive log header was seen (or the header itself).
#[expect(
    clippy::cast_possible_truncation,
    clippy::too_many_lines,
    reason = "float to integer for display or an index, in range by construction; one list or layout that reads best in one place"
)]
pub(crate) fn decode_line(
    payload: &[u8],
    ctx: &mut Ctx<'_>,
    state: &mut Option<DriveLogState>,
    out: &mut Vec<Sample>,
) {
    ctx.format(Format::DriveLogCsv);
    if looks_like_header(payload)
        && let Some(cols) = DriveLogState::from_header(payload)
    {
        // A header again (concatenated logs): the new column order holds from here.
        *state = Some(cols);
        ctx.ignore(IgnoreReason::Comment);
        return;
    }
    let Some(cols) = state.as_mut() else {
        return;
    };
    cols.rows += 1;
    let row = cols.rows;
    let Some(rec) = cols.reader.cells(payload) else {
        ctx.reject(
            RejectReason::Malformed,
            format_args!("drive log row {row}: not CSV: {}", Excerpt(payload)),
        );
        return;
    };
    let required = |ctx: &mut Ctx<'_>, i: usize, name: &str| -> Option<f64> {
        match number(rec.get(i)) {
            Cell::Value(v) => Some(v),
            Cell::Empty => {
                let reason = if name == "time_s" {
                    RejectReason::MissingTime
                } else {
                    RejectReason::Malformed
                };
                ctx.reject(reason, format_args!("drive log row {row}: {name} is empty"));
                None
            }
            Cell::Bad(r, text) => {
                ctx.reject(r, format_args!("drive log row {row}: {name} `{text}`"));
                None
            }
        }
    };
    let Some(time_s) = required(ctx, cols.time_s, "time_s") else {
        return;
    };
    let Some(speed_kmh) = required(ctx, cols.speed_kmh, "speed_kmh") else {
        return;
    };
    if time_s.abs() >= TIME_LIMIT_S {
        ctx.reject(
            RejectReason::OutOfRange,
            format_args!("drive log row {row}: time_s {time_s} beyond ±1e10 s"),
        );
        return;
    }
    if !SPEED_RANGE_KMH.contains(&speed_kmh) {
        ctx.reject(
            RejectReason::OutOfRange,
            format_args!("drive log row {row}: speed_kmh {speed_kmh} outside 0–500 km/h"),
        );
        return;
    }
    let optional = |ctx: &mut Ctx<'_>,
                    i: Option<usize>,
                    name: &str,
                    range: std::ops::RangeInclusive<f64>|
     -> Option<f64> {
        let (r, detail) = match number(rec.get(i?)) {
            Cell::Empty => return None,
            Cell::Value(v) if range.contains(&v) => return Some(v),
            Cell::Value(v) => (
                RejectReason::OutOfRange,
                format!(
                    "{v} outside {}…{}",
                    range.start().round(),
                    range.end().round()
                ),
            ),
            Cell::Bad(r, text) => (r, format!("`{text}`")),
        };
        ctx.reject(
            r,
            format_args!("drive log row {row}: {name} {detail} (value not used, row kept)"),
        );
        None
    };
    let elevation_m = optional(ctx, cols.elevation_m, "elevation_m", ELEVATION_RANGE_M);
    let lat = optional(ctx, cols.latitude, "latitude", -90.0..=90.0);
    let lon = optional(ctx, cols.longitude, "longitude", -180.0..=180.0);
    let ambient_temp_c = optional(ctx, cols.ambient_temp_c, "ambient_temp_c", AMBIENT_RANGE_C);
    let heating_kw = optional(
        ctx,
        cols.heating_power_kw,
        "heating_power_kw",
        HVAC_RANGE_KW,
    );
    let aircon_kw = optional(ctx, cols.aircon_power_kw, "aircon_power_kw", HVAC_RANGE_KW);
    let heating_kw = plausible_heating_kw(heating_kw, ambient_temp_c);
    let time = Timestamp::from_micros((time_s * 1e6).round() as i64);
    // A position needs both halves; (0, 0) is a logger's "no position".
    let (lat_deg, lon_deg) = match (lat, lon) {
        (Some(a), Some(b)) if !(a == 0.0 && b == 0.0) => (Some(a), Some(b)),
        _ => (None, None),
    };
    out.push(Sample::Fix(GpsFix {
        time,
        lat_deg,
        lon_deg,
        altitude_m: elevation_m,
        // Loggers rarely say; road elevation from GPS/maps is above sea level.
        altitude_datum: None,
        speed_mps: Some(speed_kmh / 3.6),
        quality: Some(FixQuality::VehicleLog),
        ..GpsFix::default()
    }));
    if ambient_temp_c.is_some() || heating_kw.is_some() || aircon_kw.is_some() {
        out.push(Sample::Climate(ClimateSample {
            time,
            ambient_temp_c,
            heating_power_w: heating_kw.map(|p| p * 1000.0),
            aircon_power_w: aircon_kw.map(|p| p * 1000.0),
        }));
    }
    ctx.message_ok();
}

/// At or above this ambient temperature a heater reading is not taken as battery power: the
/// cabin needs no heat to reach the set point (the climate model's default), so a reading there
/// is a logger artefact. Measured on the ten bundled BMW i3 trips (recordings/realev-i3): on all
/// five summer trips (16.9–27.9 °C) the heater channel reads 2.8–5.5 kW at standstill while the
/// battery draws the same (A08: 0.44 kW with it at 3.9 kW, 0.49 kW with it at 0); on all five
/// winter trips (2.6–8.7 °C) battery minus A/C at standstill is the heater reading + 0.5–0.7 kW.
/// The data set's own description says its summer trips had measurement trouble.
pub const NO_HEATING_FROM_C: f64 = DEFAULT_SET_POINT_C;

/// The logged heater power to use: 0 when the row's ambient is at or above
/// [`NO_HEATING_FROM_C`] (see there), else as logged.
fn plausible_heating_kw(heating_kw: Option<f64>, ambient_c: Option<f64>) -> Option<f64> {
    match (heating_kw, ambient_c) {
        (Some(_), Some(a)) if a >= NO_HEATING_FROM_C => Some(0.0),
        (h, _) => h,
    }
}

enum Cell<'a> {
    Empty,
    Value(f64),
    Bad(RejectReason, &'a str),
}

fn number(cell: Option<&str>) -> Cell<'_> {
    match cell {
        None | Some("") => Cell::Empty,
        Some(text) => match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Cell::Value(v),
            Ok(_) => Cell::Bad(RejectReason::NonFinite, text),
            Err(_) => Cell::Bad(RejectReason::Malformed, text),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_by_name_any_order() {
        let s = DriveLogState::from_header(b"speed_kmh, foo ,time_s,aircon_power_kw").unwrap();
        assert_eq!((s.time_s, s.speed_kmh), (2, 0));
        assert_eq!(s.aircon_power_kw, Some(3));
        assert!(s.has_hvac());
        assert!(DriveLogState::from_header(b"time,speed_kmh").is_none());
        assert!(!looks_like_header(b"1,2,3"));
    }

    #[test]
    fn the_reused_row_reader_reads_each_line_as_a_fresh_one() {
        let fresh = |line: &[u8]| {
            csv::ReaderBuilder::new()
                .has_headers(false)
                .trim(csv::Trim::All)
                .flexible(true)
                .from_reader(line)
                .records()
                .next()
                .and_then(Result::ok)
        };
        // Longer, shorter, quoted, empty and non-UTF-8 lines after one another: nothing of a
        // line carries over to the next.
        let lines: [&[u8]; 8] = [
            b"1, 2.5 ,3,4,5",
            b"6,7",
            b"\"8,9\",10",
            b"",
            b"\"open quote,11",
            b"12,\xff\xfe",
            b" 13 ",
            b"14,15,16",
        ];
        let mut reader = RowReader::default();
        for line in lines {
            assert_eq!(
                reader.cells(line),
                fresh(line),
                "{}",
                String::from_utf8_lossy(line)
            );
        }
        assert_eq!(reader.cells(b"6,7").unwrap().len(), 2);
    }

    #[test]
    fn no_heating_at_or_above_the_set_point() {
        // 3 kW logged at 5 °C heats; at 21 °C and 27.5 °C (A08's mean) it is no battery power.
        assert_eq!(plausible_heating_kw(Some(3.0), Some(5.0)), Some(3.0));
        assert_eq!(plausible_heating_kw(Some(3.0), Some(20.9)), Some(3.0));
        assert_eq!(plausible_heating_kw(Some(3.0), Some(21.0)), Some(0.0));
        assert_eq!(plausible_heating_kw(Some(3.0), Some(27.5)), Some(0.0));
        // Without an ambient reading the log is taken as it is; nothing logged stays nothing.
        assert_eq!(plausible_heating_kw(Some(3.0), None), Some(3.0));
        assert_eq!(plausible_heating_kw(None, Some(25.0)), None);
    }
}
