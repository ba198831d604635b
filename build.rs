//! Records the git commit the program is built from as `SHEETFLOW_GIT_COMMIT` ("unknown" outside
//! a git checkout; "-modified" when tracked files differ from the commit).

use std::process::Command;

fn git(arguments: &[&str]) -> Option<String> {
    let output = Command::new("git").args(arguments).output().ok()?;
    output
        .status
        .success()
        .then(|| String::from_utf8_lossy(&output.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let modified = git(&["status", "--porcelain", "--untracked-files=no"])
        .is_some_and(|status| !status.is_empty());
    let suffix = if modified { "-modified" } else { "" };
    println!("cargo:rustc-env=SHEETFLOW_GIT_COMMIT={commit}{suffix}");
    // A new commit (the reflog), a new index, and any change to what the program is built
    // from: without the sources here a build from an edited tree kept the clean commit's name,
    // for cargo reran this script only when .git changed.
    for path in [
        ".git/HEAD",
        ".git/index",
        ".git/logs/HEAD",
        "src",
        "build.rs",
        "Cargo.toml",
        "Cargo.lock",
    ] {
        if std::path::Path::new(path).exists() {
            println!("cargo:rerun-if-changed={path}");
        }
    }
}
