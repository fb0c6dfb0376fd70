//! The recorder and the intake in front of it: every accepted frame reaches the recorder
//! before any queue that a slow consumer can fill.
//!
//! ```text
//! sources ──▶ mpsc(bounded) ──▶ intake task ──try_send──▶ recorder thread (BufWriter, file)
//!                                  (never waits) └─try_send──▶ pipeline task (decode → engine)
//! ```
//! The intake only moves frames, so its queue never fills behind a slow consumer. The
//! recorder runs on its own thread: a stalled disk blocks that thread only; its queue then
//! fills, and the frames it could not take are counted as lost, shown and logged. The pipeline
//! queue fills only if the simulation itself cannot keep up (it never waits on an output):
//! those frames are still recorded, and counted as dropped for the simulation.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::mpsc;
use tokio_util::sync::CancellationToken;

use crate::ingest::frame::{FrameKind, RawFrame};
use crate::ingest::record::{RecordWriter, create_recording};
use crate::ingest::source::{Clock, SystemClock};

/// The recorder flushes at least this often (a kill -9 loses at most this much).
pub const FLUSH_PERIOD: Duration = Duration::from_secs(1);
/// Frames queued for the recorder: 80 s of a 100 Hz phone while the disk stalls.
pub const RECORD_QUEUE: usize = 8192;

/// Where recordings go.
#[derive(Clone, Debug)]
pub struct RecordTarget {
    pub dir: PathBuf,
    /// A file name inside `dir` (never a path outside it); `None`: `<date-time>.jsonl`.
    pub name: Option<String>,
    /// Start recording at once (the dashboard's `r` toggles it).
    pub start: bool,
}

/// Status shared by the recorder with the pipeline (for the dashboard and the summary).
#[derive(Clone, Debug, Default)]
pub struct RecorderStatus {
    pub path: Option<PathBuf>,
    /// Frames written.
    pub frames: u64,
    /// Frames not written while recording was on (recorder queue full, or the file failed).
    pub lost: u64,
    pub error: Option<String>,
}

pub type SharedRecorder = Arc<Mutex<RecorderStatus>>;

pub(crate) fn lock(s: &SharedRecorder) -> std::sync::MutexGuard<'_, RecorderStatus> {
    // A poisoned lock only means a panicking writer: the status is still readable.
    s.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The pipeline's handle on the recorder: recording on/off and its status.
#[derive(Clone, Debug)]
pub struct RecorderControl {
    pub toggle: std::sync::mpsc::Sender<bool>,
    pub status: SharedRecorder,
}

/// The recorder's input side, held by the intake.
pub struct RecorderInput {
    frames: SyncSender<RawFrame>,
    status: SharedRecorder,
}

/// Starts the recorder thread. `done` fires when it has written its last frame and flushed.
pub fn spawn_recorder(
    target: RecordTarget,
) -> std::io::Result<(
    RecorderInput,
    RecorderControl,
    tokio::sync::oneshot::Receiver<()>,
)> {
    let (tx, rx) = std::sync::mpsc::sync_channel(RECORD_QUEUE);
    let (toggle_tx, toggle_rx) = std::sync::mpsc::channel();
    let (done_tx, done_rx) = tokio::sync::oneshot::channel();
    let status: SharedRecorder = Arc::new(Mutex::new(RecorderStatus::default()));
    let st = Arc::clone(&status);
    std::thread::Builder::new()
        .name("evshadow-recorder".into())
        .spawn(move || {
            record_until_closed(&rx, &toggle_rx, &target, &st);
            let _ = done_tx.send(());
        })?;
    Ok((
        RecorderInput {
            frames: tx,
            status: Arc::clone(&status),
        },
        RecorderControl {
            toggle: toggle_tx,
            status,
        },
        done_rx,
    ))
}

