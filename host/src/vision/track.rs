//! Correspondences of a segment (placeholder, filled below).
