//! `sheetflow check`: validate a case and print its derived numbers (the grid, the time steps,
//! the grains and their contacts, the coupling, the decomposition over ranks) without running it.

use std::path::Path;

use sheetflow::case::{self, LoadedCase};
use sheetflow::parallel::Decomposition;

use crate::load;

/// Check the case at `path` with its `--set` overrides and print what it derives; with `ranks`
/// (their count and the slabs' axis) also how the grains and the fluid split over them.
pub fn check(
    path: &Path,
    overrides: &[String],
    ranks: Option<(usize, usize)>,
) -> Result<(), String> {
    let loaded = load(path, overrides)?;
    let case = &loaded.case;
    case::memory::check_case_fits(case, &loaded.directory)?;
    let derived = case::derive(case);
    println!(
        "# resolved case ({}), every default filled in",
        path.display()
    );
    println!("{}", case::keys::annotate(&case::to_toml(case)));
    println!("# derived numbers");
    let h = derived.cell_size;
    println!(
        "cells            = {} ({} x {} x {})",
        derived.cell_count, case.domain.cells[0], case.domain.cells[1], case.domain.cells[2]
    );
    println!(
        "cell size (m)    = {:.4e} x {:.4e} x {:.4e}",
        h[0], h[1], h[2]
    );
    println!("kinematic nu     = {:.4e} m^2/s", derived.nu);
    println!(
        "velocity scale   = {:.4e} m/s ({})",
        derived.velocity_scale, derived.velocity_source
    );
    println!("Reynolds number  = {:.4e} (U Lz / nu)", derived.reynolds);
    println!(
        "advective dt     = {:.4e} s at CFL {}",
        derived.advective_dt, case.time.cfl
    );
    if derived.viscous_dt.is_finite() {
        println!("viscous limit dt = {:.4e} s", derived.viscous_dt);
    } else {
        println!(
            "viscous limit dt = none (no explicitly stepped axis along which the flow varies)"
        );
    }
    println!(
        "time step        = {:.4e} s, set by {}",
        derived.dt, derived.dt_reason
    );
    println!(
        "steps to end     = {:.0} (estimate)",
        derived.estimated_steps
    );
    if let Some(delta) = derived.stokes_layer {
        println!(
            "Stokes layer     = {:.4e} m = sqrt(2 nu / omega), {:.1} cells across",
            delta,
            delta / h[2]
        );
    }
    println!(
        "memory (fluid)   = {:.1} MiB",
        derived.memory_bytes / 1048576.0
    );
    print_particles(&loaded, ranks)?;
    if let Some((ranks, axis)) = ranks {
        print_fluid_decomposition(case, ranks, axis);
    }
    println!("flag matrix (x-z section at the first y row, top first):");
    let grid = case::grid(case);
    if grid.n[0] <= 60 && grid.n[2] <= 60 {
        print!("{}", grid.flag_cross_section_xz(1));
    } else {
        println!(
            "  (grid too large to print; faces: {:?})",
            grid.faces.map(|face| face.flag())
        );
    }
    for warning in case::warnings(case) {
        println!("warning: {warning}");
    }
    Ok(())
}

/// The particle part of `check`: counts, contact time, DEM step, sub-steps, overlap.
fn print_particles(loaded: &LoadedCase, ranks: Option<(usize, usize)>) -> Result<(), String> {
    let case = &loaded.case;
    if case.particles.is_none() {
        return Ok(());
    }
    let dem = case::dem::dem_model(case, &loaded.directory)
        .map_err(|error| error.to_string())?
        .expect("the case has particles");
    let contact_time = case::dem::contact_time(case);
    let dem_dt = case::dem::dem_dt(case);
    let derived = case::derive(case);
    println!(
        "particles        = {} ({} mobile, {} fixed)",
        dem.particles.len(),
        dem.particles.mobile_count(),
        dem.particles.len() - dem.particles.mobile_count()
    );
    println!("contact time     = {contact_time:.4e} s (two median grains)");
    println!(
        "DEM step         = {dem_dt:.4e} s = t_c / {:.1}",
        contact_time / dem_dt
    );
    println!(
        "DEM sub-steps    = {:.0} per fluid step (initial)",
        (derived.dt / dem_dt).ceil()
    );
    if let Some(overlap) = case::dem::expected_overlap(case) {
        println!(
            "expected overlap = {:.3} % of D at contact.impact_speed",
            100.0 * overlap
        );
    }
    println!(
        "memory (DEM)     = {:.1} MiB (about 450 bytes per grain)",
        450.0 * dem.particles.len() as f64 / 1048576.0
    );
    if let Some((ranks, axis)) = ranks {
        print_decomposition(&dem, ranks, axis)?;
    }
    print_coupling(case);
    Ok(())
}

