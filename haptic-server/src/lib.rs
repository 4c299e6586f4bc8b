//! # haptic-server
//!
//! The hard-real-time half of the system: device abstraction and drivers, the servo loop,
//! the force limiter, and publishing over shared memory. (Filled by issue 4.)
