//! `cargo +nightly fuzz run mmcif`: see `prot2prot_fuzz::mmcif` (fuzz/src/lib.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| prot2prot_fuzz::mmcif(data));
