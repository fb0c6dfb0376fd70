//! `udp://0.0.0.0:10110`: NMEA datagrams (`GPSd Forwarder`) or JSON (`SensaGram`).
//!
//! One datagram is one `Datagram` frame, bytes untouched (a datagram may hold several NMEA
//! sentences; the decoder splits them). Source id `udp:<peer ip>`. UDP has no handshake, so
//! there is no access token and `connected` stays false; freshness shows in
//! `last_frame_time`. Anyone who can reach the port can inject data: bind to a specific
//! interface address when that matters.
//!
//! Senders are bounded as `listen` bounds connections ([`UdpLimits`]): at most
//! `max_senders` addresses at once (a new one beyond is refused and counted as a refused
//! connection until one has been idle for `sender_idle`), each with its own token bucket
//! (excess counted as rate limited). A flood from many spoofed addresses costs a fixed table.

use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr};
use std::time::Duration;

use tokio::net::UdpSocket;
use tokio::time::Instant;
use tokio_util::sync::CancellationToken;

use super::limits::{TokenBucket, UdpLimits};
use super::{FrameSink, SourceError, wait_or_cancel};
use crate::ingest::frame::{FrameKind, SourceId};

/// Receive buffer: larger than any UDP payload (the 16-bit UDP length caps it at 65 527
/// bytes over IPv6, 65 507 over IPv4), so no datagram is ever truncated.
pub const MAX_DATAGRAM_BYTES: usize = 64 * 1024;

#[derive(Debug)]
pub struct UdpSource {
    socket: UdpSocket,
    local: SocketAddr,
}

impl UdpSource {
    pub async fn bind(addr: SocketAddr) -> Result<Self, SourceError> {
        let socket = UdpSocket::bind(addr)
            .await
            .map_err(|source| SourceError::Bind { addr, source })?;
        let local = socket
            .local_addr()
            .map_err(|source| SourceError::Bind { addr, source })?;
        Ok(UdpSource { socket, local })
    }

    #[must_use]
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// Receives until `cancel` with the default [`UdpLimits`].
    pub async fn run(self, sink: FrameSink, cancel: CancellationToken) {
        self.run_with(UdpLimits::default(), sink, cancel).await;
    }

    /// Receives until `cancel`. Receive errors are counted, never fatal.
    pub async fn run_with(self, limits: UdpLimits, sink: FrameSink, cancel: CancellationToken) {
        let mut buf = vec![0u8; MAX_DATAGRAM_BYTES];
        let mut senders = Senders::new(limits);
        tracing::info!(local = %self.local, "listening for UDP");
        loop {
            let res = tokio::select! {
                () = cancel.cancelled() => return,
                r = self.socket.recv_from(&mut buf) => r,
            };
            match res {
                Ok((n, peer)) => match senders.admit(peer.ip(), Instant::now()) {
                    Admit::Yes(id) => {
                        sink.push(id, FrameKind::Datagram, buf[..n].to_vec());
                    }
                    Admit::RateLimited => sink.stats().count_rate_limited(),
                    Admit::Refused => sink.stats().count_refused(),
                },
                Err(e) => {
                    tracing::debug!("udp receive failed: {e}");
                    sink.stats().set_error(format!("udp receive: {e}"));
                    if !wait_or_cancel(Duration::from_millis(10), &cancel).await {
                        return;
                    }
                }
            }
        }
    }
}

struct Sender {
    id: SourceId,
    bucket: TokenBucket,
    last: Instant,
}

/// The senders seen recently, at most `max_senders`.
struct Senders {
    limits: UdpLimits,
    table: HashMap<IpAddr, Sender>,
}

enum Admit<'a> {
    Yes(&'a SourceId),
    RateLimited,
    Refused,
}

impl Senders {
    fn new(limits: UdpLimits) -> Self {
        Senders {
            table: HashMap::with_capacity(limits.max_senders.min(1024)),
            limits,
        }
    }

    fn admit(&mut self, ip: IpAddr, now: Instant) -> Admit<'_> {
        if !self.table.contains_key(&ip) {
            if self.table.len() >= self.limits.max_senders {
                let idle = self.limits.sender_idle;
                self.table
                    .retain(|_, s| now.saturating_duration_since(s.last) < idle);
            }
            if self.table.len() >= self.limits.max_senders {
                return Admit::Refused;
            }
            self.table.insert(
                ip,
                Sender {
                    id: SourceId::new(&format!("udp:{ip}")),
                    bucket: TokenBucket::new(self.limits.rate_per_s, self.limits.rate_burst, now),
                    last: now,
                },
            );
        }
        let Some(s) = self.table.get_mut(&ip) else {
            return Admit::Refused;
        };
        s.last = now;
        if s.bucket.try_take(now) {
            Admit::Yes(&s.id)
        } else {
            Admit::RateLimited
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn senders_are_capped_rate_limited_and_forgotten_when_idle() {
        let limits = UdpLimits {
            max_senders: 2,
            sender_idle: Duration::from_secs(120),
            rate_per_s: 1,
            rate_burst: 2,
        };
        let mut s = Senders::new(limits);
        let t0 = Instant::now();
        let ip = |n: u8| IpAddr::from([10, 0, 0, n]);
        assert!(matches!(s.admit(ip(1), t0), Admit::Yes(id) if id.as_str() == "udp:10.0.0.1"));
        assert!(matches!(s.admit(ip(2), t0), Admit::Yes(_)));
        // A third sender while both are active: refused.
        assert!(matches!(s.admit(ip(3), t0), Admit::Refused));
        // Burst 2, then 1 per second.
        assert!(matches!(s.admit(ip(1), t0), Admit::Yes(_)));
        assert!(matches!(s.admit(ip(1), t0), Admit::RateLimited));
        assert!(matches!(
            s.admit(ip(1), t0 + Duration::from_secs(1)),
            Admit::Yes(_)
        ));
        // 10.0.0.2 has been silent for 120 s: the newcomer takes its place.
        let later = t0 + Duration::from_secs(121);
        assert!(matches!(s.admit(ip(1), later), Admit::Yes(_)));
        assert!(matches!(s.admit(ip(3), later), Admit::Yes(_)));
        assert_eq!(s.table.len(), 2);
    }
}
