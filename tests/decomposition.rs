//! The DEM decomposed into slabs (`sheetflow::parallel`), on ranks that are threads of this
//! process (`ThreadRanks`, the same messages MPI ranks exchange): the same trajectory as one
//! undivided model on 1, 2 and 4 ranks, the grain count and momentum kept, and a pair's
//! tangential spring carried across a slab face.
//!
//! Why 1e-10 D: the decomposed model sums each grain's pair forces in another order than the
//! undivided one (its arrays hold other grains), so the trajectories part at round-off, 1e-16
//! of a position, and a dense bed amplifies that by collisions. Over the steps below the growth
//! stays far below 1e-10 D, the bound, while any missed pair, stale ghost or lost
//! history moves grains by 1e-4 D or more within a few steps.

use sheetflow::communicator::Communicator;
use sheetflow::communicator::threads::ThreadRanks;
use sheetflow::parallel::DecomposedDem;
use sheetflow::particles::bed::{self, Random, SizeDistribution};
use sheetflow::particles::contact::{ContactModel, LinearSpringDashpot, WetRestitution};
use sheetflow::particles::migration::GrainState;
use sheetflow::particles::{DemModel, ParticleBox, Particles};

const DIAMETER: f64 = 2e-4;
const DENSITY: f64 = 2650.0;

fn law(normal_stiffness: f64) -> ContactModel {
    ContactModel::Linear(LinearSpringDashpot::new(
        normal_stiffness,
        normal_stiffness * 2.0 / 7.0,
        0.9,
        0.9,
        0.4,
    ))
}

/// A box of `size` (m), periodic in x and y, without walls.
fn free_box(size: [f64; 3]) -> ParticleBox {
    ParticleBox {
        size,
        periodic: [true, true],
        bottom: None,
        top: None,
    }
}

/// `count` grains of 0.2 mm quartz at rest, placed at random without overlaps in `domain` with
/// centres in `z_range` (m).
fn random_grains(
    domain: &ParticleBox,
    count: usize,
    z_range: [f64; 2],
    random: &mut Random,
) -> Particles {
    let mut particles = Particles::default();
    let sizes = SizeDistribution::Uniform(DIAMETER);
    bed::random_insertion(
        &mut particles,
        domain,
        &sizes,
        DENSITY,
        count,
        z_range,
        random,
    )
    .expect("the region holds the grains");
    particles
}

/// A bed of 1500 grains of 0.2 mm settled on the floor of a 4 x 2 mm periodic box, then given a
/// shear: every grain moves in x at 0.3 m/s per mm of height, so that grains cross the slab
/// faces, collide and slide.
fn sheared_bed() -> DemModel {
    let domain = ParticleBox::periodic_over_floor([4e-3, 2e-3, 0.01]);
    let mut particles = random_grains(&domain, 1500, [1.1e-4, 6e-3], &mut Random::new(91));
    particles.sort_spatially(DIAMETER);
    let mut model = DemModel::new(particles, domain, law(10.0), 0.1 * DIAMETER);
    let dt = model.contact_time(0.0) / 10.0;
    bed::settle(&mut model, dt, 60.0, 1e-4, 0.01, 0.05);
    for i in 0..model.particles.len() {
        let z = model.particles.position[i][2];
        model.particles.velocity[i] = [300.0 * z, 0.0, 0.0];
    }
    DemModel::new(
        model.particles.clone(),
        model.domain.clone(),
        model.law,
        model.neighbours.skin,
    )
}

/// Every grain of the undivided model, sorted by id.
fn undivided_grains(model: &DemModel) -> Vec<GrainState> {
    let mut grains: Vec<GrainState> = (0..model.particles.len())
        .map(|i| model.grain_state(i))
        .collect();
    grains.sort_by_key(|grain| grain.id);
    grains
}

