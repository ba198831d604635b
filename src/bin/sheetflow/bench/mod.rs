//! Throughput benchmarks (`sheetflow bench`): wall time of full fluid steps (predictor +
//! projection) on standard grids, reported as one line each in the form of docs/design.md §3.

use std::time::Instant;

use sheetflow::communicator::{Communicator, SingleProcess};
use sheetflow::coupling::drag::DragModel;
use sheetflow::coupling::{Coupling, CouplingMode, CouplingParameters, PorosityRate, SeenFluid};
use sheetflow::fluid::pressure::SolverChoice;
use sheetflow::fluid::turbulence::{Turbulence, TurbulenceConstants};
use sheetflow::fluid::{FluidModel, FluidParameters, VerticalDiffusion};
use sheetflow::forcing::{BodyForce, Forcing};
use sheetflow::grid::{BoundaryKind, Grid};
use sheetflow::particles::bed::{self, Random, SizeDistribution};
use sheetflow::particles::contact::{ContactModel, LinearSpringDashpot};
use sheetflow::particles::{DemModel, ParticleBox, Particles};
use sheetflow::simulation::{PhaseTimes, Simulation, StepPolicy, StepTimes};

pub mod ranks;

/// One benchmark result.
#[derive(Clone, Debug)]
pub struct BenchResult {
    pub name: String,
    pub cells: [usize; 3],
    pub label: String,
    pub threads: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    pub mean_pressure_iterations: f64,
    /// Grains (0 for a fluid benchmark) and DEM steps taken over the timed interval.
    pub particles: usize,
    pub particle_steps: f64,
}

impl BenchResult {
    /// Cell updates per second of wall time.
    pub fn cell_steps_per_second(&self) -> f64 {
        (self.cells.iter().product::<usize>() as f64) * self.steps as f64 / self.wall_seconds
    }

    /// The `NAME key=value ...` line.
    pub fn line(&self) -> String {
        if self.name == "dem" {
            return format!(
                "dem particles={} {} threads={} steps={} wall_s={:.3} particle_steps_per_s={:.4e}",
                self.particles,
                self.label,
                self.threads,
                self.steps,
                self.wall_seconds,
                self.particle_steps / self.wall_seconds
            );
        }
        if self.name == "sheetflow" {
            return format!(
                "sheetflow particles={} cells={}x{}x{} {} threads={} steps={} wall_s={:.3} \
                 particle_steps_per_s={:.4e}",
                self.particles,
                self.cells[0],
                self.cells[1],
                self.cells[2],
                self.label,
                self.threads,
                self.steps,
                self.wall_seconds,
                self.particle_steps / self.wall_seconds
            );
        }
        if self.name == "coupled" {
            return format!(
                "coupled particles={} cells={}x{}x{} {} threads={} steps={} wall_s={:.3} \
                 ms_per_step={:.3} cell_steps_per_s={:.4e} particle_steps_per_s={:.4e}",
                self.particles,
                self.cells[0],
                self.cells[1],
                self.cells[2],
                self.label,
                self.threads,
                self.steps,
                self.wall_seconds,
                1e3 * self.wall_seconds / self.steps as f64,
                self.cell_steps_per_second(),
                self.particle_steps / self.wall_seconds
            );
        }
        format!(
            "{} cells={}x{}x{} case={} threads={} steps={} wall_s={:.3} ms_per_step={:.3} \
             pressure_iterations={:.1} cell_steps_per_s={:.4e}",
            self.name,
            self.cells[0],
            self.cells[1],
            self.cells[2],
            self.label,
            self.threads,
            self.steps,
            self.wall_seconds,
            1e3 * self.wall_seconds / self.steps as f64,
            self.mean_pressure_iterations,
            self.cell_steps_per_second()
        )
    }
}

/// `share_NAME=...` for each phase of [`PhaseTimes::since`]: its share of `wall_seconds`.
fn share_fields(before: &PhaseTimes, after: &PhaseTimes, wall_seconds: f64) -> String {
    let phases = after.since(before, wall_seconds);
    let fields: Vec<String> = phases
        .iter()
        .map(|(name, seconds)| format!("share_{name}={:.3}", seconds / wall_seconds))
        .collect();
    fields.join(" ")
}

