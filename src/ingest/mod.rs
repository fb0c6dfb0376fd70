//! The I/O edge: raw frames from transports, decoders into [`crate::sim::sample::Sample`]s,
//! and the recorder.

pub mod decode;
pub mod dem;
pub mod frame;
pub mod record;
pub mod source;
