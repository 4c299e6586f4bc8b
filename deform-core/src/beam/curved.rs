//! Circular cantilever (in progress).
