//! Post-processing shared by every backend: the sealing metrics (defined once, here), the
//! time series of a run, and figures.

pub mod compare;
pub mod contacts;
pub mod plots;
pub mod sealing;
pub mod sizing;
pub mod style;
pub mod timeseries;
