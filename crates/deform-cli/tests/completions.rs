//! `deform completions SHELL` and `deform manpage`: a script per shell that names every
//! subcommand, and man pages that `man` renders (docs/cli.md).
use std::process::Command;

const DEFORM: &str = env!("CARGO_BIN_EXE_deform");

fn stdout_of(args: &[&str]) -> String {
    let out = Command::new(DEFORM).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "deform {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The subcommand paths, from deform's own help texts (`echo`, `scene check`).
fn subcommands() -> Vec<Vec<String>> {
    let all = test_support::help::every_help(DEFORM, "deform");
    let paths: Vec<Vec<String>> = all
        .into_iter()
        .map(|(p, _)| p)
        .filter(|p| !p.is_empty())
        .collect();
    assert!(paths.len() > 15, "{paths:?}");
    paths
}

#[test]
fn every_shell_s_script_names_every_subcommand() {
    let subs = subcommands();
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let script = stdout_of(&["completions", shell]);
        for path in &subs {
            let last = path.last().unwrap();
            assert!(
                script.contains(last.as_str()),
                "the {shell} script does not name `{}`",
                path.join(" ")
            );
        }
        assert!(script.contains("--scene-name"), "{shell}: flags too");
    }
    // the bash script is valid bash and registers the completion
    let dir = std::env::temp_dir().join(format!("deform-completions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("deform.bash");
    std::fs::write(&file, stdout_of(&["completions", "bash"])).unwrap();
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!("source {} && complete -p deform", file.display()))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("deform"));
    let _ = std::fs::remove_dir_all(&dir);
    // an unknown shell is a usage error with the possible values
    let out = Command::new(DEFORM)
        .args(["completions", "tcsh"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("possible values"));
}

/// `man -l` renders a page to text; where `man` is missing, the roff must at least have its
/// title and sections.
fn rendered(page: &std::path::Path) -> Option<String> {
    let out = Command::new("man")
        .arg("-l")
        .arg(page)
        .env("MANPAGER", "cat")
        .env("MANWIDTH", "100")
        .env("LC_ALL", "C")
        .output()
        .ok()?;
    assert!(
        out.status.success(),
        "man -l {}: {}",
        page.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn the_man_pages_render_with_man() {
    let page = stdout_of(&["manpage"]);
    assert!(
        page.starts_with(".ie") || page.contains(".TH deform 1"),
        "{}",
        &page[..page.len().min(300)]
    );
    let dir = std::env::temp_dir().join(format!("deform-man-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(DEFORM)
        .args(["manpage", "--out-dir"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for path in subcommands() {
        let name = format!("deform-{}.1", path.join("-"));
        let file = dir.join(&name);
        let roff = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            roff.contains(".SH NAME") && roff.contains(".SH SYNOPSIS"),
            "{name}"
        );
        if let Some(text) = rendered(&file) {
            assert!(
                text.contains("NAME") && text.contains("SYNOPSIS"),
                "{name}: {text}"
            );
            assert!(!text.contains("\\["), "{name}: a rustdoc escape: {text}");
        }
    }
    let top = rendered(&dir.join("deform.1"));
    if let Some(text) = top {
        for sub in ["echo", "record", "scene", "completions", "manpage"] {
            assert!(text.contains(sub), "deform.1 does not list {sub}: {text}");
        }
        assert!(text.contains("--verbose"), "{text}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
