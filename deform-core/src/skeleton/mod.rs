//! The beam skeleton of one contact region (beam-skeleton.md §3.5-3.7).
pub mod distribute;
