//! The standard figures of a run directory, as PNG files in `DIR/plots/`, made from
//! the run's own output files (so `sheetflow plot DIR` remakes them at any time):
//!
//! - `mean_flow.png`: the volume-mean fluid velocity u(t), with the free stream U0(t) where
//!   there is one;
//! - `transport.png`: transport rate q_s(t);
//! - `shields.png`: Shields number theta(t) with the free stream U0(t) where there is one;
//! - `concentration.png`: c(z) at up to six phases (phase_averages.nc) or times (profiles.nc),
//!   logarithmic in c;
//! - `velocity.png`: fluid u(z) and grain u_s(z) at the same phases or times;
//! - `sheet_layer.png`: still-bed level, top of the sheet layer and delta_s against time;
//! - `particles.png`: side view (x-z) of the final grains, coloured by their x-velocity.

use std::path::{Path, PathBuf};

use super::plot::{ColouredScatter, LinePlot, Series};
use super::write_atomic;

/// A CSV table: header and rows of numbers.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Result<Table, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|error| format!("cannot read {}: {error}", path.display()))?;
        let mut lines = text.lines();
        let header = lines
            .next()
            .ok_or_else(|| format!("{} is empty", path.display()))?
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .map(|line| {
                line.split(',')
                    .map(|value| value.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        Ok(Table { header, rows })
    }

    fn column(&self, name: &str) -> Option<Vec<f64>> {
        let index = self.header.iter().position(|h| h == name)?;
        Some(
            self.rows
                .iter()
                .map(|row| row.get(index).copied().unwrap_or(f64::NAN))
                .collect(),
        )
    }

    /// (time, column) pairs.
    fn against_time(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        let time = self.column("time")?;
        Some(time.into_iter().zip(self.column(name)?).collect())
    }
}

/// Profiles of one file: the first-axis values and, per variable, rows of values over z.
struct Profiles {
    axis: Vec<f64>,
    z: Vec<f64>,
    axis_name: &'static str,
    file: netcdf3::FileReader,
}

impl Profiles {
    fn open(path: &Path, axis_name: &'static str) -> Option<Profiles> {
        let mut file = netcdf3::FileReader::open(path).ok()?;
        let axis = file.read_var_f64(axis_name).ok()?;
        let z = file.read_var_f64("z").ok()?;
        Some(Profiles {
            axis,
            z,
            axis_name,
            file,
        })
    }

    /// Up to `count` evenly spread rows of `variable` as (value, z) series.
    fn series(&mut self, variable: &str, count: usize, label: &str) -> Vec<Series> {
        let Ok(values) = self.file.read_var_f64(variable) else {
            return Vec::new();
        };
        let layers = self.z.len();
        let rows = self.axis.len();
        let step = rows.div_ceil(count.max(1)).max(1);
        (0..rows)
            .step_by(step)
            .map(|row| Series {
                label: format!("{label} {}={:.3}", self.axis_name, self.axis[row]),
                points: (0..layers)
                    .map(|k| (values[row * layers + k], self.z[k]))
                    .collect(),
            })
            .collect()
    }
}

/// Write the figure `image` (its PNG bytes, or why it could not be drawn) as `name` in
/// `directory`, and list it in `written`.
fn write(
    directory: &Path,
    name: &str,
    image: Result<Vec<u8>, String>,
    written: &mut Vec<PathBuf>,
) -> Result<(), String> {
    let path = directory.join(name);
    let image = image.map_err(|error| format!("cannot draw {}: {error}", path.display()))?;
    write_atomic(&path, &image)
        .map_err(|error| format!("cannot write {}: {error}", path.display()))?;
    written.push(path);
    Ok(())
}

/// Make the figures of the run in `run` (a directory written by `sheetflow run`); returns the
/// files written. Figures whose data the run does not have are left out.
pub fn plot_run(run: &Path) -> Result<Vec<PathBuf>, String> {
    let series = Table::read(&run.join("series.csv"))?;
    let plots = run.join("plots");
    std::fs::create_dir_all(&plots)
        .map_err(|error| format!("cannot create {}: {error}", plots.display()))?;
    let mut written = Vec::new();
    for (name, plot) in time_plots(&series) {
        write(&plots, name, plot.render(), &mut written)?;
    }
    let profiles = Profiles::open(&run.join("phase_averages.nc"), "phase")
        .or_else(|| Profiles::open(&run.join("profiles.nc"), "time"));
    if let Some(mut profiles) = profiles {
        for (name, plot) in profile_plots(&mut profiles) {
            write(&plots, name, plot.render(), &mut written)?;
        }
    }
    if let Ok(text) = std::fs::read_to_string(run.join("particles_final.csv")) {
        let particles = crate::particles::bed::read_particle_file(&text)?;
        let plot = ColouredScatter {
            title: "grains, side view".into(),
            x_label: "x (m)".into(),
            y_label: "z (m)".into(),
            value_label: "grain velocity u_s (m/s)".into(),
            points: particles
                .position
                .iter()
                .zip(&particles.velocity)
                .map(|(position, velocity)| (position[0], position[2], velocity[0]))
                .collect(),
        };
        write(&plots, "particles.png", plot.render(), &mut written)?;
    }
    Ok(written)
}

/// A line plot of `series` (no measured points).
fn line_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: Vec<Series>,
    log_x: bool,
) -> LinePlot {
    LinePlot {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        series,
        log_x,
        dots: false,
        measured: Vec::new(),
    }
}

