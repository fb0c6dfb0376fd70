//! Helpers shared by the integration tests. Each test binary uses only some of them.
#![allow(dead_code)] // reason: every `tests/*.rs` compiles this module and uses a subset

pub mod altitude_noise;
pub mod fleet;
pub mod live;
pub mod nmea_stream;
pub mod real;
pub mod streams;
