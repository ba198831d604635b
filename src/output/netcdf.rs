//! NetCDF-3 classic files of plane-averaged profiles, written through the `netcdf3` crate:
//! dimensions `time` (or another first axis, such as `phase`) and `z`, coordinate variables
//! `time(time)` and `z(z)`, and double variables `name(time, z)` with `units` and `long_name`
//! attributes (CF-1.8). The whole file is rewritten at each output (a fixed-size first
//! dimension), to a temporary name that is then renamed, so the file is always complete.

use std::path::Path;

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

/// The profiles file at `path`, synced to disk.
fn write_file(
    path: &Path,
    data_set: &DataSet,
    axis: &Axis,
    heights: &[f64],
    variables: &[ProfileVariable],
    failed: impl Fn(&str, &dyn std::fmt::Debug) -> std::io::Error,
) -> std::io::Result<()> {
    let mut writer = FileWriter::open(path).map_err(|error| failed("open", &error))?;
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
    std::fs::File::open(path)?.sync_all()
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