/// A figure of `series.csv` columns against time: file name, title, y label, and the
/// (column, legend label) of each line.
type TimeFigure = (
    &'static str,
    &'static str,
    &'static str,
    &'static [(&'static str, &'static str)],
);

/// The figures of `series.csv` against time (file name, plot): mean flow, transport, Shields
/// number and sheet layer, each where the run has its columns.
fn time_plots(series: &Table) -> Vec<(&'static str, LinePlot)> {
    let figures: [TimeFigure; 4] = [
        (
            "mean_flow.png",
            "mean flow",
            "u (m/s)",
            &[("u_mean", "mean u"), ("u_free_stream", "U0")],
        ),
        (
            "transport.png",
            "transport rate",
            "q_s (m^2/s)",
            &[("q_s", "q_s")],
        ),
        (
            "shields.png",
            "Shields number",
            "theta (-), U0 (m/s)",
            &[("theta", "theta"), ("u_free_stream", "U0")],
        ),
        (
            "sheet_layer.png",
            "sheet layer",
            "z (m)",
            &[
                ("still_bed", "still bed"),
                ("sheet_top", "top (c = 8 %)"),
                ("delta_s", "delta_s"),
            ],
        ),
    ];
    figures
        .into_iter()
        .filter_map(|(name, title, y_label, columns)| {
            let lines: Vec<Series> = columns
                .iter()
                .filter_map(|(column, label)| {
                    series.against_time(column).map(|points| Series {
                        label: label.to_string(),
                        points,
                    })
                })
                .collect();
            (!lines.is_empty()).then(|| (name, line_plot(title, "t (s)", y_label, lines, false)))
        })
        .collect()
}

/// The profile figures (file name, plot): c(z) on a logarithmic axis where there are grains,
/// and u(z) with u_s(z).
fn profile_plots(profiles: &mut Profiles) -> Vec<(&'static str, LinePlot)> {
    let mut plots = Vec::new();
    let concentration = profiles.series("c", 6, "c");
    // A clear fluid has no solid fraction to draw on a logarithmic axis.
    let has_grains = concentration
        .iter()
        .any(|series| series.points.iter().any(|&(c, _)| c > 0.0));
    if has_grains {
        let plot = line_plot(
            "solid fraction",
            "c (-), logarithmic",
            "z (m)",
            concentration,
            true,
        );
        plots.push(("concentration.png", plot));
    }
    let mut velocity = profiles.series("u", 3, "u");
    velocity.extend(profiles.series("u_s", 3, "u_s"));
    if !velocity.is_empty() {
        let title = "fluid and grain velocity";
        plots.push((
            "velocity.png",
            line_plot(title, "u, u_s (m/s)", "z (m)", velocity, false),
        ));
    }
    plots
}
