//! Headless snapshot lines on a writer of their own, so a slow reader never stalls the
//! pipeline.
//!
//! Standard output may be a pipe read slowly (`| jq`, `| tee` on a slow disk) or only at the
//! end. Lines go through a small bounded queue to a writer thread; when the queue is full the
//! newest line is dropped and counted ([`SnapshotLines::dropped`], in the summary). A line's
//! events are logged either way. At the end, [`SnapshotLines::finish`] waits until the queued
//! lines are written, so the summary printed after them comes last.

use std::io::Write;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError};
use std::sync::{Arc, Mutex};

/// Lines waiting for a slow reader: a few seconds of data time, not a backlog.
pub const LINE_QUEUE: usize = 16;

pub struct SnapshotLines {
    tx: Option<SyncSender<String>>,
    dropped: Arc<AtomicU64>,
    error: Arc<Mutex<Option<std::io::Error>>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl SnapshotLines {
    /// Starts the writer thread on `out`.
    pub fn spawn(mut out: Box<dyn Write + Send>) -> std::io::Result<Self> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<String>(LINE_QUEUE);
        let error = Arc::new(Mutex::new(None));
        let err = Arc::clone(&error);
        let thread = std::thread::Builder::new()
            .name("evshadow-lines".into())
            .spawn(move || {
                for line in rx {
                    if let Err(e) = out
                        .write_all(line.as_bytes())
                        .and_then(|()| out.write_all(b"\n"))
                        .and_then(|()| out.flush())
                    {
                        *err.lock()
                            .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(e);
                        return;
                    }
                }
            })?;
        Ok(SnapshotLines {
            tx: Some(tx),
            dropped: Arc::new(AtomicU64::new(0)),
            error,
            thread: Some(thread),
        })
    }

    /// Queues a line (without its line end); never waits. `false`: dropped (queue full).
    pub fn offer(&self, line: String) -> bool {
        let Some(tx) = &self.tx else { return false };
        match tx.try_send(line) {
            Ok(()) => true,
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                let n = self.dropped.fetch_add(1, Ordering::Relaxed) + 1;
                if n.is_power_of_two() {
                    tracing::warn!(
                        dropped = n,
                        "standard output is read slowly: snapshot lines dropped"
                    );
                }
                false
            }
        }
    }

    /// Lines dropped so far.
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// The write error that stopped the writer (a closed pipe), taken once.
    pub fn take_error(&self) -> Option<std::io::Error> {
        self.error
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .take()
    }

    /// Closes the queue and waits until the queued lines are written (blocking: call it from a
    /// blocking context). Returns the write error, if any.
    pub fn finish(mut self) -> std::io::Result<u64> {
        drop(self.tx.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        match self.take_error() {
            Some(e) => Err(e),
            None => Ok(self.dropped()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that blocks until the gate opens, then keeps every byte.
    #[derive(Clone)]
    struct Gated {
        gate: Arc<(Mutex<bool>, std::sync::Condvar)>,
        out: Arc<Mutex<Vec<u8>>>,
    }

    impl Write for Gated {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            let (open, cv) = &*self.gate;
            let mut g = open.lock().unwrap();
            while !*g {
                g = cv.wait(g).unwrap();
            }
            self.out.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_blocked_reader_drops_lines_and_never_blocks_the_caller() {
        let w = Gated {
            gate: Arc::new((Mutex::new(false), std::sync::Condvar::new())),
            out: Arc::new(Mutex::new(Vec::new())),
        };
        let lines = SnapshotLines::spawn(Box::new(w.clone())).unwrap();
        // The writer thread holds at most one line while blocked, the queue LINE_QUEUE more.
        let offered = 1000;
        let taken = (0..offered).filter(|i| lines.offer(format!("{i}"))).count();
        assert!(taken <= LINE_QUEUE + 1, "{taken}");
        assert_eq!(lines.dropped(), (offered - taken) as u64);
        *w.gate.0.lock().unwrap() = true;
        w.gate.1.notify_all();
        assert_eq!(lines.finish().unwrap(), (offered - taken) as u64);
        let text = String::from_utf8(w.out.lock().unwrap().clone()).unwrap();
        // What was taken is written, whole lines, in order.
        let written: Vec<usize> = text.lines().map(|l| l.parse().unwrap()).collect();
        assert_eq!(written.len(), taken);
        assert!(written.is_sorted());
    }

    #[test]
    fn a_closed_pipe_is_reported() {
        struct Broken;
        impl Write for Broken {
            fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
                Err(std::io::ErrorKind::BrokenPipe.into())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let lines = SnapshotLines::spawn(Box::new(Broken)).unwrap();
        lines.offer("x".into());
        let e = lines.finish().unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::BrokenPipe);
    }
}