/// A sheared, perturbed channel flow on `cells` with porosity 1 or a bed-like variable porosity.
fn benchmark_model(
    cells: [usize; 3],
    size: [f64; 3],
    variable_porosity: bool,
    faces: [BoundaryKind; 6],
) -> FluidModel {
    let grid = Grid::new(size, cells, faces);
    let parameters = FluidParameters {
        density: 998.0,
        viscosity: 1e-3,
        turbulence: Turbulence::None,
        turbulence_constants: TurbulenceConstants::STANDARD,
        solver: SolverChoice::Auto,
        pressure_tolerance: 1e-8,
        vertical_diffusion: VerticalDiffusion::Explicit,
    };
    let mut model = FluidModel::new(grid, parameters);
    let [lx, ly, lz] = size;
    let kx = std::f64::consts::TAU / lx;
    let ky = std::f64::consts::TAU / ly;
    if variable_porosity {
        // A bed in the lower quarter whose solid fraction varies along x and y.
        model.set_porosity(|x, y, z| {
            let bed = 0.5 * (1.0 - ((z - 0.25 * lz) / (0.05 * lz)).tanh());
            1.0 - 0.4 * bed * (1.0 + 0.25 * (kx * x).sin() * (ky * y).cos())
        });
    }
    model
        .set_velocity(|component, [x, y, z]| {
            let shear = 0.1 * z / lz;
            let wave =
                0.01 * (kx * x).sin() * (ky * y).cos() * (std::f64::consts::PI * z / lz).sin();
            match component {
                0 => shear + wave,
                1 => wave,
                _ => 0.5 * wave,
            }
        })
        .expect("the benchmark's initial projection converges");
    model
}

/// Time `steps` fluid steps after two warm-up steps.
/// Time `steps` fluid steps of `model` (cut into slabs when `comm` has several ranks).
fn time_steps(
    name: &str,
    label: &str,
    model: FluidModel,
    steps: u64,
    comm: &dyn Communicator,
) -> BenchResult {
    let cells = model.grid.n;
    let mut model = if comm.size() > 1 {
        model
            .slab_on(comm)
            .expect("the benchmark grids have more cells along x than ranks")
    } else {
        model
    };
    let dt = 0.2 * model.grid.h[0] / 0.12;
    for _ in 0..2 {
        model
            .step_on(dt, 1e-3, comm)
            .expect("benchmark pressure solve converges");
    }
    let mut iterations = 0usize;
    let start = Instant::now();
    for _ in 0..steps {
        model
            .step_on(dt, 1e-3, comm)
            .expect("benchmark pressure solve converges");
        iterations += model.last_solve.iterations;
    }
    let label = if comm.size() > 1 {
        format!("{label} ranks={}", comm.size())
    } else {
        label.to_string()
    };
    BenchResult {
        name: name.to_string(),
        cells,
        label,
        threads: rayon::current_num_threads(),
        steps,
        wall_seconds: start.elapsed().as_secs_f64(),
        mean_pressure_iterations: iterations as f64 / steps as f64,
        particles: 0,
        particle_steps: 0.0,
    }
}

/// The fluid benchmarks: 128x16x64 and 256x32x128 with eps = 1 and variable eps, and the
/// 100 x 20 x 50 grid of the OpenFOAM peer case (walls on the 20-cell axis, periodic otherwise).
pub fn fluid(report: &mut dyn FnMut(&BenchResult)) {
    fluid_on(report, &SingleProcess);
}

