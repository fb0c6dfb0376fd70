//! The phone page's Geolocation messages.
#![no_main]

mod common;

use evshadow::ingest::frame::FrameKind;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| common::decode_after(b"{\"coords\":", FrameKind::WsText, data));
