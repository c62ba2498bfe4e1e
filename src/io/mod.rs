//! Files exchanged with the external programs and written for post-processing.
//!
//! - [`foam`]: OpenFOAM field files (ASCII and binary), read and written.

pub mod foam;