/// [`fluid`] on the ranks of `comm`, the fluid cut into slabs along x (every rank together;
/// each reports its own timing of the whole grid's cell-steps).
pub fn fluid_on(report: &mut dyn FnMut(&BenchResult), comm: &dyn Communicator) {
    let wall = BoundaryKind::NoSlip {
        wall_velocity: [0.0; 3],
    };
    let channel = [
        BoundaryKind::Periodic,
        BoundaryKind::Periodic,
        BoundaryKind::FreeSlip,
        BoundaryKind::FreeSlip,
        wall,
        BoundaryKind::Pressure,
    ];
    for (cells, steps) in [([128, 16, 64], 40), ([256, 32, 128], 8)] {
        let size = [0.05, 0.05 * cells[1] as f64 / cells[0] as f64, 0.025];
        for variable in [false, true] {
            let label = if variable {
                "variable_eps"
            } else {
                "uniform_eps"
            };
            let model = benchmark_model(cells, size, variable, channel);
            report(&time_steps("fluid", label, model, steps, comm));
        }
    }
    // OpenFOAM's channel: 100 (x, cyclic) x 20 (wall-normal) x 50 (cyclic) cells.
    let peer = [
        BoundaryKind::Periodic,
        BoundaryKind::Periodic,
        BoundaryKind::Periodic,
        BoundaryKind::Periodic,
        wall,
        wall,
    ];
    let model = benchmark_model([100, 50, 20], [0.1, 0.05, 0.02], false, peer);
    report(&time_steps(
        "fluid",
        "openfoam_channel_grid",
        model,
        60,
        comm,
    ));
}

/// The peer benchmark's grains and contact law (shared/peers/lammps/params.lmp): 0.2 mm quartz,
/// kn = 10 N/m, kt = 2/7 kn, e = 0.9, mu = 0.4.
fn peer_law() -> ContactModel {
    ContactModel::Linear(LinearSpringDashpot::new(
        10.0,
        10.0 * 2.0 / 7.0,
        0.9,
        0.9,
        0.4,
    ))
}

const PEER_DIAMETER: f64 = 2e-4;
const PEER_DENSITY: f64 = 2650.0;

/// A settled bed of 10^4 grains on a 5 mm x 2.5 mm periodic floor (the peer bed's areal density).
pub fn settled_tile() -> DemModel {
    let domain = ParticleBox::periodic_over_floor([5e-3, 2.5e-3, 0.02]);
    let mut particles = Particles::default();
    let mut random = Random::new(4928459);
    bed::random_insertion(
        &mut particles,
        &domain,
        &SizeDistribution::Uniform(PEER_DIAMETER),
        PEER_DENSITY,
        10_000,
        [1.1e-4, 10e-3],
        &mut random,
    )
    .expect("the peer insertion region holds 10^4 grains");
    particles.sort_spatially(PEER_DIAMETER);
    let mut model = DemModel::new(particles, domain, peer_law(), 0.1 * PEER_DIAMETER);
    let dt = model.contact_time(0.0) / 10.0;
    bed::settle(&mut model, dt, 60.0, 1e-5, 0.04, 0.2);
    model
}

/// Copy a bed `tiles[0] x tiles[1]` times over the floor.
pub fn tile(model: &DemModel, tiles: [usize; 2]) -> DemModel {
    let source = &model.particles;
    let mut particles = Particles::default();
    let size = model.domain.size;
    let mut id = 0;
    for ty in 0..tiles[1] {
        for tx in 0..tiles[0] {
            for i in 0..source.len() {
                let [x, y, z] = source.position[i];
                let position = [x + tx as f64 * size[0], y + ty as f64 * size[1], z];
                particles.push(
                    id,
                    position,
                    2.0 * source.radius[i],
                    PEER_DENSITY,
                    source.fixed[i],
                );
                id += 1;
            }
        }
    }
    let mut domain = model.domain.clone();
    domain.size = [
        size[0] * tiles[0] as f64,
        size[1] * tiles[1] as f64,
        size[2],
    ];
    particles.sort_spatially(PEER_DIAMETER);
    DemModel::new(particles, domain, model.law, model.neighbours.skin)
}

