//! Writes every fuzz target's seeds (`fuzz_bodies::seeds::all`) to `DIR/<target>/<name>`:
//! `fuzz-seeds DIR [REPO_ROOT]` (the root defaults to the current directory). Used by
//! `scripts/fuzz.sh` as libFuzzer's seed corpus.
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args_os().skip(1);
    let Some(dir) = args.next().map(PathBuf::from) else {
        eprintln!("usage: fuzz-seeds DIR [REPO_ROOT]");
        return ExitCode::from(2);
    };
    let root = args
        .next()
        .map_or_else(|| PathBuf::from("."), PathBuf::from);
    for (target, _) in fuzz_bodies::TARGETS {
        let seeds = fuzz_bodies::seeds::all(&root, target);
        if seeds.is_empty() {
            eprintln!(
                "fuzz-seeds: no seeds for {target} (is {} the repository?)",
                root.display()
            );
            return ExitCode::FAILURE;
        }
        let d = dir.join(target);
        for (name, bytes) in &seeds {
            if let Err(e) =
                std::fs::create_dir_all(&d).and_then(|()| std::fs::write(d.join(name), bytes))
            {
                eprintln!("fuzz-seeds: {}: {e}", d.join(name).display());
                return ExitCode::FAILURE;
            }
        }
        println!("{target}: {} seeds", seeds.len());
    }
    ExitCode::SUCCESS
}
