//! The particle file: one grain per line (id, position, diameter, density, fixed, velocity,
//! angular velocity), a header and a trailer with the number of grains, so that a file cut short
//! is told from a whole one. A case starts from it (`particles.file`) and a run writes it
//! (`particles_final.csv`, the settled bed).

use super::Particles;

/// Column names of the particle file.
pub const PARTICLE_FILE_HEADER: &str = "id,x,y,z,diameter,density,fixed,vx,vy,vz,wx,wy,wz";

/// The trailer that ends a particle file written by sheetflow (since version 0.2.0), with the
/// number of grains above it, so that a file cut short is told from a whole one.
pub const PARTICLE_FILE_TRAILER: &str = "# grains:";

/// The particle file: one CSV row per grain, then the trailer `# grains: N`.
pub fn write_particle_file(particles: &Particles) -> String {
    let mut text = String::from(PARTICLE_FILE_HEADER);
    text.push('\n');
    for i in 0..particles.len() {
        let [x, y, z] = particles.position[i];
        let [vx, vy, vz] = particles.velocity[i];
        let [wx, wy, wz] = particles.angular_velocity[i];
        let diameter = 2.0 * particles.radius[i];
        let density = particles.mass[i] / (std::f64::consts::PI / 6.0 * diameter.powi(3));
        text.push_str(&format!(
            "{},{x:.17e},{y:.17e},{z:.17e},{diameter:.17e},{density:.17e},{},{vx:.17e},{vy:.17e},{vz:.17e},{wx:.17e},{wy:.17e},{wz:.17e}\n",
            particles.id[i],
            particles.fixed[i] as u8
        ));
    }
    text.push_str(&format!("{PARTICLE_FILE_TRAILER} {}\n", particles.len()));
    text
}

/// Read a particle file; errors name the line and the column.
pub fn read_particle_file(text: &str) -> Result<Particles, String> {
    read_particle_file_with_lines(text).map(|(particles, _)| particles)
}

/// [`read_particle_file`] with the line (1-based) of each grain, for messages about a grain.
/// Lines that begin with `#` are comments. A file that ends with the trailer
/// ([`PARTICLE_FILE_TRAILER`]) must hold as many grains as it says; a file without one (written
/// by hand, or before version 0.2.0) must end its last line, so that a file cut inside a
/// value is refused.
pub fn read_particle_file_with_lines(text: &str) -> Result<(Particles, Vec<usize>), String> {
    let trailer = text
        .lines()
        .rev()
        .find(|line| !line.trim().is_empty())
        .and_then(|line| line.trim().strip_prefix(PARTICLE_FILE_TRAILER));
    if trailer.is_none() && !text.is_empty() && !text.ends_with('\n') {
        return Err(format!(
            "the file ends inside line {} (no line end after it, and no trailer \
             `{PARTICLE_FILE_TRAILER} N`): it looks cut short; end the last line if it is whole",
            text.lines().count()
        ));
    }
    let (particles, lines) = read_rows(text)?;
    if let Some(count) = trailer {
        let declared: usize = count.trim().parse().map_err(|_| {
            format!("the trailer `{PARTICLE_FILE_TRAILER}{count}` does not give a count")
        })?;
        if declared != particles.len() {
            return Err(format!(
                "the file declares {declared} grains in its trailer but holds {}: it is \
                 damaged or was cut and mended",
                particles.len()
            ));
        }
    }
    if text.contains(PARTICLE_FILE_TRAILER) && trailer.is_none() {
        return Err(format!(
            "the trailer `{PARTICLE_FILE_TRAILER} N` is not the file's last line: rows follow it"
        ));
    }
    Ok((particles, lines))
}

/// The grain rows of a particle file and their lines.
fn read_rows(text: &str) -> Result<(Particles, Vec<usize>), String> {
    let mut grain_lines = Vec::new();
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, header)) if header.trim() == PARTICLE_FILE_HEADER => {}
        _ => {
            return Err(format!(
                "line 1: expected the header `{PARTICLE_FILE_HEADER}`"
            ));
        }
    }
    let columns: Vec<&str> = PARTICLE_FILE_HEADER.split(',').collect();
    let mut particles = Particles::default();
    let mut ids = std::collections::HashSet::new();
    for (number, line) in lines {
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != columns.len() {
            return Err(format!(
                "line {}: {} values, expected {}",
                number + 1,
                fields.len(),
                columns.len()
            ));
        }
        let id: u64 = fields[0].parse().map_err(|_| {
            format!(
                "line {}: id `{}` is not a non-negative integer",
                number + 1,
                fields[0]
            )
        })?;
        if !ids.insert(id) {
            return Err(format!("line {}: id {id} appears twice", number + 1));
        }
        let mut values = [0.0; 13];
        for (c, field) in fields.iter().enumerate().skip(1) {
            values[c] = field
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "line {}: {} = `{field}` is not a finite number",
                        number + 1,
                        columns[c]
                    )
                })?;
        }
        if values[4] <= 0.0 || values[5] <= 0.0 {
            return Err(format!(
                "line {}: diameter and density must be positive",
                number + 1
            ));
        }
        if values[6] != 0.0 && values[6] != 1.0 {
            return Err(format!("line {}: fixed must be 0 or 1", number + 1));
        }
        particles.push(
            id,
            [values[1], values[2], values[3]],
            values[4],
            values[5],
            values[6] == 1.0,
        );
        let last = particles.len() - 1;
        particles.velocity[last] = [values[7], values[8], values[9]];
        particles.angular_velocity[last] = [values[10], values[11], values[12]];
        grain_lines.push(number + 1);
    }
    Ok((particles, grain_lines))
}