/// The DEM benchmark: a settled dense bed of 10^4, 2 x 10^4 (the size of the LAMMPS peer bed),
/// 10^5 and 10^6 grains (0.2 mm, periodic x and y, the peer parameters, dt = t_c/50), timed over
/// steps after a warm-up; then the cost of
/// one neighbour-list build, which sets the cost of runs whose grains move fast (sheet flow
/// rebuilds every few steps).
pub fn dem(report: &mut dyn FnMut(&BenchResult), largest: usize) {
    let tile_bed = settled_tile();
    // 3000 steps on the 10^4 bed and on two of its tiles — the LAMMPS peer bed's 20 000 grains
    // on 5 x 5 mm — as the peer input times.
    for (tiles, steps) in [
        ([1, 1], 3000),
        ([1, 2], 3000),
        ([2, 5], 300),
        ([10, 10], 30),
    ] {
        let mut model = tile(&tile_bed, tiles);
        if model.particles.len() > largest {
            break;
        }
        let dt = model.contact_time(0.0) / 50.0;
        model.advance(dt, 50);
        let builds = model.neighbours.builds;
        let times = |model: &DemModel| PhaseTimes {
            dem: model.times,
            step: StepTimes::default(),
        };
        let times_before = times(&model);
        let start = Instant::now();
        model.advance(dt, steps);
        let wall_seconds = start.elapsed().as_secs_f64();
        let shares = share_fields(&times_before, &times(&model), wall_seconds);
        let count = model.particles.len();
        let builds_timed = 3;
        let start = Instant::now();
        for _ in 0..builds_timed {
            model.neighbours.build(&model.particles, &model.domain);
        }
        let build_seconds = start.elapsed().as_secs_f64() / builds_timed as f64;
        let bytes = Particles::bytes_per_particle() * count
            + model.neighbours.memory_bytes()
            + 24 * 5 * count;
        report(&BenchResult {
            name: "dem".into(),
            cells: [count, 1, 1],
            particles: count,
            particle_steps: (count as u64 * steps) as f64,
            label: format!(
                "case=settled_bed contacts_per_particle={:.2} listed_pairs_per_particle={:.2} \
                 rebuilds={} bytes_per_particle={} list_build_ns_per_particle={:.0} {}",
                2.0 * model.statistics.pair_contacts as f64 / count as f64,
                model.neighbours.pair_count() as f64 / count as f64,
                model.neighbours.builds - builds - builds_timed,
                bytes / count,
                1e9 * build_seconds / count as f64,
                shares
            ),
            threads: rayon::current_num_threads(),
            steps,
            wall_seconds,
            mean_pressure_iterations: 0.0,
        });
    }
}

/// The coupled benchmark: the settled 10^4-grain peer bed (0.2 mm, 5 x 2.5 mm floor) in water,
/// 20 mm deep on cells of 0.5 mm (2.5 D, 10 x 5 x 40), four-way coupled with Koch–Hill drag and
/// driven by a = 1 m/s^2; fluid step 1e-4 s, DEM step t_c/50. Reports the fluid step's wall time
/// with everything in it (porosity, exchange, projection, DEM sub-steps) and the DEM
/// particle-steps per second of wall time.
pub fn coupled(report: &mut dyn FnMut(&BenchResult)) {
    coupled_on(report, &SingleProcess);
}

/// [`coupled`] on the ranks of `comm`, the grains in slabs along x (`sheetflow::parallel`); rank 0
/// reports, with the slowest rank's wall time.
pub fn coupled_on(report: &mut dyn FnMut(&BenchResult), comm: &dyn Communicator) {
    let dem = settled_tile();
    let wall = BoundaryKind::NoSlip {
        wall_velocity: [0.0; 3],
    };
    let periodic = BoundaryKind::Periodic;
    let grid = Grid::new(
        dem.domain.size,
        [10, 5, 40],
        [
            periodic,
            periodic,
            periodic,
            periodic,
            wall,
            BoundaryKind::Pressure,
        ],
    );
    let fluid = FluidModel::new(
        grid.clone(),
        FluidParameters {
            density: 998.0,
            viscosity: 1e-3,
            turbulence: Turbulence::None,
            turbulence_constants: TurbulenceConstants::STANDARD,
            solver: SolverChoice::Auto,
            pressure_tolerance: 1e-8,
            vertical_diffusion: VerticalDiffusion::Explicit,
        },
    );
    let dt = COUPLED_FLUID_STEP;
    let count = dem.particles.len();
    let mut simulation = coupled_simulation(fluid, dem, 1.0, 1.0 / 50.0);
    if comm.size() > 1 {
        simulation
            .model
            .decompose(comm)
            .expect("the benchmark bed decomposes");
    }
    let step = |simulation: &mut Simulation| {
        let target = simulation.model.fluid.time + dt;
        simulation
            .step_towards_on(target, comm)
            .expect("the coupled benchmark steps");
    };
    for _ in 0..3 {
        step(&mut simulation);
    }
    let dem_steps =
        |simulation: &Simulation| simulation.model.dem.as_ref().map_or(0, |dem| dem.steps);
    let (steps, first) = (20, dem_steps(&simulation));
    let start = Instant::now();
    for _ in 0..steps {
        step(&mut simulation);
    }
    let wall_seconds = comm.max(start.elapsed().as_secs_f64());
    let substeps = (dem_steps(&simulation) - first) / steps;
    if comm.rank() != 0 {
        return;
    }
    let ranks = if comm.size() > 1 {
        format!(" ranks={}", comm.size())
    } else {
        String::new()
    };
    report(&BenchResult {
        name: "coupled".into(),
        cells: grid.n,
        label: format!("case=settled_bed_in_water{ranks} dem_substeps={substeps}"),
        threads: rayon::current_num_threads(),
        steps,
        wall_seconds,
        mean_pressure_iterations: 0.0,
        particles: count,
        particle_steps: (count as u64 * substeps * steps) as f64,
    });
}

