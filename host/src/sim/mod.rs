//! The closed-loop simulator.
