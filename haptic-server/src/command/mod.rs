//! One module per subcommand.
pub mod baseline;
pub mod check;
pub mod launch;
pub mod run;
