//! NetCDF-3 classic files of plane-averaged profiles, written through the `netcdf3` crate:
//! dimensions `time` (or another first axis, such as `phase`) and `z`, coordinate variables
//! `time(time)` and `z(z)`, and double variables `name(time, z)` with `units` and `long_name`
//! attributes (CF-1.8). The whole file is rewritten at each output (a fixed-size first
//! dimension), to a temporary name that is then renamed, so the file is always complete.

use std::cell::RefCell;
use std::io::{Cursor, Seek, SeekFrom, Write};
use std::path::Path;
use std::rc::Rc;

use netcdf3::{DataSet, FileWriter, Version};

/// One profile variable with its metadata and one row of `z` values per output time.
pub struct ProfileVariable {
    pub name: String,
    pub units: String,
    pub long_name: String,
    pub rows: Vec<Vec<f64>>,
}

/// The first dimension of a profile file: its name, units, description and values.
pub struct Axis<'a> {
    pub name: &'a str,
    pub units: &'a str,
    pub long_name: &'a str,
    pub values: &'a [f64],
}

/// Write a profiles file over simulated time to `path`.
pub fn write(
    path: &Path,
    title: &str,
    times: &[f64],
    heights: &[f64],
    variables: &[ProfileVariable],
) -> std::io::Result<()> {
    let time = Axis {
        name: "time",
        units: "s",
        long_name: "simulated time",
        values: times,
    };
    write_on(path, title, &time, heights, variables)
}

/// As [`write()`], with `axis` in place of time (e.g. the phase of phase-averaged profiles).
pub fn write_on(
    path: &Path,
    title: &str,
    axis: &Axis,
    heights: &[f64],
    variables: &[ProfileVariable],
) -> std::io::Result<()> {
    let failed = |what: &str, error: &dyn std::fmt::Debug| {
        std::io::Error::other(format!("NetCDF {what}: {error:?}"))
    };
    let data_set = definition(title, axis, heights, variables)
        .map_err(|error| failed("definition", &error))?;
    let temporary = super::temporary_path(path);
    let written = write_file(&temporary, &data_set, axis, heights, variables, failed);
    super::finish_atomic(written, &temporary, path)
}

/// A byte buffer in memory that the NetCDF writer fills: the `netcdf3` crate writes each
/// value by itself (eight bytes a call), which on a file is a system call per value; in memory
/// the whole file is encoded first and then written in one call. Shared, so that the bytes
/// outlive the writer, which keeps its output until it is closed.
#[derive(Clone, Default)]
struct MemoryFile(Rc<RefCell<Cursor<Vec<u8>>>>);

