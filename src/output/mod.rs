//! Output files (docs/design.md §3): every file is written to a temporary name in the same
//! directory and renamed, so a crash never leaves a truncated file.

use serde::{Deserialize, Serialize};

pub mod checkpoint;
pub mod figures;
pub mod netcdf;
pub mod plot;
pub mod vtk;

use std::io::Write;
use std::path::Path;

/// Write `bytes` to `path` atomically (temporary file, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let file_name = path
        .file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let temporary = path.with_file_name(format!(".{file_name}.tmp"));
    {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
    }
    std::fs::rename(&temporary, path)
}

/// Free bytes for an unprivileged user on the file system of `path` (None where unknown).
pub fn free_bytes(path: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let name = std::ffi::CString::new(path.as_os_str().as_bytes()).ok()?;
    let mut stats: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `name` is a valid C string and `stats` a writable statvfs.
    let status = unsafe { libc::statvfs(name.as_ptr(), &mut stats) };
    (status == 0).then(|| stats.f_bavail as u64 * stats.f_frsize as u64)
}

/// Check before a run that `directory` can be created and written and that its disk has room
/// for about `needed` bytes of output; the error says what to do.
pub fn preflight(directory: &Path, needed: u64) -> Result<(), String> {
    std::fs::create_dir_all(directory).map_err(|error| {
        format!(
            "cannot create the output directory {}: {error}",
            directory.display()
        )
    })?;
    let probe = directory.join(".sheetflow-write-test");
    write_atomic(&probe, b"sheetflow").map_err(|error| {
        format!(
            "the output directory {} is not writable: {error}",
            directory.display()
        )
    })?;
    let _ = std::fs::remove_file(&probe);
    if let Some(free) = free_bytes(directory)
        && free < needed
    {
        return Err(format!(
            "the run writes about {:.1} MB into {} but only {:.1} MB are free there: free some \
             space, write elsewhere (--out), or write less (output.every, output.vtk_every)",
            needed as f64 / 1e6,
            directory.display(),
            free as f64 / 1e6
        ));
    }
    Ok(())
}

/// Append this invocation to `directory/provenance.toml`: program version and git commit, the
/// command line, the thread count, the start time (Unix seconds) and, for a restart, the
/// directory and time it continues from.
pub fn record_provenance(
    directory: &Path,
    command: &[String],
    threads: usize,
    restart: Option<(&Path, f64)>,
) -> std::io::Result<()> {
    let path = directory.join("provenance.toml");
    let mut text = std::fs::read_to_string(&path).unwrap_or_default();
    let quoted = |value: &str| toml::Value::String(value.to_string()).to_string();
    let started = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |elapsed| elapsed.as_secs());
    let arguments: Vec<String> = command.iter().map(|argument| quoted(argument)).collect();
    text.push_str(&format!(
        "[[run]]\nprogram = {}\ncommand = [{}]\nthreads = {threads}\nstarted_unix_s = {started}\n",
        quoted(crate::PROGRAM),
        arguments.join(", ")
    ));
    if let Some((from, time)) = restart {
        text.push_str(&format!(
            "restart_from = {}\nrestart_time = {time:e}\n",
            quoted(&from.display().to_string())
        ));
    }
    text.push('\n');
    write_atomic(&path, text.as_bytes())
}

/// A CSV table with a fixed header, rewritten atomically on each `append`.
#[derive(Clone, Serialize, Deserialize)]
pub struct CsvSeries {
    text: String,
    columns: usize,
}

impl CsvSeries {
    /// A table with these column names.
    pub fn new(header: &[&str]) -> CsvSeries {
        CsvSeries {
            text: header.join(",") + "\n",
            columns: header.len(),
        }
    }

    /// Append a row and rewrite the file.
    pub fn append(&mut self, path: &Path, row: &[f64]) -> std::io::Result<()> {
        assert_eq!(
            row.len(),
            self.columns,
            "a series row has one value per column"
        );
        let cells: Vec<String> = row.iter().map(|value| format!("{value:.10e}")).collect();
        self.text.push_str(&cells.join(","));
        self.text.push('\n');
        write_atomic(path, self.text.as_bytes())
    }
}
