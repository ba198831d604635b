//! The one builder of the integration tests' case files: a test states the box it runs in and
//! the keys it changes, and every other key keeps the default that `docs/case-reference.md`
//! lists. The text it writes is an ordinary case file, read by the same parser as a user's.

use std::path::{Path, PathBuf};

use sheetflow::simulation::Simulation;
use toml::{Table, Value};

/// A case file under construction: its sections and keys.
#[derive(Clone, Debug)]
pub struct TestCase {
    sections: Table,
}

impl TestCase {
    /// A box of `size` (m) on `cells`, periodic in x and y, between `bottom` and `top` (a
    /// boundary name such as "no_slip", or an inline table such as `{ inflow = 0.01 }`).
    pub fn periodic_box(size: [f64; 3], cells: [u32; 3], bottom: &str, top: &str) -> TestCase {
        TestCase {
            sections: Table::new(),
        }
        .set("domain.size", size.to_vec())
        .set("domain.cells", cells.to_vec())
        .set("boundaries.x", "periodic")
        .set("boundaries.y", "periodic")
        .set_toml("boundaries.bottom", &boundary(bottom))
        .set_toml("boundaries.top", &boundary(top))
    }

    /// A vertical slice: periodic in x, free-slip side walls in y.
    pub fn slice(size: [f64; 3], cells: [u32; 3], bottom: &str, top: &str) -> TestCase {
        TestCase::periodic_box(size, cells, bottom, top).set("boundaries.y", "free_slip")
    }

    /// Set `section.key` (for example "coupling.drag") to `value`.
    pub fn set(mut self, key: &str, value: impl Into<Value>) -> TestCase {
        let (section, name) = key
            .split_once('.')
            .unwrap_or_else(|| panic!("test case key `{key}` is not `section.key`"));
        let table = self
            .sections
            .entry(section)
            .or_insert_with(|| Value::Table(Table::new()));
        table
            .as_table_mut()
            .expect("a section is a table")
            .insert(name.into(), value.into());
        self
    }

    /// Add the table `section` with every key at its default (for example `[coupling]`).
    pub fn section(mut self, section: &str) -> TestCase {
        self.sections
            .entry(section)
            .or_insert_with(|| Value::Table(Table::new()));
        self
    }

    /// Set `section.key` to a value written as TOML text (an inline table, for example
    /// `{ log_law = { friction_velocity = 0.05 } }`).
    pub fn set_toml(self, key: &str, text: &str) -> TestCase {
        let value = toml::from_str::<Table>(&format!("value = {text}"))
            .unwrap_or_else(|error| panic!("test case value `{text}` of `{key}`: {error}"))
            .remove("value")
            .expect("the parsed value");
        self.set(key, value)
    }

    /// Remove `section.key`, or a whole `section`.
    pub fn without(mut self, key: &str) -> TestCase {
        match key.split_once('.') {
            Some((section, name)) => {
                let table = self.sections.get_mut(section).and_then(Value::as_table_mut);
                table
                    .and_then(|table| table.remove(name))
                    .unwrap_or_else(|| panic!("test case has no `{key}` to remove"));
            }
            None => {
                self.sections
                    .remove(key)
                    .unwrap_or_else(|| panic!("test case has no section `{key}`"));
            }
        }
        self
    }

    /// Drive the fluid by a constant body force per unit mass (m/s^2).
    pub fn constant_forcing(self, acceleration: f64) -> TestCase {
        self.set("forcing.kind", "constant")
            .set("forcing.acceleration", acceleration)
    }

    /// Fluid density (kg/m^3) and dynamic viscosity (Pa s).
    pub fn fluid(self, density: f64, viscosity: f64) -> TestCase {
        self.set("fluid.density", density)
            .set("fluid.viscosity", viscosity)
    }

    /// Grains of `diameter` (m) read from the particle file `file`.
    pub fn grains_from(self, file: &Path, diameter: f64) -> TestCase {
        self.set("particles.file", file.display().to_string())
            .set("particles.diameter", diameter)
    }

    /// End time and fixed fluid step (s).
    pub fn time(self, end: f64, dt: f64) -> TestCase {
        self.set("time.end", end).set("time.dt", dt)
    }

    /// The case file's text.
    pub fn text(&self) -> String {
        toml::to_string(&self.sections).expect("a test case serialises")
    }

    /// Build a simulation (no output files) from the case.
    pub fn simulation(&self) -> Simulation {
        super::simulation(&self.text())
    }

    /// Write the case as `case.toml` in `directory`.
    pub fn write(&self, directory: &Path) -> PathBuf {
        super::write_case(directory, &self.text())
    }
}

/// A boundary as TOML text: a bare name is quoted, an inline table kept.
fn boundary(value: &str) -> String {
    if value.trim_start().starts_with('{') {
        value.into()
    } else {
        format!("\"{value}\"")
    }
}