/// The sheet-flow benchmark: the settled 10^4-grain bed of [`coupled`] with contacts as stiff as
/// the sheet-flow cases' (k_n = 50 N/m, e = 0.9, mu = 0.4, a Verlet skin of 0.25 D, DEM step
/// t_c/20), under 20 mm of water on cells of 2.5 D with the mixing-length closure and a
/// free-slip lid, timed twice over the same number of fluid steps:
///
/// - `state=rest`: bed and water at rest;
/// - `state=crest`: the crest of the oscillatory case (U0 = 1.5 m/s, zero acceleration): the
///   water at 1.5 m/s above the bed, falling linearly to rest 15 D below its top, and the grains
///   of that sheet moving with the water plus a random 0.1 m/s in each direction (the top
///   layer at up to 1.5 m/s over a bed at rest).
///
/// Each line gives the coupled particle-steps per second, the list builds per 1000 DEM steps
/// and the share of the wall time in each phase; the crest line also its rate over the rest's.
pub fn sheetflow(report: &mut dyn FnMut(&BenchResult)) {
    let tile = settled_tile();
    let mut rest_rate = None;
    for crest in [false, true] {
        let mut simulation = sheetflow_simulation(&tile, crest);
        let dt = COUPLED_FLUID_STEP;
        let step = |simulation: &mut Simulation| {
            let target = simulation.model.fluid.time + dt;
            simulation
                .step_towards(target)
                .expect("the sheet-flow benchmark steps");
        };
        for _ in 0..2 {
            step(&mut simulation);
        }
        let dem = |simulation: &Simulation| {
            let dem = simulation
                .model
                .dem
                .as_ref()
                .expect("the benchmark has grains");
            (dem.steps, dem.neighbours.builds)
        };
        let (steps_before, builds_before) = dem(&simulation);
        let times_before = simulation.phase_times();
        let fluid_steps = 20;
        let start = Instant::now();
        for _ in 0..fluid_steps {
            step(&mut simulation);
        }
        let wall_seconds = start.elapsed().as_secs_f64();
        let (steps_after, builds_after) = dem(&simulation);
        let shares = share_fields(&times_before, &simulation.phase_times(), wall_seconds);
        let dem_steps = steps_after - steps_before;
        let count = simulation
            .model
            .dem
            .as_ref()
            .map_or(0, |dem| dem.particles.len());
        let rate = (count as u64 * dem_steps) as f64 / wall_seconds;
        let fastest = simulation.model.dem.as_ref().map_or(0.0, |dem| {
            dem.particles
                .velocity
                .iter()
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                .fold(0.0, f64::max)
        });
        let versus_rest = match rest_rate {
            Some(rest) => format!(" rate_over_rest={:.2}", rate / rest),
            None => String::new(),
        };
        rest_rate.get_or_insert(rate);
        report(&BenchResult {
            name: "sheetflow".into(),
            cells: simulation.model.fluid.grid.n,
            label: format!(
                "state={} fastest_grain_m_per_s={fastest:.2} dem_steps={dem_steps} \
                 list_builds_per_1000_steps={:.1} {shares}{versus_rest}",
                if crest { "crest" } else { "rest" },
                1000.0 * (builds_after - builds_before) as f64 / dem_steps as f64,
            ),
            threads: rayon::current_num_threads(),
            steps: fluid_steps,
            wall_seconds,
            mean_pressure_iterations: 0.0,
            particles: count,
            particle_steps: rate * wall_seconds,
        });
    }
}

