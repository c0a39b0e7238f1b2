//! Per-frame front end (placeholder).
