//! What the decoders counted: per source and in total. Bad input is data, never a panic.

use std::fmt;

use serde::Serialize;

use crate::ingest::frame::SourceId;

/// Why a sentence or message was thrown away (bad input).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RejectReason {
    /// NMEA checksum does not match the sentence.
    BadChecksum,
    /// NMEA sentence cut short (no `*hh`, or a new `$` before it); JSON ended early.
    Truncated,
    /// Bytes that cannot be in an NMEA sentence (non-ASCII).
    NotAscii,
    /// Longer than any real receiver emits (merged sentences, garbage).
    TooLong,
    /// A field that does not parse (NMEA) or a sentence of the wrong shape.
    Malformed,
    /// Not JSON: syntax error, number out of range (`1e400`), nesting too deep.
    MalformedJson,
    /// JSON of a known format with a wrong type (a string where a number belongs) or a
    /// required field missing.
    WrongType,
    /// NaN or infinity in a numeric field.
    NonFinite,
    /// A value outside what is physically possible (latitude 95°, pressure 5 hPa, time in 1900).
    OutOfRange,
    /// Neither NMEA nor any supported JSON format.
    UnknownFormat,
    /// A message that needs a time of its own and has none.
    MissingTime,
}

impl RejectReason {
    pub const ALL: [RejectReason; 11] = [
        RejectReason::BadChecksum,
        RejectReason::Truncated,
        RejectReason::NotAscii,
        RejectReason::TooLong,
        RejectReason::Malformed,
        RejectReason::MalformedJson,
        RejectReason::WrongType,
        RejectReason::NonFinite,
        RejectReason::OutOfRange,
        RejectReason::UnknownFormat,
        RejectReason::MissingTime,
    ];
    const COUNT: usize = Self::ALL.len();

    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            RejectReason::BadChecksum => "bad checksum",
            RejectReason::Truncated => "truncated",
            RejectReason::NotAscii => "not ASCII",
            RejectReason::TooLong => "too long",
            RejectReason::Malformed => "malformed",
            RejectReason::MalformedJson => "malformed JSON",
            RejectReason::WrongType => "wrong type",
            RejectReason::NonFinite => "non-finite number",
            RejectReason::OutOfRange => "out of range",
            RejectReason::UnknownFormat => "unknown format",
            RejectReason::MissingTime => "missing time",
        }
    }
}

impl fmt::Display for RejectReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why well-formed input produced nothing (not an error).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IgnoreReason {
    /// Empty line (CR/LF runs, `GPSd` Forwarder's `\r\n\r\n`).
    Blank,
    /// `#` comment or header line (gpsd and GENIVI logs, `GnssLogger` header).
    Comment,
    /// Proprietary `$P…` sentence (`SiRF`, Garmin, Broadcom, …), whatever its checksum.
    Proprietary,
    /// A talker that is not a GNSS receiver (`$HCHDG` compass, `$II…`).
    NonGnssTalker,
    /// A GNSS sentence evshadow does not use (RMB, BOD, RTE, TXT, …).
    UnusedSentence,
    /// RMC/GGA/GNS/GLL without a time of fix: nothing to place in time.
    NoTime,
    /// A phone sensor other than the barometer (accelerometer, gyroscope, …).
    OtherSensor,
    /// Protocol chatter: gpsd VERSION/DEVICES/WATCH, `SensorServer` touch events.
    Control,
    /// A `GnssLogger` record that is not NMEA (`Raw,`, `Fix,`, `Status,` …).
    GnssLoggerRecord,
}

impl IgnoreReason {
    pub const ALL: [IgnoreReason; 9] = [
        IgnoreReason::Blank,
        IgnoreReason::Comment,
        IgnoreReason::Proprietary,
        IgnoreReason::NonGnssTalker,
        IgnoreReason::UnusedSentence,
        IgnoreReason::NoTime,
        IgnoreReason::OtherSensor,
        IgnoreReason::Control,
        IgnoreReason::GnssLoggerRecord,
    ];
    const COUNT: usize = Self::ALL.len();

    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            IgnoreReason::Blank => "blank",
            IgnoreReason::Comment => "comment",
            IgnoreReason::Proprietary => "proprietary",
            IgnoreReason::NonGnssTalker => "non-GNSS talker",
            IgnoreReason::UnusedSentence => "unused sentence",
            IgnoreReason::NoTime => "no time",
            IgnoreReason::OtherSensor => "other sensor",
            IgnoreReason::Control => "control message",
            IgnoreReason::GnssLoggerRecord => "GnssLogger record",
        }
    }
}

impl fmt::Display for IgnoreReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A wire format, detected per message.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    Nmea,
    /// NMEA wrapped as `NMEA,$GNRMC,…*77,<ms>` (Android `GnssLogger` / `GPSTest` logs).
    GnssLogger,
    /// `SensorServer` `/gps` (and forks with `timestamp` / `"type":"android.sensor.gps"`).
    SensorServerGps,
    /// `SensaGram` GPS datagram (`"type":"android.gps"`).
    SensaGramGps,
    /// `SensorServer` / `SensaGram` sensor event (`values`, `timestamp` ns since boot).
    SensorServerSensor,
    /// Sensor Logger HTTP push / MQTT envelope (also what the CSV import produces).
    SensorLogger,
    Gpsd,
    /// evshadow's own JSON line format (`docs/own-format.md`).
    Evshadow,
    /// A vehicle logger's CSV (`time_s,speed_kmh,…`, see [`super::drive_log`]).
    DriveLogCsv,
    /// The phone page served by `listen` (`docs/browser-format.md`).
    BrowserPage,
}