/// The sheet-flow benchmark's coupled simulation over the settled `tile`, at rest or at the
/// crest (see [`sheetflow`]).
fn sheetflow_simulation(tile: &DemModel, crest: bool) -> Simulation {
    let law = ContactModel::Linear(LinearSpringDashpot::new(
        50.0,
        50.0 * 2.0 / 7.0,
        0.9,
        0.9,
        0.4,
    ));
    let mut dem = DemModel::new(
        tile.particles.clone(),
        tile.domain.clone(),
        law,
        0.25 * PEER_DIAMETER,
    );
    let size = [dem.domain.size[0], dem.domain.size[1], 0.02];
    let free_stream = 1.5;
    let mut heights: Vec<f64> = dem.particles.position.iter().map(|p| p[2]).collect();
    heights.sort_by(f64::total_cmp);
    let bed_top = heights[heights.len() * 98 / 100];
    let sheet_bottom = bed_top - 15.0 * PEER_DIAMETER;
    let profile =
        move |z: f64| free_stream * ((z - sheet_bottom) / (bed_top - sheet_bottom)).clamp(0.0, 1.0);
    if crest {
        let mut random = Random::new(20261216);
        let particles = &mut dem.particles;
        for i in 0..particles.len() {
            let z = particles.position[i][2];
            if z > sheet_bottom {
                let mut fluctuation = || 0.1 * (2.0 * random.uniform() - 1.0);
                particles.velocity[i] = [profile(z) + fluctuation(), fluctuation(), fluctuation()];
            }
        }
    }
    let wall = BoundaryKind::NoSlip {
        wall_velocity: [0.0; 3],
    };
    let periodic = BoundaryKind::Periodic;
    let grid = Grid::new(
        size,
        [10, 5, 40],
        [
            periodic,
            periodic,
            periodic,
            periodic,
            wall,
            BoundaryKind::FreeSlip,
        ],
    );
    let mut fluid = FluidModel::new(
        grid.clone(),
        FluidParameters {
            density: 998.0,
            viscosity: 1e-3,
            turbulence: Turbulence::MixingLength,
            turbulence_constants: TurbulenceConstants::STANDARD,
            solver: SolverChoice::Auto,
            pressure_tolerance: 1e-8,
            vertical_diffusion: VerticalDiffusion::Explicit,
        },
    );
    if crest {
        fluid
            .set_velocity(|component, [_, _, z]| if component == 0 { profile(z) } else { 0.0 })
            .expect("the benchmark's initial projection converges");
    }
    coupled_simulation(fluid, dem, 0.0, 1.0 / 20.0)
}

/// Fluid step of the coupled benchmarks (s).
const COUPLED_FLUID_STEP: f64 = 1e-4;

/// `dem` four-way coupled (Koch–Hill drag, a one-cell kernel, added mass 0.5) to `fluid`,
/// driven by `acceleration` (m/s^2 along x), with fluid steps of [`COUPLED_FLUID_STEP`] and DEM
/// steps of `dem_fraction` of the contact time.
fn coupled_simulation(
    fluid: FluidModel,
    dem: DemModel,
    acceleration: f64,
    dem_fraction: f64,
) -> Simulation {
    let grid = fluid.grid.clone();
    let body_force = BodyForce {
        forcing: Forcing::Constant { acceleration },
        mean_acceleration: 0.0,
        slope: 0.0,
    };
    let policy = StepPolicy::Fixed(COUPLED_FLUID_STEP);
    let mut simulation = Simulation::new(fluid, body_force, 1.0, policy);
    simulation.model.dem_dt = dem_fraction * dem.contact_time(0.0);
    simulation.model.dem = Some(dem);
    simulation.model.coupling = Some(Coupling::new(
        &grid,
        CouplingParameters {
            drag: DragModel::KochHill,
            mode: CouplingMode::FourWay,
            kernel_width: 0.0,
            seen_fluid: SeenFluid::Kernel,
            porosity_rate: PorosityRate::PreviousStep,
            min_porosity: 0.25,
            added_mass: 0.5,
            lift: false,
            drag_factor: 1.0,
            dispersion_seed: None,
        },
    ));
    simulation
}