impl Write for MemoryFile {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().write(bytes)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for MemoryFile {
    fn seek(&mut self, position: SeekFrom) -> std::io::Result<u64> {
        self.0.borrow_mut().seek(position)
    }
}

/// The profiles file at `path`, encoded in memory, then written and synced to disk.
fn write_file(
    path: &Path,
    data_set: &DataSet,
    axis: &Axis,
    heights: &[f64],
    variables: &[ProfileVariable],
    failed: impl Fn(&str, &dyn std::fmt::Debug) -> std::io::Error,
) -> std::io::Result<()> {
    let bytes = encode(data_set, axis, heights, variables, failed)?;
    let mut file = std::fs::File::create(path)?;
    file.write_all(&bytes)?;
    file.sync_all()
}

/// The bytes of a profiles file.
fn encode(
    data_set: &DataSet,
    axis: &Axis,
    heights: &[f64],
    variables: &[ProfileVariable],
    failed: impl Fn(&str, &dyn std::fmt::Debug) -> std::io::Error,
) -> std::io::Result<Vec<u8>> {
    let memory = MemoryFile::default();
    let mut writer = FileWriter::open_seek_write("profiles.nc", Box::new(memory.clone()))
        .map_err(|error| failed("open", &error))?;
    writer
        .set_def(data_set, Version::Classic, 0)
        .map_err(|error| failed("header", &error))?;
    writer
        .write_var_f64(axis.name, axis.values)
        .and_then(|_| writer.write_var_f64("z", heights))
        .map_err(|error| failed("coordinates", &error))?;
    for variable in variables {
        let values: Vec<f64> = variable.rows.iter().flatten().copied().collect();
        writer
            .write_var_f64(&variable.name, &values)
            .map_err(|error| failed(&variable.name, &error))?;
    }
    writer.close().map_err(|error| failed("close", &error))?;
    Ok(memory.0.take().into_inner())
}

/// The dimensions, variables and attributes of a profiles file.
fn definition(
    title: &str,
    axis: &Axis,
    heights: &[f64],
    variables: &[ProfileVariable],
) -> Result<DataSet, netcdf3::error::InvalidDataSet> {
    let mut data_set = DataSet::new();
    data_set.add_fixed_dim(axis.name, axis.values.len())?;
    data_set.add_fixed_dim("z", heights.len())?;
    data_set.add_global_attr_string("title", title)?;
    data_set.add_global_attr_string("Conventions", "CF-1.8")?;
    let mut add = |name: &str, dimensions: &[&str], units: &str, long_name: &str| {
        data_set.add_var_f64(name, dimensions)?;
        data_set.add_var_attr_string(name, "units", units)?;
        data_set.add_var_attr_string(name, "long_name", long_name)
    };
    add(axis.name, &[axis.name], axis.units, axis.long_name)?;
    add(
        "z",
        &["z"],
        "m",
        "height of the cell centres above the bottom",
    )?;
    for variable in variables {
        add(
            &variable.name,
            &[axis.name, "z"],
            &variable.units,
            &variable.long_name,
        )?;
    }
    Ok(data_set)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn variables() -> Vec<ProfileVariable> {
        ["u", "c"]
            .iter()
            .enumerate()
            .map(|(offset, name)| ProfileVariable {
                name: name.to_string(),
                units: "1".to_string(),
                long_name: format!("test profile {name}"),
                rows: (0..3)
                    .map(|row| {
                        (0..5)
                            .map(|k| (offset * 100 + row * 10 + k) as f64 * 0.5)
                            .collect()
                    })
                    .collect(),
            })
            .collect()
    }

    /// The file encoded in memory is byte for byte the one the crate writes to a file itself,
    /// and it reads back with its values.
    #[test]
    fn a_profiles_file_encoded_in_memory_is_the_crates_own() {
        let (times, heights) = ([0.0, 0.5, 1.0], [0.1, 0.2, 0.3, 0.4, 0.5]);
        let variables = variables();
        let axis = Axis {
            name: "time",
            units: "s",
            long_name: "simulated time",
            values: &times,
        };
        let data_set = definition("test", &axis, &heights, &variables).unwrap();
        let directory =
            std::env::temp_dir().join(format!("sheetflow-netcdf-{}", std::process::id()));
        std::fs::create_dir_all(&directory).unwrap();
        let direct = directory.join("direct.nc");
        let mut writer = FileWriter::open(&direct).unwrap();
        writer.set_def(&data_set, Version::Classic, 0).unwrap();
        writer.write_var_f64("time", &times).unwrap();
        writer.write_var_f64("z", &heights).unwrap();
        for variable in &variables {
            let values: Vec<f64> = variable.rows.iter().flatten().copied().collect();
            writer.write_var_f64(&variable.name, &values).unwrap();
        }
        writer.close().unwrap();
        let path = directory.join("profiles.nc");
        write(&path, "test", &times, &heights, &variables).unwrap();
        let (ours, theirs) = (
            std::fs::read(&path).unwrap(),
            std::fs::read(&direct).unwrap(),
        );
        assert_eq!(ours, theirs);
        let mut reader = netcdf3::FileReader::open(&path).unwrap();
        let c = reader.read_var_f64("c").unwrap();
        assert_eq!(c[7], (100 + 10 + 2) as f64 * 0.5);
        std::fs::remove_dir_all(&directory).unwrap();
    }
}
