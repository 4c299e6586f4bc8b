//! Helpers for the system tests: locating the workspace's built binaries.
