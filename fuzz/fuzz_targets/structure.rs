//! `cargo +nightly fuzz run structure`: see `prot2prot_fuzz::structure` (fuzz/src/lib.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| prot2prot_fuzz::structure(data));
