//! Grain-resolved, time-averaged profiles for comparison with measured ones.
//!
//! The profiles in `profiles.nc` live on the fluid's cell layers, which are a few grains thick:
//! too coarse for a sheet layer of five grains. Here the grains of the particle snapshots
//! (`vtk/particles_NNNNNN.vtu`, written every `output.vtk_every`) are cut into thin slabs of
//! height `dz`, each grain counted with the exact volume of its sphere inside the slab,
//!
//! ```text
//! V_slab = pi [ R^2 (z1 - z0) - ((z1 - z_c)^3 - (z0 - z_c)^3) / 3 ],   z0, z1 clipped to the sphere
//! phi(z)  = < sum_a V_slab,a > / (L_x L_y dz)                   solid volume fraction
//! u_s(z)  = < sum_a V_slab,a v_a,x > / < sum_a V_slab,a >       grain velocity (volume-weighted)
//! ```
//!
//! with `< >` the mean over the snapshots in a time window. Fixed grains count in phi (they are
//! part of the bed the instruments see) and with zero velocity.

use std::path::Path;

/// The grains of one particle snapshot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Snapshot {
    pub position: Vec<[f64; 3]>,
    pub diameter: Vec<f64>,
    pub velocity: Vec<[f64; 3]>,
}

/// One appended-data array of a `.vtu` file: its name, type, components and offset.
struct ArrayHeader {
    name: String,
    float: bool,
    components: usize,
    offset: usize,
}

fn attribute(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = start + tag[start..].find('"')?;
    Some(tag[start..end].to_string())
}

/// Read a particle snapshot written by `sheetflow run` (UnstructuredGrid, raw appended data).
pub fn read_snapshot(path: &Path) -> Result<Snapshot, String> {
    let bytes =
        std::fs::read(path).map_err(|error| format!("cannot read {}: {error}", path.display()))?;
    let bad = |what: &str| {
        format!(
            "{} is not a sheetflow particle file: {what}",
            path.display()
        )
    };
    let marker = b"<AppendedData encoding=\"raw\">";
    let at = bytes
        .windows(marker.len())
        .position(|window| window == marker)
        .ok_or_else(|| bad("no appended data"))?;
    let data = at
        + marker.len()
        + bytes[at + marker.len()..]
            .iter()
            .position(|&b| b == b'_')
            .ok_or_else(|| bad("no data start"))?
        + 1;
    let xml = String::from_utf8_lossy(&bytes[..at]);
    let headers: Vec<ArrayHeader> = xml
        .split("<DataArray")
        .skip(1)
        .map(|tag| {
            let tag = &tag[..tag.find('>').unwrap_or(tag.len())];
            Some(ArrayHeader {
                name: attribute(tag, "Name").unwrap_or_else(|| "Points".into()),
                float: attribute(tag, "type")? == "Float64",
                components: attribute(tag, "NumberOfComponents")
                    .map_or(Some(1), |c| c.parse().ok())?,
                offset: attribute(tag, "offset")?.parse().ok()?,
            })
        })
        .collect::<Option<_>>()
        .ok_or_else(|| bad("a DataArray without type or offset"))?;
    let block = |name: &str, components: usize| -> Result<Vec<f64>, String> {
        let header = headers
            .iter()
            .find(|h| h.name == name && h.float && h.components == components)
            .ok_or_else(|| {
                bad(&format!(
                    "no Float64 array {name} of {components} components"
                ))
            })?;
        let start = data + header.offset;
        let length = bytes
            .get(start..start + 8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")) as usize)
            .ok_or_else(|| bad("truncated"))?;
        let values = bytes
            .get(start + 8..start + 8 + length)
            .ok_or_else(|| bad("truncated"))?;
        Ok(values
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect())
    };
    let triples = |values: Vec<f64>| -> Vec<[f64; 3]> {
        values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
    };
    let snapshot = Snapshot {
        position: triples(block("Points", 3)?),
        diameter: block("diameter", 1)?,
        velocity: triples(block("velocity", 3)?),
    };
    if snapshot.diameter.len() != snapshot.position.len()
        || snapshot.velocity.len() != snapshot.position.len()
    {
        return Err(bad("arrays of different lengths"));
    }
    Ok(snapshot)
}

/// Volume (m^3) of the sphere of radius `radius` centred at `centre` between the heights `low`
/// and `high` (m).
pub fn slab_volume(centre: f64, radius: f64, low: f64, high: f64) -> f64 {
    let z0 = (low - centre).clamp(-radius, radius);
    let z1 = (high - centre).clamp(-radius, radius);
    std::f64::consts::PI * (radius * radius * (z1 - z0) - (z1.powi(3) - z0.powi(3)) / 3.0)
}

/// Time-averaged profiles on slabs of height `dz` from 0 to the top of the box.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FineProfiles {
    /// Slab-centre heights (m).
    pub z: Vec<f64>,
    /// Solid volume fraction (-).
    pub phi: Vec<f64>,
    /// Grain x-velocity (m/s); NaN where no grain ever was.
    pub grain_velocity: Vec<f64>,
    /// Number of snapshots averaged.
    pub snapshots: usize,
}

