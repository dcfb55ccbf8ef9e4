//! Integration tests: arterial.
