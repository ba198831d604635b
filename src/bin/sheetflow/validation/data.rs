//! Reading the measured data sets at run time from a data directory.
//!
//! The files are third-party (papers, other codes' repositories) and are never copied into this
//! repository: each [`Source`] names its path below the data directory, where it comes from and
//! the columns read. Two layouts occur: whitespace-separated numbers under one `#` header line
//! (the SedFoam `DATA/` files), and comma-separated values under a plain header line.

use std::path::{Path, PathBuf};

/// One data file of a validation case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Source {
    /// Path below the data directory.
    pub file: &'static str,
    /// Where the file comes from (reference, repository).
    pub origin: &'static str,
    /// The columns this program reads, with their units.
    pub columns: &'static str,
}

/// A table of text cells under named columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// File name, for messages.
    pub name: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Parse `text`: CSV when the header line has a comma, otherwise whitespace-separated with
    /// the header on a first line that starts with `#`.
    pub fn parse(text: &str, name: &str) -> Result<Table, String> {
        let mut lines = text.lines().filter(|line| !line.trim().is_empty());
        let first = lines
            .next()
            .ok_or_else(|| format!("{name} is empty"))?
            .trim();
        let comma = first.contains(',');
        let split = |line: &str| -> Vec<String> {
            if comma {
                line.split(',')
                    .map(|cell| cell.trim().to_string())
                    .collect()
            } else {
                line.split_whitespace().map(str::to_string).collect()
            }
        };
        let header = split(first.trim_start_matches('#'));
        let rows: Vec<Vec<String>> = lines
            .filter(|line| !line.trim_start().starts_with('#'))
            .map(split)
            .collect();
        if let Some((index, row)) = rows
            .iter()
            .enumerate()
            .find(|(_, row)| row.len() != header.len())
        {
            return Err(format!(
                "{name}: row {} has {} values, the header {} names",
                index + 1,
                row.len(),
                header.len()
            ));
        }
        Ok(Table {
            name: name.to_string(),
            header,
            rows,
        })
    }

    fn index(&self, column: &str) -> Result<usize, String> {
        self.header
            .iter()
            .position(|name| name == column)
            .ok_or_else(|| {
                format!(
                    "{} has no column `{column}` (its columns: {})",
                    self.name,
                    self.header.join(", ")
                )
            })
    }

    /// A column as numbers.
    pub fn numbers(&self, column: &str) -> Result<Vec<f64>, String> {
        let index = self.index(column)?;
        self.rows
            .iter()
            .enumerate()
            .map(|(row, cells)| {
                cells[index].parse::<f64>().map_err(|_| {
                    format!(
                        "{}: `{}` in column {column}, row {}, is not a number",
                        self.name,
                        cells[index],
                        row + 1
                    )
                })
            })
            .collect()
    }

    /// The row whose `column` equals `value`, as a lookup of its cells by column name.
    pub fn row_where(&self, column: &str, value: &str) -> Result<Option<Row<'_>>, String> {
        let index = self.index(column)?;
        Ok(self
            .rows
            .iter()
            .find(|cells| cells[index] == value)
            .map(|cells| Row { table: self, cells }))
    }

    /// Every value of a text column.
    pub fn texts(&self, column: &str) -> Result<Vec<String>, String> {
        let index = self.index(column)?;
        Ok(self.rows.iter().map(|cells| cells[index].clone()).collect())
    }
}

/// One row of a [`Table`].
pub struct Row<'a> {
    table: &'a Table,
    cells: &'a [String],
}

impl Row<'_> {
    /// The cell of `column` as text.
    pub fn text(&self, column: &str) -> Result<&str, String> {
        Ok(&self.cells[self.table.index(column)?])
    }

    /// The cell of `column` as a number; an empty cell or `n.a.` is None.
    pub fn optional(&self, column: &str) -> Result<Option<f64>, String> {
        let text = self.text(column)?;
        if text.is_empty() || text == "n.a." {
            return Ok(None);
        }
        text.parse::<f64>().map(Some).map_err(|_| {
            format!(
                "{}: `{text}` in column {column} is not a number",
                self.table.name
            )
        })
    }

    /// The cell of `column` as a number.
    pub fn number(&self, column: &str) -> Result<f64, String> {
        self.optional(column)?
            .ok_or_else(|| format!("{}: column {column} is empty in this row", self.table.name))
    }
}

/// The data directory: `given`, else `../shared` when it exists (relative to the working
/// directory).
pub fn data_directory(given: Option<&Path>) -> PathBuf {
    given.map_or_else(|| PathBuf::from("../shared"), Path::to_path_buf)
}

/// Read `source` from the data directory `directory`; a missing file gives a message that
/// names it, where it comes from and how to point the program at it.
pub fn read(directory: &Path, source: &Source) -> Result<Table, String> {
    let path = directory.join(source.file);
    let text = std::fs::read_to_string(&path).map_err(|error| {
        format!(
            "the validation data file {} cannot be read ({error}). It is {} and is not part of \
             this repository: put it at that path below a data directory and pass --data DIR \
             (default ../shared)",
            path.display(),
            source.origin
        )
    })?;
    Table::parse(&text, source.file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_layouts_are_read_by_column_name() {
        let sedfoam = Table::parse("#zPhiExp   phiExp\n-0.009 0.55 \n0.0015 0.54\n", "a").unwrap();
        assert_eq!(sedfoam.header, ["zPhiExp", "phiExp"]);
        assert_eq!(sedfoam.numbers("phiExp").unwrap(), [0.55, 0.54]);
        let csv = Table::parse("condition,d_c_mm\nG4,\nH2,0.63\n", "b").unwrap();
        let row = csv.row_where("condition", "H2").unwrap().unwrap();
        assert_eq!(row.number("d_c_mm").unwrap(), 0.63);
        let empty = csv.row_where("condition", "G4").unwrap().unwrap();
        assert_eq!(empty.optional("d_c_mm").unwrap(), None);
        assert!(csv.row_where("condition", "Z9").unwrap().is_none());
    }

    #[test]
    fn bad_tables_and_missing_files_say_what_and_where() {
        let error = Table::parse("a,b\n1\n", "t.csv").unwrap_err();
        assert!(error.contains("row 1 has 1 values"), "{error}");
        let table = Table::parse("a,b\n1,x\n", "t.csv").unwrap();
        assert!(table.numbers("c").unwrap_err().contains("no column `c`"));
        assert!(table.numbers("b").unwrap_err().contains("`x`"));
        let source = Source {
            file: "nowhere/file.txt",
            origin: "a test file from nowhere",
            columns: "-",
        };
        let error = read(Path::new("/nonexistent"), &source).unwrap_err();
        assert!(error.contains("/nonexistent/nowhere/file.txt"), "{error}");
        assert!(error.contains("a test file from nowhere"), "{error}");
        assert!(error.contains("--data"), "{error}");
    }
}
