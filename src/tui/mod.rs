//! The live dashboard: one column per simulated vehicle, charts, a detail view, keys.
//!
//! The lead calls [`run`] on the main task with a terminal (a [`TerminalGuard`] in the binary, a
//! `TestBackend` in tests), the crossterm event stream, the pipeline's snapshot channel and a
//! command channel back to the pipeline. Keys go through [`keymap::map`] and
//! [`UiState::apply`]; drawing is [`render::render`].

pub mod format;
pub mod keymap;
pub mod link;
pub mod render;
pub mod state;
pub mod terminal;
pub mod testing;
pub mod theme;
pub mod widgets;

use std::io;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context as _;
use crossterm::event::Event;
use futures_util::{Stream, StreamExt as _};
use ratatui::Terminal;
use ratatui::backend::Backend;
use tokio::sync::{mpsc, watch};
use tokio::time::{Instant, MissedTickBehavior};
use tokio_util::sync::CancellationToken;

use link::Freshness;
pub use state::{Action, Command, UiOptions, UiState, View};
pub use terminal::TerminalGuard;

use crate::sim::snapshot::Snapshot;

/// Redraw at most this often. GNSS arrives at 1–10 Hz; 10 frames/s follows it without
/// spending a shared laptop core on redraws.
pub const RENDER_PERIOD: Duration = Duration::from_millis(100);
/// Without new data the screen is still redrawn this often: the fix age counts up, a silent
/// source turns STALE, notices expire.
pub const HEARTBEAT: Duration = Duration::from_millis(500);

/// Run the dashboard until `q`, the end of the event stream, or `cancel`.
///
/// Snapshots mark the view dirty (unless frozen); the render interval draws only when dirty.
/// Keys that affect the simulation become [`Command`]s, sent with `try_send` so a busy pipeline
/// never blocks the UI (a full queue shows a notice). On `q` the loop sends [`Command::Quit`] and
/// returns `Ok`; the caller then cancels the other tasks. A closed snapshot channel is shown as a
/// notice, not an error: the last snapshot stays on screen. An error reading terminal events or
/// drawing is returned.
pub async fn run<B, E>(
    terminal: &mut Terminal<B>,
    events: E,
    mut snapshots: watch::Receiver<Arc<Snapshot>>,
    commands: mpsc::Sender<Command>,
    cancel: CancellationToken,
    opts: UiOptions,
) -> anyhow::Result<()>
where
    B: Backend,
    B::Error: Send + Sync + 'static,
    E: Stream<Item = io::Result<Event>>,
{
    let mut events = std::pin::pin!(events);
    let mut ui = UiState::new(&opts);
    let mut snap = snapshots.borrow_and_update().clone();
    // The newest snapshot, taken in even while frozen: freshness is about the link, not the view.
    let mut latest = Arc::clone(&snap);
    let mut fresh = Freshness::default();
    fresh.observe(&latest, Instant::now());
    ui.observe(&snap);
    let mut render = tokio::time::interval(RENDER_PERIOD);
    render.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let mut snapshots_open = true;
    // First frame at once, before any input is read.
    let mut last_draw = draw(terminal, &mut ui, &snap, &latest, &fresh)?;
    let mut dirty = false;

    loop {
        tokio::select! {
            biased;
            () = cancel.cancelled() => return Ok(()),
            event = events.next() => {
                let event = match event {
                    None => return Ok(()),
                    Some(e) => e.context("reading terminal events")?,
                };
                match event {
                    Event::Key(key) => {
                        // A key acts on the newest data: a snapshot that arrived together with
                        // the key is taken in first (the select prefers input).
                        if snapshots_open && snapshots.has_changed().unwrap_or(false) {
                            latest = snapshots.borrow_and_update().clone();
                            fresh.observe(&latest, Instant::now());
                            if !ui.frozen {
                                snap = Arc::clone(&latest);
                                ui.observe(&snap);
                            }
                        }
                        let Some(action) = keymap::map(key, &ui) else { continue };
                        let was_frozen = ui.frozen;
                        if let Some(cmd) = ui.apply(action) {
                            send(&commands, cmd, &mut ui);
                        }
                        if ui.quit {
                            return Ok(());
                        }
                        if was_frozen && !ui.frozen {
                            // unfreezing shows the newest snapshot at once
                            snap = Arc::clone(&latest);
                            ui.observe(&snap);
                        }
                        dirty = true;
                    }
                    Event::Resize(..) => dirty = true,
                    _ => {}
                }
            }
            _ = render.tick() => {
                // Ages count up and notices expire without new data: redraw now and then.
                if dirty || last_draw.elapsed() >= HEARTBEAT {
                    last_draw = draw(terminal, &mut ui, &snap, &latest, &fresh)?;
                    dirty = false;
                }
            }
            changed = snapshots.changed(), if snapshots_open => {
                if changed.is_ok() {
                    // Mark it seen either way; while frozen the view keeps its snapshot.
                    latest = snapshots.borrow_and_update().clone();
                    fresh.observe(&latest, Instant::now());
                    if !ui.frozen {
                        snap = Arc::clone(&latest);
                        ui.observe(&snap);
                        dirty = true;
                    }
                } else {
                    snapshots_open = false;
                    ui.set_notice("pipeline stopped: showing the last data");
                    dirty = true;
                }
            }
        }
    }
}

/// Brings the view state up to `now` (link freshness, notice expiry) and draws one frame.
fn draw<B>(
    terminal: &mut Terminal<B>,
    ui: &mut UiState,
    snap: &Snapshot,
    latest: &Snapshot,
    fresh: &Freshness,
) -> anyhow::Result<Instant>
where
    B: Backend,
    B::Error: Send + Sync + 'static,
{
    let now = Instant::now();
    ui.expire_notice(now);
    ui.link = Some(fresh.view(latest, ui.replay, now));
    let area = terminal
        .draw(|f| render::render(f, ui, snap))
        .context("drawing the dashboard")?
        .area;
    ui.visible = render::visible_vehicles(area, ui, snap.vehicles.len());
    Ok(now)
}

/// Hand a command to the pipeline without waiting; failures become a notice.
fn send(commands: &mpsc::Sender<Command>, cmd: Command, ui: &mut UiState) {
    match commands.try_send(cmd) {
        Ok(()) => {}
        Err(mpsc::error::TrySendError::Full(c)) => {
            ui.set_notice(format!("pipeline busy, dropped {c:?}"));
        }
        Err(mpsc::error::TrySendError::Closed(_)) => {
            ui.set_notice("pipeline stopped: command not sent");
        }
    }
}
