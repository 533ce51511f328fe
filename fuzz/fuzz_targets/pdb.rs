//! `cargo +nightly fuzz run pdb`: see `prot2prot_fuzz::pdb` (fuzz/src/lib.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| prot2prot_fuzz::pdb(data));
