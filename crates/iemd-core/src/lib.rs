//! `iemd_core`: denoising of MEMS gyroscope signals by Interval Empirical Mode
//! Decomposition (Liu et al., Mathematical Problems in Engineering 2020,
//! 3019152).
//!
//! One module per pipeline stage; data flows one way:
//! [`emd`] (decompose) -> screen -> model -> filter -> reconstruct.

// `!(x > 0.0)` is how the numerical code says "not positive, or NaN": the
// negation is what treats NaN as failing, which `x <= 0.0` would not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops mirror the formulas (G[i][j], phi[k]) in the linear algebra.
#![allow(clippy::needless_range_loop)]

// The README's example runs as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

pub mod allan;
pub mod config;
pub mod denoise;
pub mod emd;
pub mod error;
pub mod fft;
pub mod gaps;
pub mod ins;
pub mod kalman;
pub mod model;
pub mod noise;
pub mod noise_model;
pub mod parallel;
pub mod screen;
pub mod simulate;
pub mod stream;

pub use allan::{
    AllanDeviation, NoiseCoefficients, NoiseReport, SlopeReadings, TauSet, noise_coefficients,
    oadev,
};
pub use config::{
    Config, DenoiseConfig, EmdConfig, RefitMode, Scheme, ScreenConfig, StopRule, StreamConfig,
};
pub use denoise::{
    Denoised, Report, denoise, denoise_axes, denoise_axes_with, denoise_with, low_memory,
};
pub use emd::{
    Decomposition, DecompositionStop, ImfDiagnostics, SiftStop, decompose, decompose_axes,
};
pub use error::Error;
pub use simulate::{
    AccelErrorModel, GyroErrorModel, NavTruth, Preset, Profile, SimOutput, Simulation, preset,
    simulate,
};
pub use stream::Stream;
