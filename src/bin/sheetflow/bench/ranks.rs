//! The decomposed DEM benchmark (`sheetflow bench ranks`, and `bench dem` under `mpirun` with
//! more than one rank): the settled peer bed of [`super::settled_tile`] on slabs along x, at
//! rest and sheared, with the communication each rank does per step (the inputs of the
//! communication model in docs/parallel.md).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use super::{BenchResult, settled_tile, tile};
use sheetflow::communicator::Communicator;
use sheetflow::output::write_atomic;
use sheetflow::parallel::DecomposedDem;
use sheetflow::particles::DemModel;

/// What `bench ranks` times.
#[derive(Clone, Debug, Default)]
pub struct RankBench {
    /// Beds grow with the rank count (10^4 grains per rank) instead of 2 x 10^4 in all.
    pub weak: bool,
    /// Timed steps of each state (default 1000).
    pub steps: Option<u64>,
    /// Where rank 0 writes every grain's id and position after the sheared run.
    pub positions: Option<std::path::PathBuf>,
}

/// The sheared state: every grain moves along x at a speed growing linearly with height, 0 at
/// the floor and 0.5 m/s at the top of the bed, so that grains cross slab faces and collide.
pub fn shear(model: &mut DemModel) {
    let top = model
        .particles
        .position
        .iter()
        .map(|p| p[2])
        .fold(0.0, f64::max);
    for (velocity, position) in model
        .particles
        .velocity
        .iter_mut()
        .zip(&model.particles.position)
    {
        *velocity = [0.5 * position[2] / top, 0.0, 0.0];
    }
}

/// The decomposed benchmark on the ranks of `comm`; rank 0 reports.
pub fn ranks(report: &mut dyn FnMut(&BenchResult), comm: &dyn Communicator, options: &RankBench) {
    let settled = settled_tile();
    let tiles = if options.weak {
        [comm.size(), 1]
    } else {
        [2, 1]
    };
    for sheared in [false, true] {
        let mut model = tile(&settled, tiles);
        if sheared {
            shear(&mut model);
        }
        let label = if sheared { "sheared" } else { "rest" };
        let steps = options.steps.unwrap_or(1000);
        let result = time_decomposed(model, comm, steps, label);
        if comm.rank() == 0 {
            report(&result.0);
        }
        if let (true, Some(path)) = (sheared, &options.positions) {
            write_positions(&result.1, comm, path);
        }
    }
}

/// `bench dem` on more than one rank: the same beds and steps as the undivided benchmark, at
/// rest.
pub fn dem(report: &mut dyn FnMut(&BenchResult), comm: &dyn Communicator, largest: usize) {
    let settled = settled_tile();
    for (tiles, steps) in [
        ([1, 1], 3000),
        ([1, 2], 3000),
        ([2, 5], 300),
        ([10, 10], 30),
    ] {
        let model = tile(&settled, tiles);
        if model.particles.len() > largest {
            break;
        }
        let (result, _) = time_decomposed(model, comm, steps, "settled_bed");
        if comm.rank() == 0 {
            report(&result);
        }
    }
}

/// Time `steps` of `model` on the ranks after 50 steps of warm-up, dt = t_c / 50.
fn time_decomposed(
    model: DemModel,
    comm: &dyn Communicator,
    steps: u64,
    state: &str,
) -> (BenchResult, DecomposedDem) {
    let count = model.particles.len();
    let dt = model.contact_time(0.0) / 50.0;
    let mut decomposed = DecomposedDem::new(model, 0, comm);
    decomposed.advance(dt, 50, comm);
    let traffic_before = decomposed.slabs.traffic;
    comm.any(false);
    let start = Instant::now();
    decomposed.advance(dt, steps, comm);
    let wall_seconds = comm.max(start.elapsed().as_secs_f64());
    let traffic = decomposed.slabs.traffic;
    let per_step = |value: f64| value / steps as f64;
    let mut totals = [
        decomposed.ghost_count() as f64,
        per_step((traffic.messages - traffic_before.messages) as f64),
        per_step(8.0 * (traffic.values - traffic_before.values) as f64),
        (traffic.migrated - traffic_before.migrated) as f64,
        traffic.seconds - traffic_before.seconds,
    ];
    comm.sum(&mut totals);
    let ranks = comm.size() as f64;
    let [ghosts, messages, bytes, migrated, seconds] = totals;
    let rebuilds = traffic.rebuilds - traffic_before.rebuilds;
    let mut label = format!("case={state} ranks={}", comm.size());
    let _ = write!(
        label,
        " ghosts_per_rank={:.0} messages_per_step_per_rank={:.2} bytes_per_step_per_rank={:.0} \
         migrations_per_1000_steps={:.1} rebuilds={rebuilds} share_communication={:.3}",
        ghosts / ranks,
        messages / ranks,
        bytes / ranks,
        1000.0 * migrated / steps as f64,
        seconds / ranks / wall_seconds
    );
    let result = BenchResult {
        name: "dem".into(),
        cells: [count, 1, 1],
        particles: count,
        particle_steps: (count as u64 * steps) as f64,
        label,
        threads: rayon::current_num_threads(),
        steps,
        wall_seconds,
        mean_pressure_iterations: 0.0,
    };
    (result, decomposed)
}

/// Rank 0 writes `id,x,y,z` of every grain, sorted by id, with every digit (shortest
/// round-trip form).
fn write_positions(decomposed: &DecomposedDem, comm: &dyn Communicator, path: &Path) {
    let grains = decomposed.gather(comm);
    if comm.rank() != 0 {
        return;
    }
    let mut text = String::from("id,x,y,z\n");
    for grain in grains {
        let [x, y, z] = grain.position;
        let _ = writeln!(text, "{},{x:?},{y:?},{z:?}", grain.id);
    }
    write_atomic(path, text.as_bytes()).expect("the positions file can be written");
}

/// The cost of one message on this machine (`bench messages`, on two or more ranks): ranks
/// 2k and 2k + 1 exchange messages of growing size, and all ranks take the one-value
/// reduction each DEM step ends with. Prints `messages bytes=B microseconds=T` lines, the
/// inputs `t = alpha + B / bandwidth` of the communication model (docs/parallel.md).
pub fn messages(comm: &dyn Communicator) {
    let rank = comm.rank();
    let partner = rank ^ 1;
    let paired = partner < comm.size();
    for values in [0usize, 1, 16, 128, 1024, 8192, 65536, 524288] {
        let repeats = (200_000 / (values + 100)).clamp(20, 2000);
        let message = vec![vec![1.0; values]];
        let peers: Vec<usize> = if paired { vec![partner] } else { Vec::new() };
        let messages: Vec<Vec<f64>> = if paired { message } else { Vec::new() };
        comm.any(false);
        let start = Instant::now();
        for _ in 0..repeats {
            comm.exchange(&peers, &messages);
        }
        let seconds = comm.max(start.elapsed().as_secs_f64()) / repeats as f64;
        if rank == 0 {
            println!(
                "messages ranks={} bytes={} microseconds={:.2}",
                comm.size(),
                8 * values,
                1e6 * seconds
            );
        }
    }
    let repeats = 2000;
    let start = Instant::now();
    for _ in 0..repeats {
        comm.any(false);
    }
    let seconds = comm.max(start.elapsed().as_secs_f64()) / repeats as f64;
    if rank == 0 {
        println!(
            "messages ranks={} reduction=any microseconds={:.2}",
            comm.size(),
            1e6 * seconds
        );
    }
}
