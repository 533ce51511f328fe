//! `cargo +nightly fuzz run options`: see `prot2prot_fuzz::options` (fuzz/src/lib.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| prot2prot_fuzz::options(data));
