//! A run directory that protects its contents: one writer at a time, no silent overwrite.
//!
//! - A run takes `DIR/.sheetflow.lock` before it writes anything. The lock holds the process id,
//!   the process's start time (field 22 of `/proc/PID/stat`, so a reused id is told apart) and
//!   the command line. A second writer is refused with the holder named; a lock whose process
//!   is gone (a run killed by SIGKILL or a power cut) is taken over, and the run says so.
//! - A fresh run into a directory that holds another run's outputs is refused with what is
//!   there, unless it is told to `--overwrite` (which removes those outputs first) or to
//!   continue the run (`--restart`).
//! - Temporary files that a killed run left behind (`.NAME.PID.tmp`, see
//!   [`super::temporary_path`]) are removed once the lock is held.

use std::path::{Path, PathBuf};

/// The files and folders a run writes into its directory, as `--overwrite` removes them.
pub const RUN_OUTPUTS: [&str; 19] = [
    "case.toml",
    "provenance.toml",
    "series.csv",
    "profiles.nc",
    "summary.md",
    "summary.json",
    "periods.csv",
    "phase_averages.nc",
    "phase_lags.csv",
    "particles_final.csv",
    "settled_bed.csv",
    "validation.json",
    "validation.md",
    "variants.json",
    "vtk",
    "checkpoint",
    "plots",
    "figures",
    ".sheetflow-write-test",
];

/// The outputs of a run that mark a directory as holding one.
const RUN_MARKERS: [&str; 5] = [
    "case.toml",
    "series.csv",
    "summary.json",
    "provenance.toml",
    "checkpoint",
];

/// The lock file of a run directory.
pub fn lock_path(directory: &Path) -> PathBuf {
    directory.join(".sheetflow.lock")
}

/// The outputs of an earlier run in `directory` (empty when it holds none).
pub fn earlier_run(directory: &Path) -> Vec<String> {
    RUN_MARKERS
        .iter()
        .filter(|name| directory.join(name).exists())
        .map(|name| name.to_string())
        .collect()
}

/// Remove the outputs of an earlier run from `directory` ([`RUN_OUTPUTS`]; other files stay).
pub fn clear_earlier_run(directory: &Path) -> Result<(), String> {
    for name in RUN_OUTPUTS {
        let path = directory.join(name);
        let removed = if path.is_dir() {
            std::fs::remove_dir_all(&path)
        } else if path.exists() {
            std::fs::remove_file(&path)
        } else {
            Ok(())
        };
        removed.map_err(|error| format!("cannot remove {}: {error}", path.display()))?;
    }
    Ok(())
}

/// Refuse a fresh run into `directory` when it holds an earlier run, unless `overwrite`, in
/// which case that run's outputs are removed. Call it with the lock held.
pub fn claim_for_fresh_run(directory: &Path, overwrite: bool) -> Result<(), String> {
    let found = earlier_run(directory);
    if found.is_empty() {
        return Ok(());
    }
    if overwrite {
        return clear_earlier_run(directory);
    }
    Err(format!(
        "{} holds an earlier run ({}): continue it with --restart {}, replace it with \
         --overwrite (which removes that run's outputs first), or write elsewhere with --out",
        directory.display(),
        found.join(", "),
        directory.display()
    ))
}

/// The lock on a run directory; dropping it removes the lock file.
#[derive(Debug)]
pub struct RunLock {
    path: PathBuf,
    /// What the run found and took over, for the log ("" when the directory was free).
    pub note: String,
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// This process as a lock names it: id, start time, command line.
fn this_process() -> String {
    let command: Vec<String> = std::env::args().collect();
    format!(
        "{}\n{}\n{}\n",
        std::process::id(),
        start_time(std::process::id()).unwrap_or_default(),
        command.join(" ")
    )
}

/// The start time of process `pid` in clock ticks since boot (field 22 of /proc/PID/stat),
/// or None where the process does not exist.
fn start_time(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let after_name = &stat[stat.rfind(')')? + 1..];
    after_name.split_whitespace().nth(19)?.parse().ok()
}

/// Whether the lock text `holder` names a process that still runs.
fn holder_alive(holder: &str) -> bool {
    let mut lines = holder.lines();
    let Some(pid) = lines
        .next()
        .and_then(|line| line.trim().parse::<u32>().ok())
    else {
        return false;
    };
    let recorded: Option<u64> = lines.next().and_then(|line| line.trim().parse().ok());
    match (start_time(pid), recorded) {
        (None, _) => false,
        (Some(now), Some(then)) => now == then,
        (Some(_), None) => true,
    }
}

/// Take the lock on `directory` (which must exist): refused, with the holder named, while
/// another live process holds it; a stale lock is taken over.
pub fn lock(directory: &Path) -> Result<RunLock, String> {
    use std::io::Write;
    let path = lock_path(directory);
    let mut note = String::new();
    for _ in 0..2 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut file) => {
                file.write_all(this_process().as_bytes())
                    .and_then(|_| file.sync_all())
                    .map_err(|error| format!("cannot write {}: {error}", path.display()))?;
                return Ok(RunLock { path, note });
            }
            Err(error) if error.kind() == std::io::ErrorKind::AlreadyExists => {
                let holder = std::fs::read_to_string(&path).unwrap_or_default();
                let pid = holder.lines().next().unwrap_or("?").trim().to_string();
                if holder_alive(&holder) {
                    let command = holder.lines().nth(2).unwrap_or("").trim();
                    return Err(format!(
                        "{} is in use by another sheetflow run (process {pid}: {command}); wait \
                         for it to end or write elsewhere with --out (its lock: {})",
                        directory.display(),
                        path.display()
                    ));
                }
                note = format!(
                    "took over the lock of process {pid}, which no longer runs (a run killed \
                     without its cleanup)"
                );
                std::fs::remove_file(&path)
                    .map_err(|error| format!("cannot remove {}: {error}", path.display()))?;
            }
            Err(error) => return Err(format!("cannot create {}: {error}", path.display())),
        }
    }
    Err(format!(
        "cannot take the lock {}: another process takes and drops it at the same time",
        path.display()
    ))
}

