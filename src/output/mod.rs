//! Output files (design.md §3): every file is written to a temporary name in the same
//! directory and renamed, so a crash never leaves a truncated file.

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

/// A CSV table with a fixed header, rewritten atomically on each `append`.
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
