//! Limits of the network sources (set from CLI/config by the lead), the reconnect backoff
//! and the per-connection rate bound.

use std::time::Duration;

use tokio::time::Instant;

/// Default `listen` address. All interfaces, because the phone is another host on the Wi-Fi
/// (a loopback default would only work with `adb reverse`); exposure is covered by the
/// mandatory access token and the limits below. Port 8765 is unassigned by IANA and not used
/// by the phone apps we talk to (`SensorServer` 8080, `GPS2IP` 11123, `BlueNMEA` 4352, gpsd 2947).
pub const DEFAULT_LISTEN_ADDR: &str = "0.0.0.0:8765";

/// Protections of the `listen` server.
#[derive(Clone, Debug, PartialEq)]
pub struct ListenLimits {
    /// Concurrent connections; beyond, a connection gets `503` and is closed.
    pub max_connections: usize,
    /// Time from accept (or from a keep-alive request's first byte) to the end of its headers.
    pub header_timeout: Duration,
    /// Time to receive a whole request body once the headers are in.
    pub body_timeout: Duration,
    /// How long a keep-alive connection may wait for its next request.
    pub keep_alive_idle: Duration,
    /// A WebSocket that sends nothing (not even a ping) for this long is closed.
    pub ws_idle_timeout: Duration,
    /// Request line + headers; beyond → `431`.
    pub max_head_bytes: usize,
    /// Number of header lines; beyond → `431`.
    pub max_headers: usize,
    /// `Content-Length` of `POST /push`; beyond → `413`.
    pub max_body_bytes: usize,
    /// One WebSocket message; beyond → close (1009), counted as oversized.
    pub max_ws_message_bytes: usize,
    /// One WebSocket frame (fragment) payload.
    pub max_ws_frame_bytes: usize,
    /// Sustained messages per second per connection (WS messages and HTTP requests).
    pub rate_per_s: u32,
    /// Burst size of the per-connection token bucket.
    pub rate_burst: u32,
}

impl Default for ListenLimits {
    fn default() -> Self {
        ListenLimits {
            max_connections: 64,
            header_timeout: Duration::from_secs(10),
            body_timeout: Duration::from_secs(10),
            keep_alive_idle: Duration::from_secs(60),
            ws_idle_timeout: Duration::from_secs(120),
            max_head_bytes: 8 * 1024,
            max_headers: 32,
            max_body_bytes: 1024 * 1024,
            max_ws_message_bytes: 256 * 1024,
            max_ws_frame_bytes: 256 * 1024,
            // A phone sends ~1 Hz GPS plus a few sensors; 200/s is two orders of headroom.
            rate_per_s: 200,
            rate_burst: 400,
        }
    }
}

/// Limits of the client sources (`ws://`, `tcp://`, `gpsd://`).
#[derive(Clone, Debug, PartialEq)]
pub struct ClientLimits {
    pub backoff: Backoff,
    /// TCP connect plus WebSocket handshake.
    pub connect_timeout: Duration,
    /// No data for this long → reconnect (catches half-open connections after Wi-Fi loss).
    pub idle_timeout: Duration,
    /// WebSocket client: largest message / frame accepted.
    pub max_ws_message_bytes: usize,
    /// TCP: longest line kept; longer lines are dropped and counted.
    pub max_line_bytes: usize,
    /// `udp://`: senders bounded like connections.
    pub udp: UdpLimits,
}

/// UDP has no connections: each sender address is bounded as a `listen` connection is.
#[derive(Clone, Debug, PartialEq)]
pub struct UdpLimits {
    /// Senders tracked at once; a new one beyond them is refused (counted) until one is idle.
    pub max_senders: usize,
    /// A sender silent this long is forgotten (as an idle WebSocket is closed).
    pub sender_idle: Duration,
    /// Datagrams per sender: sustained rate and burst (as messages per connection).
    pub rate_per_s: u32,
    pub rate_burst: u32,
}

impl Default for UdpLimits {
    fn default() -> Self {
        let listen = ListenLimits::default();
        UdpLimits {
            max_senders: listen.max_connections,
            sender_idle: listen.ws_idle_timeout,
            rate_per_s: listen.rate_per_s,
            rate_burst: listen.rate_burst,
        }
    }
}

impl Default for ClientLimits {
    fn default() -> Self {
        ClientLimits {
            backoff: Backoff::default(),
            connect_timeout: Duration::from_secs(10),
            idle_timeout: Duration::from_secs(60),
            max_ws_message_bytes: 256 * 1024,
            max_line_bytes: 16 * 1024,
            udp: UdpLimits::default(),
        }
    }
}

