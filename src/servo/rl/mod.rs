//! The reinforcement-learning servos (paper §6.1, §7.3): the Q-learners
//! of x/y and θ ([`reinforce`]) and of the six-DOF cascade
//! ([`reinforce_cascade`]), the arm as the learners' task, and the saving
//! of their tables.

mod arm_task;
pub mod reinforce;
pub mod reinforce_cascade;
mod saved_learners;
