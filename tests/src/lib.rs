//! Shared helpers of the whole-loop tests (see `tests/tests/`).