/// Remove the temporary files of killed writers (`.NAME.tmp` and `.NAME.PID.tmp`) from
/// `directory` and its `checkpoint/` and `vtk/` folders; returns how many were removed. Call it
/// with the lock held, so that no live writer of this directory owns them.
pub fn remove_stray_temporaries(directory: &Path) -> usize {
    let mut removed = 0;
    for folder in [
        directory.to_path_buf(),
        directory.join("checkpoint"),
        directory.join("vtk"),
    ] {
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with('.')
                && name.ends_with(".tmp")
                && std::fs::remove_file(entry.path()).is_ok()
            {
                removed += 1;
            }
        }
    }
    removed
}

/// Take `directory` for a run: create it, lock it against a second writer, refuse (or with
/// `overwrite` clear) an earlier run there when this one is `fresh`, and remove the temporary
/// files a killed run left. Returns the lock, held until it is dropped, and what was found on
/// the way (a lock taken over, temporaries removed), for the log.
pub fn claim(
    directory: &Path,
    fresh: bool,
    overwrite: bool,
) -> Result<(RunLock, Vec<String>), String> {
    std::fs::create_dir_all(directory).map_err(|error| {
        format!(
            "cannot create the output directory {}: {error}",
            directory.display()
        )
    })?;
    let lock = lock(directory)?;
    let mut notes = Vec::new();
    if !lock.note.is_empty() {
        notes.push(format!("{}: {}", directory.display(), lock.note));
    }
    if fresh {
        claim_for_fresh_run(directory, overwrite)?;
    }
    let removed = remove_stray_temporaries(directory);
    if removed > 0 {
        notes.push(format!(
            "{}: removed {removed} temporary file(s) left by an interrupted write",
            directory.display()
        ));
    }
    Ok((lock, notes))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let directory = std::env::temp_dir().join(format!(
            "sheetflow-run-directory-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&directory);
        std::fs::create_dir_all(&directory).unwrap();
        directory
    }

    #[test]
    fn a_second_lock_is_refused_with_the_holder_and_released_on_drop() {
        let directory = scratch("lock");
        let first = lock(&directory).unwrap();
        assert!(first.note.is_empty());
        let refused = lock(&directory).unwrap_err();
        assert!(
            refused.contains(&format!("process {}", std::process::id())),
            "{refused}"
        );
        assert!(refused.contains("--out"), "{refused}");
        drop(first);
        assert!(!lock_path(&directory).exists());
        lock(&directory).unwrap();
    }

    #[test]
    fn a_stale_lock_is_taken_over() {
        let directory = scratch("stale");
        // A process id above the kernel's pid_max (2^22) never runs.
        std::fs::write(
            lock_path(&directory),
            "4194305\n123\nsheetflow run old.toml\n",
        )
        .unwrap();
        let taken = lock(&directory).unwrap();
        assert!(taken.note.contains("process 4194305"), "{}", taken.note);
        let text = std::fs::read_to_string(lock_path(&directory)).unwrap();
        assert_eq!(text.lines().next().unwrap(), std::process::id().to_string());
    }

    #[test]
    fn a_used_directory_is_refused_unless_overwritten_and_other_files_stay() {
        let directory = scratch("used");
        claim_for_fresh_run(&directory, false).unwrap();
        std::fs::write(directory.join("series.csv"), "t\n0\n").unwrap();
        std::fs::create_dir_all(directory.join("checkpoint")).unwrap();
        std::fs::write(directory.join("checkpoint/state.bin"), "x").unwrap();
        std::fs::write(directory.join("notes.txt"), "mine").unwrap();
        let refused = claim_for_fresh_run(&directory, false).unwrap_err();
        assert!(
            refused.contains("series.csv, checkpoint") && refused.contains("--overwrite"),
            "{refused}"
        );
        claim_for_fresh_run(&directory, true).unwrap();
        assert!(earlier_run(&directory).is_empty());
        assert_eq!(
            std::fs::read_to_string(directory.join("notes.txt")).unwrap(),
            "mine"
        );
    }

    #[test]
    fn stray_temporaries_are_removed() {
        let directory = scratch("stray");
        std::fs::create_dir_all(directory.join("checkpoint")).unwrap();
        std::fs::write(directory.join(".series.csv.4242.tmp"), "").unwrap();
        std::fs::write(directory.join("checkpoint/.state.new.bin.tmp"), "").unwrap();
        std::fs::write(directory.join("series.csv"), "t\n").unwrap();
        assert_eq!(remove_stray_temporaries(&directory), 2);
        assert!(directory.join("series.csv").exists());
    }
}
