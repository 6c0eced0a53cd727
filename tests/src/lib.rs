//! Shared helpers for the statistical validation tests.