impl Format {
    pub const ALL: [Format; 10] = [
        Format::Nmea,
        Format::GnssLogger,
        Format::SensorServerGps,
        Format::SensaGramGps,
        Format::SensorServerSensor,
        Format::SensorLogger,
        Format::Gpsd,
        Format::Evshadow,
        Format::DriveLogCsv,
        Format::BrowserPage,
    ];

    /// Human-readable name, for `SourceHealth::format`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Format::Nmea => "NMEA 0183",
            Format::GnssLogger => "GnssLogger NMEA",
            Format::SensorServerGps => "SensorServer GPS JSON",
            Format::SensaGramGps => "SensaGram GPS JSON",
            Format::SensorServerSensor => "SensorServer sensor JSON",
            Format::SensorLogger => "Sensor Logger JSON",
            Format::Gpsd => "gpsd JSON",
            Format::Evshadow => "evshadow JSON",
            Format::DriveLogCsv => "drive log CSV",
            Format::BrowserPage => "evshadow page (browser geolocation)",
        }
    }

    fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Counters for one source, or summed over all sources.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// Frames pushed.
    pub frames: u64,
    /// NMEA sentences that passed all checks and were used.
    pub sentences_ok: u64,
    /// JSON messages (or Sensor Logger readings) decoded and used.
    pub messages_ok: u64,
    pub fixes: u64,
    pub pressures: u64,
    pub skies: u64,
    /// Climate samples (ambient temperature, HVAC power) from drive logs.
    pub climates: u64,
    /// Samples dropped because the same source already gave one within
    /// [`super::DUPLICATE_WINDOW_US`] of the same kind (Sensor Logger duplicates, re-sent batches).
    pub duplicates: u64,
    /// Samples emitted although older than the previous one of the same kind from that source
    /// (device time went backwards, or an out-of-order batch). Kept: the engine skips `dt <= 0`.
    pub time_backwards: u64,
    /// RMC sentences accepted despite a wrong checksum (only with
    /// [`super::DecodeOptions::accept_bad_checksum_rmc`]).
    pub bad_checksum_accepted: u64,
    rejected: [u64; RejectReason::COUNT],
    ignored: [u64; IgnoreReason::COUNT],
}

impl Counters {
    #[must_use]
    pub fn rejected(&self, r: RejectReason) -> u64 {
        self.rejected[r as usize]
    }

    #[must_use]
    pub fn ignored(&self, r: IgnoreReason) -> u64 {
        self.ignored[r as usize]
    }

    #[must_use]
    pub fn rejected_total(&self) -> u64 {
        self.rejected.iter().sum()
    }

    #[must_use]
    pub fn ignored_total(&self) -> u64 {
        self.ignored.iter().sum()
    }

    /// Non-zero reject counts, in [`RejectReason::ALL`] order.
    pub fn rejected_by_reason(&self) -> impl Iterator<Item = (RejectReason, u64)> + '_ {
        RejectReason::ALL
            .iter()
            .map(|&r| (r, self.rejected(r)))
            .filter(|&(_, n)| n > 0)
    }

    /// Non-zero ignore counts, in [`IgnoreReason::ALL`] order.
    pub fn ignored_by_reason(&self) -> impl Iterator<Item = (IgnoreReason, u64)> + '_ {
        IgnoreReason::ALL
            .iter()
            .map(|&r| (r, self.ignored(r)))
            .filter(|&(_, n)| n > 0)
    }

    pub(super) fn add_rejected(&mut self, r: RejectReason) {
        self.rejected[r as usize] += 1;
    }

    pub(super) fn add_ignored(&mut self, r: IgnoreReason) {
        self.ignored[r as usize] += 1;
    }
}

/// Counters and detection results for one source.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SourceStats {
    pub source: SourceId,
    pub counters: Counters,
    /// Format of the last message that was recognised.
    pub format: Option<Format>,
    /// Last reject, e.g. `bad checksum: $GPRMC,021331.00,…*29 (computed 75)`.
    pub last_error: Option<String>,
    formats_seen: u16,
}

impl SourceStats {
    pub(super) fn new(source: SourceId) -> Self {
        SourceStats {
            source,
            counters: Counters::default(),
            format: None,
            last_error: None,
            formats_seen: 0,
        }
    }

    /// Every format recognised on this source so far.
    pub fn formats_seen(&self) -> impl Iterator<Item = Format> + '_ {
        Format::ALL
            .iter()
            .copied()
            .filter(|f| self.formats_seen & f.bit() != 0)
    }

    pub(super) fn set_format(&mut self, f: Format) {
        self.format = Some(f);
        self.formats_seen |= f.bit();
    }
}

/// Everything [`super::Decoders`] counted.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct DecodeStats {
    /// Sum over all sources.
    pub total: Counters,
    /// One entry per source that has state now. A source whose connection closed, or that was
    /// idle too long or evicted at the cap, leaves the list (its counts stay in `total`).
    pub sources: Vec<SourceStats>,
    /// Last reject on any source, prefixed with the source.
    pub last_error: Option<String>,
    /// Sources released because their connection closed.
    pub sources_released: u64,
    /// Sources whose state was dropped because they were idle for
    /// [`super::SOURCE_IDLE_US`] or because [`super::MAX_SOURCES`] others were newer.
    pub sources_evicted: u64,
    /// Format of the last source released (what the stream was once its connection closed).
    pub released_format: Option<Format>,
}

impl DecodeStats {
    #[must_use]
    pub fn source(&self, id: &SourceId) -> Option<&SourceStats> {
        self.sources.iter().find(|s| &s.source == id)
    }
}
