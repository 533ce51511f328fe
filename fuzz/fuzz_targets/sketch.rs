//! `cargo +nightly fuzz run sketch`: see `prot2prot_fuzz::sketch` (fuzz/src/lib.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| prot2prot_fuzz::sketch(data));