/// The largest distance between the same grain in two sorted lists, in diameters.
fn largest_separation(a: &[GrainState], b: &[GrainState]) -> f64 {
    assert_eq!(a.len(), b.len(), "grain counts differ");
    a.iter()
        .zip(b)
        .map(|(a, b)| {
            assert_eq!(a.id, b.id);
            let d: f64 = (0..3)
                .map(|k| (a.position[k] - b.position[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            d / DIAMETER
        })
        .fold(0.0, f64::max)
}

struct RankReport {
    grains: Vec<GrainState>,
    owned: usize,
    ghosts: usize,
    migrated: u64,
    rebuilds: u64,
}

fn run_decomposed(
    model: &DemModel,
    ranks: usize,
    axis: usize,
    dt: f64,
    steps: u64,
) -> Vec<RankReport> {
    ThreadRanks::run(ranks, |comm| {
        let mut decomposed = DecomposedDem::new(model.clone(), axis, comm);
        decomposed.advance(dt, steps, comm);
        RankReport {
            grains: decomposed.gather(comm),
            owned: decomposed.owned_count(),
            ghosts: decomposed.ghost_count(),
            migrated: decomposed.slabs.traffic.migrated,
            rebuilds: decomposed.slabs.traffic.rebuilds,
        }
    })
}

#[test]
fn a_sheared_bed_follows_the_same_trajectory_on_1_2_and_4_ranks() {
    let model = sheared_bed();
    let dt = model.contact_time(0.0) / 50.0;
    let steps = 1500;
    let mut undivided = model.clone();
    undivided.advance(dt, steps);
    let expected = undivided_grains(&undivided);
    for ranks in [1, 2, 4] {
        let reports = run_decomposed(&model, ranks, 0, dt, steps);
        let owned: usize = reports.iter().map(|report| report.owned).sum();
        assert_eq!(
            owned,
            model.particles.len(),
            "{ranks} ranks own every grain once"
        );
        let migrated: u64 = reports.iter().map(|report| report.migrated).sum();
        let separation = largest_separation(&reports[0].grains, &expected);
        println!(
            "{ranks} rank(s): largest separation {separation:.2e} D, {migrated} migrations in {} \
             rebuilds, ghosts per rank {:?}",
            reports[0].rebuilds,
            reports
                .iter()
                .map(|report| report.ghosts)
                .collect::<Vec<_>>()
        );
        assert!(separation < 1e-10, "{ranks} ranks: {separation:e} D");
        if ranks > 1 {
            assert!(
                migrated > 100,
                "the shear moves grains across the faces ({migrated})"
            );
        }
        for report in &reports[1..] {
            assert_eq!(
                report.grains, reports[0].grains,
                "every rank gathers the same grains"
            );
        }
    }
}

/// Wet collisions on ranks: each contact's dashpot factor, fixed at its first touch, travels
/// with the pair's history across the slab faces, so the sheared bed under the wet law follows
/// the undivided run on 2 ranks as the dry one does (and differs from the dry run).
#[test]
fn wet_collisions_follow_the_same_trajectory_on_2_ranks() {
    let mut model = sheared_bed();
    let dt = model.contact_time(0.0) / 50.0;
    let steps = 1500;
    let mut dry = model.clone();
    dry.advance(dt, steps);
    model.wet_restitution = Some(WetRestitution::new(0.9, 1e-3, 0.02));
    let mut undivided = model.clone();
    undivided.advance(dt, steps);
    let expected = undivided_grains(&undivided);
    assert!(largest_separation(&undivided_grains(&dry), &expected) > 1e-6);
    let reports = run_decomposed(&model, 2, 0, dt, steps);
    let migrated: u64 = reports.iter().map(|report| report.migrated).sum();
    assert!(migrated > 100, "the shear moves grains across the faces");
    let separation = largest_separation(&reports[0].grains, &expected);
    assert!(separation < 1e-10, "2 ranks: {separation:e} D");
}

#[test]
fn slabs_along_y_give_the_same_trajectory() {
    let mut model = sheared_bed();
    for velocity in &mut model.particles.velocity {
        *velocity = [0.0, velocity[0], 0.0];
    }
    let dt = model.contact_time(0.0) / 50.0;
    let mut undivided = model.clone();
    undivided.advance(dt, 800);
    let reports = run_decomposed(&model, 2, 1, dt, 800);
    let separation = largest_separation(&reports[0].grains, &undivided_grains(&undivided));
    assert!(separation < 1e-10, "{separation:e} D");
    assert!(reports.iter().map(|report| report.migrated).sum::<u64>() > 50);
}

/// A cloud of grains in free space (no walls, no gravity) colliding at random: the momentum of
/// all grains is kept to round-off on any number of ranks, because a pair across a face is
/// evaluated from the same inputs on both sides.
#[test]
fn momentum_and_grain_count_are_kept_on_4_ranks() {
    let domain = free_box([3e-3, 1.5e-3, 3e-3]);
    let mut random = Random::new(7);
    let mut particles = random_grains(&domain, 800, [1e-4, 2.9e-3], &mut random);
    for velocity in &mut particles.velocity {
        *velocity = [random.normal(), random.normal(), random.normal()].map(|v| 0.3 * v);
    }
    let mut model = DemModel::new(particles, domain, law(10.0), 0.1 * DIAMETER);
    model.gravity = [0.0; 3];
    let momentum = |grains: &[GrainState]| {
        grains.iter().fold([0.0; 3], |sum, grain| {
            std::array::from_fn(|k| sum[k] + grain.mass * grain.velocity[k])
        })
    };
    let scale: f64 = (0..model.particles.len())
        .map(|i| model.particles.mass[i] * 0.3)
        .sum();
    let before = momentum(&undivided_grains(&model));
    let dt = model.contact_time(0.3) / 50.0;
    let reports = run_decomposed(&model, 4, 0, dt, 2000);
    let after = momentum(&reports[0].grains);
    assert_eq!(reports[0].grains.len(), model.particles.len());
    for k in 0..3 {
        let change = (after[k] - before[k]).abs() / scale;
        assert!(
            change < 1e-13,
            "momentum {k} changed by {change:e} of its scale"
        );
    }
    assert!(reports.iter().map(|report| report.migrated).sum::<u64>() > 50);
}

/// Two grains side by side in x on either side of the face between two slabs, touching, moving
/// together at 1 m/s in x while one slides past the other in y: the tangential spring they build
/// up is the undivided model's, bit for bit, while the pair spans the face (held by both ranks)
/// and after the second grain has crossed and changed owner (once it is a halo, 0.22 mm, past
/// the face).
#[test]
fn a_sliding_pair_keeps_its_tangential_spring_across_a_slab_face() {
    let domain = free_box([4e-3, 1e-3, 1e-3]);
    let mut particles = Particles::default();
    // The face between ranks 0 and 1 is at x = 2 mm: a on its left, b on its right, their
    // surfaces 1 um apart and closing at 0.01 m/s.
    let face = 2e-3;
    particles.push(
        0,
        [face - 0.5 * DIAMETER - 5e-7, 5e-4, 5e-4],
        DIAMETER,
        DENSITY,
        false,
    );
    particles.push(
        1,
        [face + 0.5 * DIAMETER + 5e-7, 5e-4, 5e-4],
        DIAMETER,
        DENSITY,
        false,
    );
    particles.velocity[0] = [1.01, 0.0, 0.0];
    particles.velocity[1] = [1.0, 0.02, 0.0];
    // A soft spring makes the contact last long enough (about 0.7 ms) for a to change owner.
    let mut model = DemModel::new(particles, domain, law(0.1), 0.1 * DIAMETER);
    model.gravity = [0.0; 3];
    let dt = model.contact_time(0.0) / 50.0;
    let rounds = 40;
    // Per round and rank: the rank that owns each grain, and this rank's history of the pair
    // if it owns one of the two.
    let results = ThreadRanks::run(2, |comm| {
        let mut decomposed = DecomposedDem::new(model.clone(), 0, comm);
        (0..rounds)
            .map(|_| {
                decomposed.advance(dt, 5, comm);
                let owned = |id: u64| {
                    (0..decomposed.owned_count()).any(|i| decomposed.model.particles.id[i] == id)
                };
                let mut owners =
                    [0u64, 1].map(|id| if owned(id) { comm.rank() as f64 } else { 0.0 });
                comm.sum(&mut owners);
                let history = (owned(0) || owned(1))
                    .then(|| decomposed.model.histories_by_id().get(&(0, 1)).copied());
                (owners, history)
            })
            .collect::<Vec<_>>()
    });
    let mut undivided = model.clone();
    let (mut spanned, mut crossed) = (false, false);
    for round in 0..rounds {
        undivided.advance(dt, 5);
        let expected = undivided.histories_by_id().get(&(0, 1)).copied();
        for rank in &results {
            if let Some(history) = rank[round].1 {
                assert_eq!(history, expected, "round {round}: the pair's history");
            }
        }
        let owners = results[0][round].0;
        if expected.is_some_and(|h| h.stretch[1] != 0.0) {
            spanned |= owners == [0.0, 1.0];
            crossed |= owners == [1.0, 1.0];
        }
    }
    assert!(spanned, "the pair spanned the face while in contact");
    assert!(crossed, "both grains crossed while in contact");
}

/// A run on 2 ranks stopped half way, its whole model gathered and written as a checkpoint
/// would hold it (bincode), then read and continued on 2 ranks and on 4: the same trajectory as
/// the run that went through, within the 1e-10 D of the other tests.
#[test]
fn a_run_restarted_from_a_2_rank_checkpoint_follows_the_run_that_went_through() {
    let model = sheared_bed();
    let dt = model.contact_time(0.0) / 50.0;
    let through = run_decomposed(&model, 2, 0, dt, 800);
    let checkpoint = ThreadRanks::run(2, |comm| {
        let mut decomposed = DecomposedDem::new(model.clone(), 0, comm);
        decomposed.advance(dt, 400, comm);
        bincode::serialize(&decomposed.gather_model(comm)).expect("the model serialises")
    });
    assert!(
        checkpoint[0] == checkpoint[1],
        "every rank gathers the same model"
    );
    let restored: DemModel = bincode::deserialize(&checkpoint[0]).expect("the model reads");
    assert_eq!(restored.steps, model.steps + 400);
    for ranks in [2, 4] {
        let continued = run_decomposed(&restored, ranks, 0, dt, 400);
        let separation = largest_separation(&continued[0].grains, &through[0].grains);
        println!("restarted on {ranks} ranks: largest separation {separation:.2e} D");
        assert!(separation < 1e-10, "{ranks} ranks: {separation:e} D");
    }
}
