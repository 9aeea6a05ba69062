//! The table reading, error types and progress reporting of the `iemd` command
//! line, as a library so that they can be tested and fuzzed on their own
//! (`fuzz/`); the binary (`src/main.rs`) is the command line itself.

// The README's example runs as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

pub mod error;
pub mod io;
pub mod progress;
