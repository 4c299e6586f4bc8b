//! Straight cantilever (in progress).
