//! The elasticity kernel (work in progress; see issue 2).
pub mod curved;
pub mod straight;
