//! Recording: raw frames as JSONL (header line + one frame per line), writer and reader.
//!
//! ```text
//! {"format":"evshadow-rec","version":1,"created":"2026-05-01T10:00:00.000Z","tool":"evshadow 0.1.0"}
//! {"t_recv":1777629600000000,"source":"udp:0.0.0.0:10110","kind":"datagram","payload":"$GPRMC,…*6C\r\n"}
//! {"t_recv":1777629600100000,"source":"ws:10.0.0.5:8080","kind":"ws_binary","payload_b64":"AP8="}
//! ```
//!
//! - `t_recv`: µs since the Unix epoch (arrival time); `source`: [`SourceId`]; `kind`: one of
//!   `line`, `datagram`, `ws_text`, `ws_binary`, `http_body`, or `closed` (no data: the
//!   connection of that source ended; its payload is empty). Readers before `closed` existed
//!   report such a line as a bad line.
//! - `payload`: the bytes when they are valid UTF-8 (JSON escapes keep CR, LF and NUL exact);
//!   otherwise `payload_b64` (standard base64 with padding). Either way the bytes come back
//!   exactly as received.
//! - The header may carry more keys (kept in [`RecordHeader::extra`]); readers ignore unknown
//!   keys on frame lines too, so the format can grow without a version bump. A different
//!   `version` is refused.
//!
//! The reader is a plain iterator. A last line without a line ending that does not parse is
//! a recording cut off mid-write: it is skipped with a warning and counted
//! ([`RecordReader::torn_lines`]). Any other bad line is an error item; iteration continues.

use std::borrow::Cow;
use std::fs::{File, OpenOptions};
use std::io::{self, BufRead, BufWriter, Write};
use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::frame::{FrameKind, RawFrame, SourceId};
use crate::sim::time::{Timestamp, format_iso8601};

pub const FORMAT_NAME: &str = "evshadow-rec";
pub const FORMAT_VERSION: u32 = 1;

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("I/O: {0}")]
    Io(#[from] io::Error),
    #[error("not an evshadow recording: {0}")]
    BadHeader(String),
    #[error("recording version {0} is not supported (this build reads version {FORMAT_VERSION})")]
    UnsupportedVersion(u64),
    #[error("line {line}: {msg}")]
    BadLine { line: u64, msg: String },
    #[error("{0} is not a plain file name inside the recordings folder")]
    OutsideFolder(PathBuf),
}

/// The first line of a recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordHeader {
    pub format: String,
    pub version: u64,
    /// ISO-8601 UTC creation time.
    pub created: String,
    /// `evshadow <version>`.
    pub tool: String,
    /// Anything else the writer wanted to note (settings, device, …).
    #[serde(flatten)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

impl RecordHeader {
    /// A header for a recording created at `created` by this build.
    #[must_use]
    pub fn new(created: Timestamp) -> Self {
        RecordHeader {
            format: FORMAT_NAME.to_owned(),
            version: u64::from(FORMAT_VERSION),
            created: format_iso8601(created),
            tool: concat!("evshadow ", env!("CARGO_PKG_VERSION")).to_owned(),
            extra: serde_json::Map::new(),
        }
    }
}

#[derive(Serialize)]
struct FrameOut<'a> {
    t_recv: i64,
    source: &'a str,
    kind: FrameKind,
    #[serde(skip_serializing_if = "Option::is_none")]
    payload: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    payload_b64: Option<&'a str>,
}

#[derive(Deserialize)]
struct FrameIn<'a> {
    t_recv: i64,
    #[serde(borrow)]
    source: Cow<'a, str>,
    kind: FrameKind,
    #[serde(borrow, default)]
    payload: Option<Cow<'a, str>>,
    #[serde(borrow, default)]
    payload_b64: Option<Cow<'a, str>>,
}

/// Writes a recording to any `Write` (buffered inside). Call [`Self::flush`] periodically and
/// at shutdown; dropping flushes too, but drops cannot report errors.
pub struct RecordWriter<W: Write> {
    out: BufWriter<W>,
    b64: String,
    frames: u64,
}

