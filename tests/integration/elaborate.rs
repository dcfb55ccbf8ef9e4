//! Integration tests: elaborate.
