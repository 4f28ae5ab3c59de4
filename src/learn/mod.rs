//! The Q-learner hierarchy (paper §6, §7.3, §7.4, Fig. 13).

mod error;

pub use error::LearnError;
