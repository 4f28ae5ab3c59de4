//! The B-spline fuzzy controller (paper §7.1, §7.2).

mod error;

pub use error::FuzzyError;
