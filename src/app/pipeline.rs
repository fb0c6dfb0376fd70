//! The synchronous pipeline every mode shares: raw frames → decoders → engine.

use super::reorder::ReorderBuffer;
use crate::ingest::decode::Decoders;
use crate::ingest::dem::Dem;
use crate::ingest::frame::{FrameKind, RawFrame};
use crate::sim::engine::{Engine, EngineCommand, Input, RunSummary};
use crate::sim::sample::Sample;
use crate::sim::snapshot::Snapshot;
use crate::sim::time::Timestamp;

pub struct Pipeline {
    decoders: Decoders,
    /// Samples of batched requests (HTTP push), merged in time order across late batches.
    reorder: ReorderBuffer,
    batch: Vec<Sample>,
    engine: Engine,
    samples: Vec<Sample>,
    frames: u64,
    /// Arrival time of the last frame, with the data time reached after it: live ticks map
    /// the wall clock onto data time through this pair (a phone's or a log's clock may be
    /// far from ours).
    last_arrival: Option<(Timestamp, Timestamp)>,
    /// Terrain tiles (`--dem`): fixes with a position get the terrain elevation there.
    dem: Option<Dem>,
}

impl Pipeline {
    #[must_use]
    pub fn new(decoders: Decoders, engine: Engine) -> Self {
        Pipeline {
            decoders,
            reorder: ReorderBuffer::default(),
            batch: Vec::new(),
            engine,
            samples: Vec::with_capacity(16),
            frames: 0,
            last_arrival: None,
            dem: None,
        }
    }

    /// Looks every fix's position up in these terrain tiles.
    #[must_use]
    pub fn with_dem(mut self, dem: Option<Dem>) -> Self {
        self.dem = dem;
        self
    }

    #[must_use]
    pub fn dem(&self) -> Option<&Dem> {
        self.dem.as_ref()
    }

    /// Decodes one frame and feeds its samples to the engine. Never fails: bad input is counted.
    pub fn push(&mut self, frame: &RawFrame) {
        if frame.kind == FrameKind::Closed {
            // Not data: the decoders emit what they hold of that connection.
            self.decoders.push(frame, &mut self.samples);
            self.feed();
            return;
        }
        self.frames += 1;
        if frame.kind == FrameKind::HttpBody {
            // Requests may arrive out of order (Sensor Logger): a late batch is merged.
            self.decoders.push(frame, &mut self.batch);
            self.reorder.push(&mut self.batch, &mut self.samples);
        } else {
            self.decoders.push(frame, &mut self.samples);
        }
        self.feed();
        if let Some(t) = self.engine.time() {
            self.last_arrival = Some((frame.t_recv, t));
        }
    }

    /// End of input: emits what the decoders still assemble.
    pub fn finish(&mut self) {
        self.reorder.flush(&mut self.samples);
        self.decoders.flush(&mut self.samples);
        self.feed();
    }

    fn feed(&mut self) {
        for mut s in self.samples.drain(..) {
            if let (Some(dem), Sample::Fix(f)) = (self.dem.as_mut(), &mut s)
                && let (Some(lat), Some(lon)) = (f.lat_deg, f.lon_deg)
            {
                f.terrain_elevation_m = dem.elevation_m(lat, lon);
            }
            self.engine.handle(Input::Sample(s));
        }
    }

    /// A live tick at wall-clock `now_wall`: time passes on the data time base.
    pub fn tick(&mut self, now_wall: Timestamp) {
        if let Some((arrival, data)) = self.last_arrival {
            let silent_s = now_wall.seconds_since(arrival);
            if silent_s > 0.0 {
                // A quiet phone's last batch does not wait for the next one.
                self.reorder
                    .release_at(data.plus_secs(silent_s), &mut self.samples);
                self.feed();
                self.engine.handle(Input::Tick(data.plus_secs(silent_s)));
            }
        }
    }

    pub fn command(&mut self, c: EngineCommand) {
        self.engine.handle(Input::Command(c));
    }

    #[must_use]
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    #[must_use]
    pub fn decoders(&self) -> &Decoders {
        &self.decoders
    }

    fn sync_health(&mut self) {
        let stats = self.decoders.stats();
        let h = self.engine.health_mut();
        h.frames = self.frames;
        h.decode_rejected = stats.total.rejected_total();
        h.rejected = h.decode_rejected + h.motion_rejected;
        h.format = stats
            .sources
            .iter()
            .find_map(|s| s.format)
            .or(stats.released_format)
            .map(|f| f.name().to_owned());
        h.sources_evicted = stats.sources_evicted;
        if let Some(e) = &stats.last_error {
            h.last_warning = Some(e.clone());
        }
    }

    pub fn snapshot(&mut self) -> Snapshot {
        self.sync_health();
        self.engine.snapshot()
    }

    pub fn summary(&mut self) -> RunSummary {
        self.sync_health();
        self.engine.summary()
    }
}
