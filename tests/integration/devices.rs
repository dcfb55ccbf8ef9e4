//! Integration tests: devices.
