//! What a transport hands over: bytes as received, with arrival time and origin. No parsing.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::sim::time::Timestamp;

/// Where a frame came from, e.g. `ws:192.168.1.20:51234`, `udp:0.0.0.0:10110`, `file:drive.nmea`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct SourceId(pub Arc<str>);

impl SourceId {
    #[must_use]
    pub fn new(s: &str) -> Self {
        SourceId(Arc::from(s))
    }

    #[must_use]
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Display for SourceId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// How the transport framed the bytes (informational; decoders detect the format themselves).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameKind {
    /// One line of a byte stream (TCP, file), without its line ending.
    Line,
    /// One UDP datagram.
    Datagram,
    /// One WebSocket text message.
    WsText,
    /// One WebSocket binary message.
    WsBinary,
    /// One HTTP request body (Sensor Logger push).
    HttpBody,
    /// Not data: the connection this source id names has closed (empty payload). Decoders emit
    /// what they still assemble for it (an NMEA epoch waits for the next one) and release the
    /// source's state. Recorded like a frame, so a replay ends the connection at the same point.
    Closed,
}

#[derive(Clone, Debug, PartialEq)]
pub struct RawFrame {
    /// Arrival time on the receiving machine (the fallback time base).
    pub t_recv: Timestamp,
    pub source: SourceId,
    pub kind: FrameKind,
    pub payload: Vec<u8>,
}