/// Accumulates snapshots into [`FineProfiles`].
pub struct ProfileAccumulator {
    dz: f64,
    area: f64,
    volume: Vec<f64>,
    momentum: Vec<f64>,
    snapshots: usize,
}

impl ProfileAccumulator {
    /// Slabs of `dz` (m) over a box of horizontal `area` (m^2) and height `height` (m).
    pub fn new(dz: f64, area: f64, height: f64) -> ProfileAccumulator {
        let slabs = (height / dz).ceil() as usize;
        ProfileAccumulator {
            dz,
            area,
            volume: vec![0.0; slabs],
            momentum: vec![0.0; slabs],
            snapshots: 0,
        }
    }

    pub fn add(&mut self, snapshot: &Snapshot) {
        let slabs = self.volume.len();
        for ((position, diameter), velocity) in snapshot
            .position
            .iter()
            .zip(&snapshot.diameter)
            .zip(&snapshot.velocity)
        {
            let radius = 0.5 * diameter;
            let z = position[2];
            let first = ((z - radius) / self.dz).floor().max(0.0) as usize;
            let last = (((z + radius) / self.dz).floor().max(0.0) as usize).min(slabs - 1);
            for k in first..=last {
                let low = k as f64 * self.dz;
                let volume = slab_volume(z, radius, low, low + self.dz);
                self.volume[k] += volume;
                self.momentum[k] += volume * velocity[0];
            }
        }
        self.snapshots += 1;
    }

    pub fn profiles(&self) -> FineProfiles {
        let samples = self.snapshots.max(1) as f64;
        FineProfiles {
            z: (0..self.volume.len())
                .map(|k| (k as f64 + 0.5) * self.dz)
                .collect(),
            phi: self
                .volume
                .iter()
                .map(|v| v / (samples * self.area * self.dz))
                .collect(),
            grain_velocity: self
                .volume
                .iter()
                .zip(&self.momentum)
                .map(|(v, m)| if *v > 0.0 { m / v } else { f64::NAN })
                .collect(),
            snapshots: self.snapshots,
        }
    }
}

/// The particle snapshots of a run directory with their times, from `vtk/particles.pvd`.
pub fn snapshot_times(run: &Path) -> Result<Vec<(f64, std::path::PathBuf)>, String> {
    let path = run.join("vtk").join("particles.pvd");
    let text = std::fs::read_to_string(&path)
        .map_err(|error| format!("cannot read {}: {error}", path.display()))?;
    Ok(text
        .split("<DataSet")
        .skip(1)
        .filter_map(|tag| {
            let time = attribute(tag, "timestep")?.parse().ok()?;
            let file = attribute(tag, "file")?;
            Some((time, run.join("vtk").join(file)))
        })
        .collect())
}