/// The decomposition part of `check`: slabs along x, the halo and each rank's grains.
fn print_decomposition(
    dem: &sheetflow::particles::DemModel,
    ranks: usize,
    axis: usize,
) -> Result<(), String> {
    if ranks == 0 {
        return Err(String::from("--ranks must be at least 1"));
    }
    let slabs = Decomposition::new(&dem.domain, axis, ranks);
    let largest_radius = dem.particles.radius.iter().copied().fold(0.0, f64::max);
    let halo = 2.0 * largest_radius + dem.neighbours.skin;
    let census = slabs.census(&dem.particles.position, halo);
    println!("decomposition    = {slabs}");
    println!(
        "halo             = {halo:.4e} m = 2 R_max + skin ({:.2} slab widths)",
        halo / slabs.width()
    );
    for rank in 0..ranks {
        println!(
            "rank {rank:<11} = {} grains owned, {} ghosts, peers {:?}",
            census.owned[rank],
            census.ghosts[rank],
            slabs.peers(rank, halo)
        );
    }
    if slabs.width() < 0.5 * dem.neighbours.skin {
        println!(
            "warning: slabs narrower than half the skin: grains may cross two in one list period"
        );
    }
    Ok(())
}

/// The fluid part of `check --ranks`: its slabs along x, or why it stays whole on every rank.
fn print_fluid_decomposition(case: &case::Case, ranks: usize, axis: usize) {
    let grid = case::grid(case);
    let cut = if axis == 1 {
        Err(String::from("the fluid is cut along x only"))
    } else if case.particles.is_none() {
        sheetflow::fluid::slab::FluidSlabs::new(&grid, ranks, 0).map(|_| ())
    } else {
        let half_width = case::coupling::coupling_parameters(case)
            .map(|parameters| grid.h[0].max(parameters.kernel_width));
        sheetflow::simulation::fluid_cut_with_grains(&grid, half_width, ranks)
    };
    match cut {
        Ok(()) => {
            let widths: Vec<String> = (0..ranks)
                .map(|rank| {
                    let slabs = sheetflow::fluid::slab::FluidSlabs::new(&grid, ranks, rank)
                        .expect("checked above");
                    let modes = slabs.own_y_modes();
                    format!(
                        "rank {rank}: cells {}..{}, y modes {}..{}",
                        slabs.start(),
                        slabs.start() + slabs.count(),
                        modes.start,
                        modes.end
                    )
                })
                .collect();
            println!(
                "fluid slabs      = along x, one ghost layer a side ({} values a field per face); {}",
                (grid.n[1] + 2) * (grid.n[2] + 2),
                widths.join("; ")
            );
        }
        Err(why) => println!("fluid slabs      = none, the fluid is whole on every rank: {why}"),
    }
}

/// The coupling part of `check`: mode, drag law, kernel, and the particle response time the
/// fluid step must resolve.
fn print_coupling(case: &case::Case) {
    let Some(parameters) = case::coupling::coupling_parameters(case) else {
        println!("coupling         = none: particles and fluid do not interact (no [coupling])");
        return;
    };
    let spec = case.particles.as_ref().expect("coupling needs particles");
    let diameter = case::dem::median_diameter(spec);
    let grid = case::grid(case);
    let half_width: Vec<String> = (0..3)
        .map(|d| format!("{:.2}", grid.h[d].max(parameters.kernel_width) / grid.h[d]))
        .collect();
    println!(
        "coupling         = {}, drag {}, added mass C_M = {}, lift {}, lubrication {}",
        toml::Value::try_from(parameters.mode).expect("a name"),
        toml::Value::try_from(parameters.drag).expect("a name"),
        parameters.added_mass,
        parameters.lift,
        case::coupling::lubrication(case).map_or("off".to_string(), |lubrication| format!(
            "for gaps below {:.2e} m",
            lubrication.max_gap
        ))
    );
    println!(
        "kernel           = hat, half-width [{}] cells, cells = [{:.2}, {:.2}, {:.2}] D",
        half_width.join(", "),
        grid.h[0] / diameter,
        grid.h[1] / diameter,
        grid.h[2] / diameter
    );
    let viscosity = case.fluid.viscosity;
    println!(
        "response time    = {:.3e} s = rho_s D^2 / (18 mu) (Stokes)",
        spec.density * diameter * diameter / (18.0 * viscosity)
    );
}