impl<W: Write> RecordWriter<W> {
    /// Writes the header line.
    pub fn new(inner: W, header: &RecordHeader) -> Result<Self, RecordError> {
        let mut out = BufWriter::with_capacity(64 * 1024, inner);
        serde_json::to_writer(&mut out, header).map_err(io::Error::from)?;
        out.write_all(b"\n")?;
        Ok(RecordWriter {
            out,
            b64: String::new(),
            frames: 0,
        })
    }

    pub fn write(&mut self, frame: &RawFrame) -> io::Result<()> {
        let (payload, payload_b64) = if let Ok(s) = std::str::from_utf8(&frame.payload) {
            (Some(s), None)
        } else {
            self.b64.clear();
            data_encoding::BASE64.encode_append(&frame.payload, &mut self.b64);
            (None, Some(self.b64.as_str()))
        };
        let line = FrameOut {
            t_recv: frame.t_recv.micros(),
            source: frame.source.as_str(),
            kind: frame.kind,
            payload,
            payload_b64,
        };
        serde_json::to_writer(&mut self.out, &line)?;
        self.out.write_all(b"\n")?;
        self.frames += 1;
        Ok(())
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    #[must_use]
    pub fn frames_written(&self) -> u64 {
        self.frames
    }

    /// Flushes and returns the inner writer.
    pub fn into_inner(self) -> io::Result<W> {
        self.out
            .into_inner()
            .map_err(io::IntoInnerError::into_error)
    }
}

/// Creates a new recording file in `dir` (created if missing) and writes its header.
///
/// `name` must be a plain file name (no directories, no `..`); `None` names the file after
/// `created`, e.g. `2026-05-01_10-00-00.jsonl`. An existing file is never overwritten: a
/// suffix `-2`, `-3`, … is added instead.
pub fn create_recording(
    dir: &Path,
    name: Option<&str>,
    created: Timestamp,
) -> Result<(PathBuf, RecordWriter<File>), RecordError> {
    let name = if let Some(n) = name {
        let mut comps = Path::new(n).components();
        match (comps.next(), comps.next()) {
            (Some(Component::Normal(c)), None) if !n.starts_with('.') && c == n => n.to_owned(),
            _ => return Err(RecordError::OutsideFolder(PathBuf::from(n))),
        }
    } else {
        // 2026-05-01T10:00:00.000Z → 2026-05-01_10-00-00 (no ':' for other file systems)
        let iso = format_iso8601(created);
        format!("{}.jsonl", iso[..19].replace('T', "_").replace(':', "-"))
    };
    std::fs::create_dir_all(dir)?;
    let (stem, ext) = match name.rsplit_once('.') {
        Some((s, e)) if !s.is_empty() => (s.to_owned(), format!(".{e}")),
        _ => (name.clone(), String::new()),
    };
    for n in 1..=1000 {
        let file_name = if n == 1 {
            name.clone()
        } else {
            format!("{stem}-{n}{ext}")
        };
        let path = dir.join(&file_name);
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(file) => {
                let writer = RecordWriter::new(file, &RecordHeader::new(created))?;
                return Ok((path, writer));
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e.into()),
        }
    }
    Err(RecordError::Io(io::Error::new(
        io::ErrorKind::AlreadyExists,
        format!("1000 recordings named {name} already exist"),
    )))
}

/// Reads a recording: a sync iterator of frames.
pub struct RecordReader<R: BufRead> {
    input: R,
    header: RecordHeader,
    line: Vec<u8>,
    line_no: u64,
    torn: u64,
    /// The last source seen, to share one `Arc<str>` between its frames.
    last_source: Option<SourceId>,
    done: bool,
}

impl<R: BufRead> RecordReader<R> {
    /// Reads and checks the header line.
    pub fn new(mut input: R) -> Result<Self, RecordError> {
        let mut line = Vec::new();
        let n = input.read_until(b'\n', &mut line)?;
        if n == 0 {
            return Err(RecordError::BadHeader("empty file".into()));
        }
        let header = parse_header(&line)?;
        Ok(RecordReader {
            input,
            header,
            line,
            line_no: 1,
            torn: 0,
            last_source: None,
            done: false,
        })
    }

