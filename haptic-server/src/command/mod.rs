//! One module per subcommand.
pub mod baseline;
pub mod launch;
pub mod run;