/// Capped exponential reconnect delay: `initial`, ×2 per failure, at most `max`; back to
/// `initial` after a connection that stayed up for `stable_after`.
#[derive(Clone, Debug, PartialEq)]
pub struct Backoff {
    pub initial: Duration,
    pub max: Duration,
    pub stable_after: Duration,
    current: Duration,
}

impl Default for Backoff {
    fn default() -> Self {
        Backoff::new(
            Duration::from_millis(500),
            Duration::from_secs(30),
            Duration::from_secs(10),
        )
    }
}

impl Backoff {
    #[must_use]
    pub fn new(initial: Duration, max: Duration, stable_after: Duration) -> Self {
        Backoff {
            initial,
            max,
            stable_after,
            current: initial,
        }
    }

    /// The delay before the next attempt; doubles the one after.
    pub fn next_delay(&mut self) -> Duration {
        let d = self.current.min(self.max);
        self.current = (d * 2).min(self.max);
        d
    }

    /// Tells the backoff how long the last connection lasted.
    pub fn connection_lasted(&mut self, up: Duration) {
        if up >= self.stable_after {
            self.current = self.initial;
        }
    }
}

/// Token bucket: `rate_per_s` tokens per second, at most `burst` stored; starts full.
/// Integer arithmetic in nano-tokens, so refills are exact.
#[derive(Clone, Debug)]
pub struct TokenBucket {
    rate_per_s: u64,
    burst_nano: u64,
    tokens_nano: u64,
    last: Instant,
}

const NANO: u64 = 1_000_000_000;

impl TokenBucket {
    #[must_use]
    pub fn new(rate_per_s: u32, burst: u32, now: Instant) -> Self {
        let burst_nano = u64::from(burst.max(1)) * NANO;
        TokenBucket {
            rate_per_s: u64::from(rate_per_s),
            burst_nano,
            tokens_nano: burst_nano,
            last: now,
        }
    }

    /// Takes one token if there is one.
    pub fn try_take(&mut self, now: Instant) -> bool {
        let dt_ns =
            u64::try_from(now.saturating_duration_since(self.last).as_nanos()).unwrap_or(u64::MAX);
        self.last = self.last.max(now);
        // `rate` tokens/s = `rate` nano-tokens/ns.
        self.tokens_nano = self
            .tokens_nano
            .saturating_add(dt_ns.saturating_mul(self.rate_per_s))
            .min(self.burst_nano);
        if self.tokens_nano >= NANO {
            self.tokens_nano -= NANO;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_caps_and_resets() {
        let ms = Duration::from_millis;
        let mut b = Backoff::new(ms(500), Duration::from_secs(30), Duration::from_secs(10));
        // 0.5, 1, 2, 4, 8, 16, then capped at 30 (hand-computed doubling).
        let got: Vec<_> = (0..8).map(|_| b.next_delay()).collect();
        let want: Vec<_> = [500, 1000, 2000, 4000, 8000, 16000, 30000, 30000]
            .into_iter()
            .map(ms)
            .collect();
        assert_eq!(got, want);
        // A short-lived connection does not reset …
        b.connection_lasted(Duration::from_secs(9));
        assert_eq!(b.next_delay(), ms(30000));
        // … a stable one does.
        b.connection_lasted(Duration::from_secs(10));
        assert_eq!(b.next_delay(), ms(500));
    }

    #[test]
    fn bucket_allows_burst_then_rate() {
        let t0 = Instant::now();
        let mut b = TokenBucket::new(200, 400, t0);
        // Full bucket: exactly `burst` messages pass at one instant.
        let passed = (0..1000).filter(|_| b.try_take(t0)).count();
        assert_eq!(passed, 400);
        // 200/s → one token per 5 ms.
        assert!(!b.try_take(t0 + Duration::from_millis(4)));
        assert!(b.try_take(t0 + Duration::from_millis(5)));
        assert!(!b.try_take(t0 + Duration::from_millis(5)));
        // One second later: 200 tokens (hand calc: 1 s × 200/s), not more.
        let t1 = t0 + Duration::from_millis(1005);
        let passed = (0..1000).filter(|_| b.try_take(t1)).count();
        assert_eq!(passed, 200);
        // A long pause refills only to the burst.
        let t2 = t1 + Duration::from_secs(100);
        let passed = (0..1000).filter(|_| b.try_take(t2)).count();
        assert_eq!(passed, 400);
    }
}
