//! Output files (docs/design.md §3): every file is written to a temporary name in the same
//! directory and renamed, so a crash never leaves a truncated file.

use serde::{Deserialize, Serialize};

pub mod checkpoint;
pub mod figures;
pub mod netcdf;
pub mod plot;
pub mod run_directory;
pub mod vtk;

use std::io::Write;
use std::path::Path;

/// The temporary name beside `path` that an atomic write goes to before its rename:
/// `.NAME.PID.tmp`, unique to this process, so that two writers never share one.
pub fn temporary_path(path: &Path) -> std::path::PathBuf {
    let file_name = path
        .file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    path.with_file_name(format!(".{file_name}.{}.tmp", std::process::id()))
}

/// Write `bytes` to `path` atomically (temporary file, fsync, rename, fsync of the directory,
/// so the rename itself survives a power cut). A failed write (a full disk) removes its
/// temporary file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let temporary = temporary_path(path);
    let written = std::fs::File::create(&temporary).and_then(|mut file| {
        file.write_all(bytes)?;
        file.sync_all()
    });
    finish_atomic(written, &temporary, path)
}

/// End an atomic write whose temporary file `temporary` was `written`: rename it to `path`
/// and fsync the directory, or remove it when the write failed.
pub fn finish_atomic(
    written: std::io::Result<()>,
    temporary: &Path,
    path: &Path,
) -> std::io::Result<()> {
    if let Err(error) = written.and_then(|()| injected_write_failure()) {
        let _ = std::fs::remove_file(temporary);
        return Err(error);
    }
    std::fs::rename(temporary, path)?;
    sync_directory(path)
}

/// The environment variable of the test-only switch that makes every atomic write after the
/// first N fail as on a full disk (ENOSPC), so that the tests reach the full-disk path of a run
/// without filling a disk. Unset in normal use.
pub const FAIL_WRITES_AFTER: &str = "SHEETFLOW_TEST_FAIL_WRITES_AFTER";

/// The injected failure of [`FAIL_WRITES_AFTER`], counted over this process's atomic writes.
fn injected_write_failure() -> std::io::Result<()> {
    use std::sync::OnceLock;
    use std::sync::atomic::{AtomicU64, Ordering};
    static LIMIT: OnceLock<Option<u64>> = OnceLock::new();
    static WRITES: AtomicU64 = AtomicU64::new(0);
    let limit = LIMIT.get_or_init(|| std::env::var(FAIL_WRITES_AFTER).ok()?.parse().ok());
    match limit {
        Some(limit) if WRITES.fetch_add(1, Ordering::Relaxed) >= *limit => {
            Err(std::io::Error::new(
                std::io::ErrorKind::StorageFull,
                format!("No space left on device (injected by {FAIL_WRITES_AFTER})"),
            ))
        }
        _ => Ok(()),
    }
}

/// fsync the directory that holds `path` (a no-op where the directory cannot be opened).
pub fn sync_directory(path: &Path) -> std::io::Result<()> {
    let parent = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    match std::fs::File::open(parent) {
        Ok(directory) => directory.sync_all(),
        Err(_) => Ok(()),
    }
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

/// One value of a CSV row, with the name and unit of its column: a writer declares each
/// column once, where it computes the value, and the header comes from the names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Column {
    /// Column name in the header.
    pub name: &'static str,
    /// Unit of the value ("-" for a pure number).
    pub unit: &'static str,
    pub value: f64,
}

impl Column {
    pub const fn new(name: &'static str, unit: &'static str, value: f64) -> Column {
        Column { name, unit, value }
    }
}

/// A CSV table rewritten atomically on each appended row. Its header is the first row's column
/// names; every later row must have the same columns.
#[derive(Clone, Default, Serialize, Deserialize)]
pub struct CsvSeries {
    text: String,
    columns: usize,
}

impl CsvSeries {
    /// Append a row and rewrite the file.
    pub fn append(&mut self, path: &Path, row: &[Column]) -> std::io::Result<()> {
        let header = row
            .iter()
            .map(|column| column.name)
            .collect::<Vec<_>>()
            .join(",");
        if self.text.is_empty() {
            self.text = header + "\n";
            self.columns = row.len();
        } else {
            assert!(
                row.len() == self.columns && self.text.lines().next() == Some(header.as_str()),
                "a series row has the columns of the header"
            );
        }
        let cells: Vec<String> = row
            .iter()
            .map(|column| format!("{:.10e}", column.value))
            .collect();
        self.text.push_str(&cells.join(","));
        self.text.push('\n');
        write_atomic(path, self.text.as_bytes())
    }
}
