//! `deform completions SHELL` (clap_complete) and `deform manpage` (clap_mangen): both from
//! the clap definition, so they cannot drift from `--help`.
use std::io::Write;

use anyhow::{Context, Result};
use clap::CommandFactory;

use super::InputError;
use crate::cli::{Cli, CompletionsArgs, ManpageArgs};

/// Prints the completion script of `args.shell` on stdout.
pub fn completions(args: &CompletionsArgs) -> Result<()> {
    let mut cmd = Cli::command();
    let mut out = Vec::new();
    clap_complete::generate(args.shell, &mut cmd, "deform", &mut out);
    std::io::stdout()
        .write_all(&out)
        .context("writing the completion script to stdout")
}

/// Every command path below `cmd` (itself first), each with its own `Command`, named as the
/// man pages are: `deform`, `deform-echo`, `deform-scene-check`.
fn pages(cmd: &clap::Command, name: &str, out: &mut Vec<(String, clap::Command)>) {
    out.push((name.to_string(), cmd.clone()));
    for sub in cmd.get_subcommands() {
        if sub.get_name() == "help" {
            continue;
        }
        pages(sub, &format!("{name}-{}", sub.get_name()), out);
    }
}

fn render(cmd: clap::Command, title: &str) -> Result<Vec<u8>> {
    let mut buf = Vec::new();
    clap_mangen::Man::new(cmd)
        .title(title)
        .render(&mut buf)
        .context("rendering the man page")?;
    Ok(buf)
}

/// Prints deform.1 on stdout, or writes every page into `args.out_dir`.
pub fn manpage(args: &ManpageArgs) -> Result<()> {
    let mut cmd = Cli::command();
    cmd.build();
    let Some(dir) = &args.out_dir else {
        let page = render(cmd, "deform")?;
        return std::io::stdout()
            .write_all(&page)
            .context("writing the man page to stdout");
    };
    std::fs::create_dir_all(dir).map_err(|e| InputError(format!("{}: {e}", dir.display())))?;
    let mut all = Vec::new();
    pages(&cmd, "deform", &mut all);
    for (name, page) in all {
        let path = dir.join(format!("{name}.1"));
        std::fs::write(&path, render(page, &name)?)
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("deform: wrote {}", path.display());
    }
    Ok(())
}
