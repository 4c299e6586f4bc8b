//! `deform schema COMMAND`: the JSON Schema of a command's `--json` output, from the very
//! types that print it (schemars), so the two cannot disagree.
use anyhow::Result;

use crate::cli::{SchemaArgs, SchemaOf};

/// The schema of `of`'s output as pretty JSON.
pub fn schema_json(of: SchemaOf) -> Result<String> {
    let schema = match of {
        SchemaOf::Beam => schemars::schema_for!(super::beam::BeamReport),
        SchemaOf::Topics => schemars::schema_for!(Vec<super::topics::Row>),
        SchemaOf::Stats => schemars::schema_for!(super::stats::Report),
        SchemaOf::Record => schemars::schema_for!(super::record::RecordSummary),
        SchemaOf::Replay => schemars::schema_for!(super::replay::ReplaySummary),
        SchemaOf::Info => schemars::schema_for!(super::info::InfoReport),
    };
    Ok(serde_json::to_string_pretty(&schema)?)
}

/// Prints the schema.
pub fn run(args: &SchemaArgs) -> Result<()> {
    println!("{}", schema_json(args.command)?);
    Ok(())
}
