//! The unified camera model (SPEC 2).
