//! `deform convert IN OUT`: any recording (the earlier bincode format, or MCAP) rewritten as
//! MCAP, entry for entry: receive times, headers and payloads bit for bit.
use anyhow::{Context, Result};
use shm_protocol::record::{McapRecordWriter, McapWriteOptions};

use super::InputError;
use super::recording::Recording;
use crate::cli::ConvertArgs;

pub fn run(args: &ConvertArgs) -> Result<()> {
    if args.input == args.output {
        return Err(InputError(format!(
            "convert {} onto itself would destroy it; give another output file",
            args.input.display()
        ))
        .into());
    }
    let mut r = Recording::open(&args.input)?;
    let from = r.reader().format().as_str();
    let header = r.header().clone();
    let mut w = McapRecordWriter::create(
        &args.output,
        &header,
        McapWriteOptions {
            json_twins: !args.no_json,
            compress: true,
        },
    )
    .with_context(|| format!("creating {}", args.output.display()))?;
    let mut n = 0u64;
    while let Some(e) = r.next()? {
        w.write(&e)?;
        n += 1;
    }
    r.report("convert");
    drop(w.finish()?);
    let size = |p: &std::path::Path| std::fs::metadata(p).map_or(0, |m| m.len());
    println!(
        "converted {n} entries: {} ({from}, {} bytes) -> {} (mcap, {} bytes)",
        args.input.display(),
        size(&args.input),
        args.output.display(),
        size(&args.output)
    );
    Ok(())
}