/// Writes frames until every sender is gone, toggled by `control`; flushes every
/// [`FLUSH_PERIOD`] and at the end.
fn record_until_closed(
    frames: &Receiver<RawFrame>,
    control: &Receiver<bool>,
    target: &RecordTarget,
    status: &SharedRecorder,
) {
    let open = || -> Option<RecordWriter<std::fs::File>> {
        match create_recording(&target.dir, target.name.as_deref(), SystemClock.now()) {
            Ok((path, w)) => {
                tracing::info!(path = %path.display(), "recording");
                let mut s = lock(status);
                s.path = Some(path);
                s.error = None;
                Some(w)
            }
            Err(e) => {
                tracing::warn!(error = %e, dir = %target.dir.display(), "cannot record");
                lock(status).error =
                    Some(format!("cannot record in {}: {e}", target.dir.display()));
                None
            }
        }
    };
    let mut writer = if target.start { open() } else { None };
    // The file failed (disk full, folder gone): frames from then on are lost, and counted.
    let mut failed = false;
    let mut next_flush = Instant::now() + FLUSH_PERIOD;
    loop {
        let wait = next_flush.saturating_duration_since(Instant::now());
        let frame = match frames.recv_timeout(wait) {
            Ok(f) => Some(f),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => break,
        };
        while let Ok(on) = control.try_recv() {
            if on && writer.is_none() {
                writer = open();
                failed = false;
            } else if !on {
                if let Some(mut w) = writer.take() {
                    finish_writer(&mut w, status);
                }
                lock(status).path = None;
            }
        }
        if let Some(frame) = frame {
            if let Some(w) = writer.as_mut() {
                if let Err(e) = w.write(&frame) {
                    // Disk full, folder gone: say so, stop writing, keep the dashboard running.
                    recording_failed(status, &e);
                    lock(status).lost += 1;
                    writer = None;
                    failed = true;
                } else if frame.kind != FrameKind::Closed {
                    // A connection's end is written (replay needs it) but is not a frame.
                    lock(status).frames += 1;
                }
            } else if failed {
                lock(status).lost += 1;
            }
        }
        if Instant::now() >= next_flush {
            next_flush = Instant::now() + FLUSH_PERIOD;
            if let Some(w) = writer.as_mut()
                && let Err(e) = w.flush()
            {
                recording_failed(status, &e);
                writer = None;
                failed = true;
            }
        }
    }
    if let Some(mut w) = writer {
        finish_writer(&mut w, status);
    }
}

/// The recording stopped on an I/O error: no longer "being written", and the warning names it.
fn recording_failed(status: &SharedRecorder, e: &std::io::Error) {
    let mut s = lock(status);
    let path = s
        .path
        .take()
        .map_or_else(String::new, |p| format!(" {}", p.display()));
    tracing::warn!(error = %e, "recording{path} stopped");
    s.error = Some(format!("recording{path} stopped: {e}"));
}

fn finish_writer(w: &mut RecordWriter<std::fs::File>, status: &SharedRecorder) {
    if let Err(e) = w.flush() {
        lock(status).error = Some(format!("recording: final flush failed: {e}"));
    }
}

/// Moves every frame from the sources to the recorder, then to the pipeline, until
/// `cancel`; then takes what is still queued. Never waits on either: a full recorder queue
/// counts the frame as lost for the recording, a full pipeline queue as dropped for the
/// simulation (`sim_dropped`).
pub async fn intake_task(
    mut frames: mpsc::Receiver<RawFrame>,
    recorder: Option<RecorderInput>,
    sim: mpsc::Sender<RawFrame>,
    sim_dropped: Arc<AtomicU64>,
    cancel: CancellationToken,
) {
    let forward = |frame: RawFrame| {
        if let Some(r) = &recorder {
            match r.frames.try_send(frame.clone()) {
                Ok(()) => {}
                Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                    let n = {
                        let mut s = lock(&r.status);
                        s.lost += 1;
                        if s.error.is_none() {
                            s.error =
                                Some("recording falls behind (disk slow?): frames lost".into());
                        }
                        s.lost
                    };
                    if n.is_power_of_two() {
                        tracing::warn!(lost = n, "the recorder cannot keep up: frames lost");
                    }
                }
            }
        }
        if sim.try_send(frame).is_err() {
            let n = sim_dropped.fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_power_of_two() {
                tracing::warn!(
                    dropped = n,
                    "the simulation cannot keep up: frames recorded, not simulated"
                );
            }
        }
    };
    loop {
        tokio::select! {
            () = cancel.cancelled() => break,
            f = frames.recv() => match f {
                Some(frame) => forward(frame),
                None => break,
            },
        }
    }
    // Sources stop on the same cancel; what they queued before is still forwarded.
    while let Ok(frame) = frames.try_recv() {
        forward(frame);
    }
}
