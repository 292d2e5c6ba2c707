//! The simulated base: executes moves with slip and noise, keeps the ground truth.