/// Fine profiles averaged over the snapshots of `run` with times in [start, end] (s).
pub fn averaged_profiles(
    run: &Path,
    dz: f64,
    box_size: [f64; 3],
    start: f64,
    end: f64,
) -> Result<FineProfiles, String> {
    let mut accumulator = ProfileAccumulator::new(dz, box_size[0] * box_size[1], box_size[2]);
    for (time, file) in snapshot_times(run)? {
        if time >= start - 1e-9 && time <= end + 1e-9 {
            accumulator.add(&read_snapshot(&file)?);
        }
    }
    if accumulator.snapshots == 0 {
        return Err(format!(
            "{} has no particle snapshot between t = {start} and {end} s (output.vtk_every)",
            run.display()
        ));
    }
    Ok(accumulator.profiles())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slabs_add_up_to_the_sphere_and_a_half_sphere_is_half() {
        let (centre, radius): (f64, f64) = (0.3, 0.1);
        let whole = 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        let parts: f64 = (0..10)
            .map(|k| {
                slab_volume(
                    centre,
                    radius,
                    0.17 + 0.03 * k as f64,
                    0.2 + 0.03 * k as f64,
                )
            })
            .sum();
        assert!((parts - whole).abs() < 1e-15, "{parts} vs {whole}");
        assert!((slab_volume(centre, radius, 0.0, centre) - 0.5 * whole).abs() < 1e-16);
        assert_eq!(slab_volume(centre, radius, 0.5, 0.6), 0.0);
    }

    #[test]
    fn a_lattice_gives_its_solid_fraction_and_velocity() {
        // Simple cubic lattice of spacing s: phi = (pi / 6) D^3 / s^3 on average over a layer.
        let (diameter, spacing, count) = (1e-3, 1.25e-3, 8);
        let mut snapshot = Snapshot::default();
        for i in 0..count {
            for j in 0..count {
                for k in 0..4 {
                    snapshot.position.push([
                        (i as f64 + 0.5) * spacing,
                        (j as f64 + 0.5) * spacing,
                        (k as f64 + 0.5) * spacing,
                    ]);
                    snapshot.diameter.push(diameter);
                    snapshot.velocity.push([0.2 * k as f64, 0.0, 0.0]);
                }
            }
        }
        let side = count as f64 * spacing;
        let mut accumulator = ProfileAccumulator::new(spacing, side * side, 6.0 * spacing);
        accumulator.add(&snapshot);
        accumulator.add(&snapshot);
        let profiles = accumulator.profiles();
        let expected = std::f64::consts::PI / 6.0 * (diameter / spacing).powi(3);
        for k in 0..4 {
            assert!(
                (profiles.phi[k] - expected).abs() < 1e-12,
                "{:?}",
                profiles.phi
            );
            assert!((profiles.grain_velocity[k] - 0.2 * k as f64).abs() < 1e-12);
        }
        assert_eq!(profiles.phi[5], 0.0);
        assert!(profiles.grain_velocity[5].is_nan());
        assert_eq!(profiles.snapshots, 2);
    }

    #[test]
    fn a_snapshot_reads_back_what_the_writer_wrote() {
        use sheetflow::output::vtk::{PointArray, encode_particles};
        let points = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.5]];
        let bytes = encode_particles(
            &points,
            &[
                PointArray::Integer {
                    name: "id",
                    values: vec![7, 8],
                },
                PointArray::Float {
                    name: "diameter",
                    components: 1,
                    values: vec![0.1, 0.2],
                },
                PointArray::Float {
                    name: "velocity",
                    components: 3,
                    values: vec![0.5, 0.0, -1.0, 2.0, 3.0, 4.0],
                },
            ],
        );
        let path = std::env::temp_dir().join(format!("sheetflow-vtu-{}.vtu", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        let snapshot = read_snapshot(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(snapshot.position, points);
        assert_eq!(snapshot.diameter, [0.1, 0.2]);
        assert_eq!(snapshot.velocity, [[0.5, 0.0, -1.0], [2.0, 3.0, 4.0]]);
    }
}