    #[must_use]
    pub fn header(&self) -> &RecordHeader {
        &self.header
    }

    /// Torn last lines skipped (0 or 1).
    #[must_use]
    pub fn torn_lines(&self) -> u64 {
        self.torn
    }

    fn parse_line(&mut self, terminated: bool) -> Option<Result<RawFrame, RecordError>> {
        let text = self.line.strip_suffix(b"\n").unwrap_or(&self.line);
        let text = text.strip_suffix(b"\r").unwrap_or(text);
        if text.iter().all(u8::is_ascii_whitespace) {
            return None;
        }
        let parsed = serde_json::from_slice::<FrameIn<'_>>(text)
            .map_err(|e| e.to_string())
            .and_then(|f| {
                let payload = match (f.payload, f.payload_b64) {
                    (Some(p), None) => p.into_owned().into_bytes(),
                    (None, Some(b)) => data_encoding::BASE64
                        .decode(b.as_bytes())
                        .map_err(|e| format!("payload_b64: {e}"))?,
                    _ => return Err("need exactly one of payload, payload_b64".to_owned()),
                };
                let source = match &self.last_source {
                    Some(s) if s.as_str() == f.source => s.clone(),
                    _ => {
                        let s = SourceId::new(&f.source);
                        self.last_source = Some(s.clone());
                        s
                    }
                };
                Ok(RawFrame {
                    t_recv: Timestamp::from_micros(f.t_recv),
                    source,
                    kind: f.kind,
                    payload,
                })
            });
        match parsed {
            Ok(frame) => Some(Ok(frame)),
            Err(msg) if !terminated => {
                self.torn += 1;
                tracing::warn!(
                    line = self.line_no,
                    "recording ends with a torn line (skipped): {msg}"
                );
                None
            }
            Err(msg) => Some(Err(RecordError::BadLine {
                line: self.line_no,
                msg,
            })),
        }
    }
}

fn parse_header(line: &[u8]) -> Result<RecordHeader, RecordError> {
    let v: serde_json::Value = serde_json::from_slice(line)
        .map_err(|e| RecordError::BadHeader(format!("first line is not JSON ({e})")))?;
    match v.get("format").and_then(serde_json::Value::as_str) {
        Some(FORMAT_NAME) => {}
        Some(other) => return Err(RecordError::BadHeader(format!("format is {other:?}"))),
        None => {
            return Err(RecordError::BadHeader(
                "no \"format\" in the first line".into(),
            ));
        }
    }
    match v.get("version").and_then(serde_json::Value::as_u64) {
        Some(n) if n == u64::from(FORMAT_VERSION) => {}
        Some(n) => return Err(RecordError::UnsupportedVersion(n)),
        None => return Err(RecordError::BadHeader("no numeric \"version\"".into())),
    }
    serde_json::from_value(v).map_err(|e| RecordError::BadHeader(e.to_string()))
}

impl<R: BufRead> Iterator for RecordReader<R> {
    type Item = Result<RawFrame, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            self.line.clear();
            match self.input.read_until(b'\n', &mut self.line) {
                Ok(0) => self.done = true,
                Ok(_) => {
                    self.line_no += 1;
                    let terminated = self.line.last() == Some(&b'\n');
                    if let Some(item) = self.parse_line(terminated) {
                        return Some(item);
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    self.done = true;
                    return Some(Err(e.into()));
                }
            }
        }
        None
    }
}

/// Opens a recording file for reading.
pub fn open_recording(path: &Path) -> Result<RecordReader<io::BufReader<File>>, RecordError> {
    RecordReader::new(io::BufReader::with_capacity(256 * 1024, File::open(path)?))
}

/// Does this line claim to be a recording header (whatever its version)? For input format
/// detection: a wrong version must still be reported as such.
#[must_use]
pub fn is_header_line(line: &[u8]) -> bool {
    serde_json::from_slice::<serde_json::Value>(line)
        .ok()
        .and_then(|v| {
            v.get("format")
                .and_then(|f| f.as_str().map(|f| f == FORMAT_NAME))
        })
        .unwrap_or(false)
}
