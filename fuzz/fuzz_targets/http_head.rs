//! The hand-written HTTP request-head parsing of `listen` (token, length, upgrade headers):
//! never panics, never claims more bytes than it was given, never keeps a query in the path.
#![no_main]

use evshadow::ingest::source::ws_server::fuzz_request_head;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    for max_headers in [1, 32] {
        if let Some((len, path, _tokens, _upgrade)) = fuzz_request_head(data, max_headers) {
            assert!(len <= data.len());
            assert!(!path.contains('?'));
        }
    }
});
