//! A small reorder buffer for batched sources (Sensor Logger's HTTP push): requests may
//! arrive out of order, so a late batch's samples would be older than what the engine already
//! has, and be rejected as time going backwards. Samples of such frames are held for
//! [`REORDER_WINDOW_US`] of data time and released in time order, so a batch up to that late
//! is merged, not dropped. Pure and deterministic: time comes from the samples.

use crate::sim::sample::Sample;
use crate::sim::time::Timestamp;

/// How late a batch may be and still be merged. Sensor Logger pushes every 1–5 s by default;
/// two requests swapped on a busy network are a push period apart.
pub const REORDER_WINDOW_US: i64 = 5_000_000;

#[derive(Debug, Default)]
pub struct ReorderBuffer {
    /// Held samples, sorted by time (stable: equal times keep arrival order).
    held: Vec<Sample>,
    /// The newest sample time seen.
    newest_us: Option<i64>,
}

impl ReorderBuffer {
    /// Takes a batch's samples; appends to `out` those older than the window, in time order.
    pub fn push(&mut self, batch: &mut Vec<Sample>, out: &mut Vec<Sample>) {
        for s in batch.drain(..) {
            let t = s.time().micros();
            self.newest_us = Some(self.newest_us.map_or(t, |n| n.max(t)));
            let at = self.held.partition_point(|h| h.time().micros() <= t);
            self.held.insert(at, s);
        }
        if let Some(newest) = self.newest_us {
            self.release_until(newest - REORDER_WINDOW_US, out);
        }
    }

    /// Releases what is older than the window at data time `now` (live ticks: the phone went
    /// quiet, its last samples should not wait for the next batch).
    pub fn release_at(&mut self, now: Timestamp, out: &mut Vec<Sample>) {
        self.release_until(now.micros() - REORDER_WINDOW_US, out);
    }

    /// Releases everything (end of input).
    pub fn flush(&mut self, out: &mut Vec<Sample>) {
        out.append(&mut self.held);
    }

    fn release_until(&mut self, until_us: i64, out: &mut Vec<Sample>) {
        let n = self.held.partition_point(|h| h.time().micros() <= until_us);
        out.extend(self.held.drain(..n));
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.held.is_empty()
    }
}
