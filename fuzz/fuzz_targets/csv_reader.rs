#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| iemd_fuzz::csv_reader(data));
