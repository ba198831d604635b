//! Sleeping grains (`particles.sleep`; docs/theory.md §2, "Sleeping grains").
//!
//! Grains deep in a packed bed, below the deepest erosion of a run, do not move, yet each costs
//! as much as a grain of the sheet. As rapier and Box2D let resting bodies sleep, a grain falls
//! asleep once it and every grain listed with it (within `R_a + R_b + skin` at the list's
//! build) have stayed calm for the time `T_sleep`:
//!
//! ```text
//! calm_a  <=>  |v_a| < v_sleep  and  R_a |w_a| < v_sleep
//! ```
//!
//! A sleeping grain is held: its velocity and spin are zero, it is a fixed grain for its
//! neighbours (the effective mass of a contact with it is the other grain's), it is not
//! integrated, and the list leaves out its pairs with other held grains, so that a bed asleep
//! costs nothing in the force loop. It still counts in the porosity and the drag: its exchange
//! force `K (u - 0)` reaches the fluid as a fixed grain's does. It wakes when
//! - a listed neighbour that is awake moves faster than `v_sleep` (a grain of the sheet
//!   that reaches it, or the erosion front coming down), or
//! - the mean flow's drag on it at rest, `F = K (u - u')`, has changed since it fell asleep
//!   by more than `wake_load` times its weight: `|F - F_asleep| > wake_load m |g|`, or
//! - the turbulent walk's drag on it swings by more than that: `K sigma(z_a) > wake_load m |g|`,
//!   with `sigma` the walk's rms fluctuation per component at the grain's height
//!   (`coupling::dispersion`). A grain so shaken does not fall asleep either.
//!
//! The first test watches the mean drag, what grows as the flow takes hold of a bed's top:
//! there it reaches 0.1 of a grain's weight at a Shields number of about 0.08
//! (`tau D^2 / (m g) = 1.19 theta` for quartz in water). The second watches the walk's spread
//! rather than its draws, which would wake packed grains at random (below): near the threshold
//! of motion it is the walk's rare strong kicks that move the grains of the bed's top, and a
//! top grain that slept through a calm spell would never meet them. Deep in a packed bed the
//! walk's spread dies out (k–ε's drag damping, the mixing length's vanishing shear) and the
//! grains sleep. It leaves out
//! - the pressure's forces (buoyancy, the driving and the dynamic pressure gradient): they act
//!   on every grain of a packed bed alike, and its skeleton carries them to the floor through
//!   its contacts unless the whole bed slides as a plug, which needs a Sleath number
//!   `S = rho a / ((rho_s - rho) g)` of about 0.3 or more (Sleath 1999; the tunnels' B8 has
//!   0.09). Inside a packed bed the mean drag follows the same pressure gradient (the pore water
//!   is nearly locked to the grains) at n / (1 - n) of its force on a grain: at B8's
//!   largest acceleration, 1.5 m/s^2, that estimate swings by about 8 % of a grain's weight
//!   from crest to trough (n = 0.4), below the default `wake_load` of 0.1 (in the first 16 s of
//!   B8 with this test, no fluid step woke more than 30 of its 1161 mobile grains);
//! - the turbulent walk's draw u' itself: in a packed bed the drag coefficient K is so large
//!   that a fluctuation of 0.2 mm/s is 0.1 of a 0.21 mm grain's weight, so the draws would
//!   wake packed grains at random where the spread test sees a steady sigma;
//! - the added mass and the lift: the added mass's fluid acceleration `(u - u_before) / dt`
//!   is an impulse spread over the step, large for the short step that lands on an output
//!   time (B8's deep bed woke at every output time with it in).
//!
//! The test runs once per fluid step, between the fluid's step and the grains' sub-steps (the
//! fluid force is then the step's new one); a test that changes any grain rebuilds the list. The
//! pairs that the rebuild leaves out because both their grains are now held keep their contact
//! histories aside, by the grains' ids; a grain that wakes gets its pairs back with those
//! histories, so that its contacts hold it by friction as they did when it fell asleep (without
//! them a woken grain slid on its zero tangential springs, moved, and woke its neighbours: one
//! wake spread through B8's whole bed within a few fluid steps). A sleeping grain's wall
//! contacts keep their history in place.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::contact::{ContactHistory, dot, scale, sub};
use super::neighbours::NeighbourList;
use super::{DemModel, FluidLoad, Particles, permute};

/// When grains sleep and wake (`particles.sleep_speed`, `particles.sleep_time`,
/// `particles.wake_load`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SleepParameters {
    /// Speed below which a grain is calm: its velocity and its surface speed `R |w|` (m/s);
    /// in (0, 1], default 1e-3.
    pub speed: f64,
    /// Time a grain and every listed neighbour must stay calm before it falls asleep (s);
    /// in (0, 100], default 0.1.
    pub time: f64,
    /// Change of the mean flow's drag on a sleeping grain since it fell asleep, in its weights
    /// `m |g|`, that wakes it (-); in (0, 10], default 0.1.
    pub wake_load: f64,
}

/// The sleep of the grains: the parameters and, per grain, how long it has been calm and the
/// fluid force it fell asleep under.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sleep {
    pub parameters: SleepParameters,
    /// Time each grain and its listed neighbours have stayed calm (s).
    calm_for: Vec<f64>,
    /// The mean flow's drag on each sleeping grain when it fell asleep (N).
    load_asleep: Vec<[f64; 3]>,
    /// The contact histories of the pairs of two held grains (not both fixed), which the list
    /// leaves out, keyed by the grains' ids (smaller first, the list's owner).
    dormant: BTreeMap<(u64, u64), ContactHistory>,
    /// Scratch: whether each grain moves, and whether a listed neighbour (or itself) does.
    #[serde(skip)]
    moving: Vec<bool>,
    #[serde(skip)]
    disturbed: Vec<bool>,
    /// Scratch: whether the walk's drag on each grain swings by more than the wake load.
    #[serde(skip)]
    shaken: Vec<bool>,
    /// Scratch: whether each grain woke in this test.
    #[serde(skip)]
    woke: Vec<bool>,
}

/// How many grains fell asleep and woke in one test.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SleepChanges {
    pub fallen_asleep: usize,
    pub woken: usize,
    /// Of those woken, how many by their drag alone, its mean's change or the walk's swing
    /// (not by a moving neighbour).
    pub woken_by_drag: usize,
}

impl Sleep {
    /// Every grain awake and not yet calm.
    pub fn new(parameters: SleepParameters) -> Sleep {
        Sleep {
            parameters,
            calm_for: Vec::new(),
            load_asleep: Vec::new(),
            dormant: BTreeMap::new(),
            moving: Vec::new(),
            disturbed: Vec::new(),
            shaken: Vec::new(),
            woke: Vec::new(),
        }
    }

    /// Put grain `order[new]`'s record at position `new`.
    pub(super) fn permute(&mut self, order: &[usize]) {
        if self.calm_for.len() == order.len() {
            permute(&mut self.calm_for, order);
            permute(&mut self.load_asleep, order);
        }
    }

    /// Forget every grain's record: `count` grains, none calm, each asleep under no fluid force
    /// (after the grains were replaced).
    pub(super) fn restart(&mut self, count: usize) {
        self.calm_for = vec![0.0; count];
        self.load_asleep = vec![[0.0; 3]; count];
        self.dormant.clear();
    }

    /// The pairs of two held grains (not both fixed) that the list leaves out, by the grains'
    /// ids (the owner first), with the histories they fell asleep with.
    pub(super) fn dormant_pairs(&self) -> impl Iterator<Item = (&(u64, u64), &ContactHistory)> {
        self.dormant.iter()
    }

    /// Keep aside the history of every listed pair whose grains are both held now (not both
    /// fixed): the list's next build leaves it out.
    fn keep_dormant_histories(&mut self, list: &NeighbourList, particles: &Particles) {
        for_each_listed_pair(list, |i, j, history| {
            let both_held = particles.held[i] && particles.held[j];
            let both_fixed = particles.fixed[i] && particles.fixed[j];
            if both_held && !both_fixed && *history != ContactHistory::NONE {
                let key = (particles.id[i], particles.id[j]);
                self.dormant.insert(key, *history);
            }
        });
    }

    /// Give each listed pair of a grain that woke in this test its history kept aside.
    fn restore_dormant_histories(&mut self, list: &mut NeighbourList, particles: &Particles) {
        for (chunk, pairs) in list.chunks.iter_mut().enumerate() {
            for (local, range) in pairs.offsets.windows(2).enumerate() {
                let i = chunk * super::CHUNK + local;
                for pair in range[0]..range[1] {
                    let j = pairs.neighbours[pair] as usize;
                    if !(self.woke[i] || self.woke[j]) {
                        continue;
                    }
                    if let Some(history) = self.dormant.remove(&(particles.id[i], particles.id[j]))
                    {
                        pairs.history[pair] = history;
                    }
                }
            }
        }
    }
}

/// Call `visit(i, j, history)` for every listed pair, owner i first.
pub(super) fn for_each_listed_pair(
    list: &NeighbourList,
    mut visit: impl FnMut(usize, usize, &ContactHistory),
) {
    for (chunk, pairs) in list.chunks.iter().enumerate() {
        for (local, range) in pairs.offsets.windows(2).enumerate() {
            let i = chunk * super::CHUNK + local;
            for pair in range[0]..range[1] {
                visit(i, pairs.neighbours[pair] as usize, &pairs.history[pair]);
            }
        }
    }
}

/// The drag of the mean flow on grain i held at rest, `K (u - u')` (N): the turbulent walk's
/// fluctuation u', the exchange forces (lift, added mass) and the pressure's forces left out;
/// zero without a fluid.
fn mean_drag_at_rest(load: Option<&FluidLoad>, i: usize) -> [f64; 3] {
    load.map_or([0.0; 3], |load| {
        let mean_flow = sub(load.fluid_velocity[i], load.turbulent_velocity[i]);
        scale(mean_flow, load.drag_coefficient[i])
    })
}

impl DemModel {
    /// Let calm grains fall asleep and wake the disturbed ones, after `elapsed` (s) since the
    /// last test, under the turbulent walk's rms fluctuation per component `walk_spread(z)`
    /// (m/s) at height z (zero without the walk; see the module's text); does nothing without
    /// `particles.sleep` or before the first list. Any change rebuilds the list (a grain that
    /// falls asleep leaves it its pairs with held grains, one that wakes takes them back) and
    /// has the forces evaluated afresh before the next step.
    pub fn update_sleep(&mut self, elapsed: f64, walk_spread: impl Fn(f64) -> f64) -> SleepChanges {
        let count = self.particles.len();
        let Some(mut sleep) = self.sleep.take() else {
            return SleepChanges::default();
        };
        if self.neighbours.reference_positions().len() != count {
            self.sleep = Some(sleep);
            return SleepChanges::default();
        }
        if sleep.calm_for.len() != count {
            sleep.restart(count);
            for i in (0..count).filter(|&i| self.particles.is_asleep(i)) {
                sleep.load_asleep[i] = mean_drag_at_rest(self.fluid.as_ref(), i);
            }
        }
        self.mark_disturbed(&mut sleep, walk_spread);
        let changes = self.fall_asleep_or_wake(&mut sleep, elapsed);
        if changes != SleepChanges::default() {
            sleep.keep_dormant_histories(&self.neighbours, &self.particles);
            self.build_list();
            sleep.restore_dormant_histories(&mut self.neighbours, &self.particles);
            self.forces_current = false;
        }
        self.sleep = Some(sleep);
        changes
    }

    /// `moving`: the grains awake and not calm; `disturbed`: those and every grain listed with
    /// one of them; `shaken`: the grains whose walk's drag swings by more than the wake load,
    /// `K sigma(z) > wake_load m |g|`.
    fn mark_disturbed(&self, sleep: &mut Sleep, walk_spread: impl Fn(f64) -> f64) {
        let p = &self.particles;
        let speed = sleep.parameters.speed;
        let speed_squared = speed * speed;
        let weight = dot(self.gravity, self.gravity).sqrt();
        let wake_load = sleep.parameters.wake_load;
        sleep.shaken.clear();
        sleep.shaken.extend((0..p.len()).map(|i| {
            let drag_coefficient = self
                .fluid
                .as_ref()
                .map_or(0.0, |load| load.drag_coefficient[i]);
            drag_coefficient * walk_spread(p.position[i][2]) > wake_load * p.mass[i] * weight
        }));
        sleep.moving.clear();
        sleep.moving.extend((0..p.len()).map(|i| {
            let spin = scale(p.angular_velocity[i], p.radius[i]);
            !p.held[i]
                && (dot(p.velocity[i], p.velocity[i]) >= speed_squared
                    || dot(spin, spin) >= speed_squared)
        }));
        sleep.disturbed.clone_from(&sleep.moving);
        let (moving, disturbed) = (&sleep.moving, &mut sleep.disturbed);
        for_each_listed_pair(&self.neighbours, |i, j, _| {
            disturbed[j] |= moving[i];
            disturbed[i] |= moving[j];
        });
    }

    /// Wake each sleeping grain that is disturbed or whose fluid force changed by more than
    /// the wake load; add `elapsed` to the calm time of each undisturbed grain awake, and put
    /// it to sleep once that reaches the sleep time.
    fn fall_asleep_or_wake(&mut self, sleep: &mut Sleep, elapsed: f64) -> SleepChanges {
        let SleepParameters {
            time, wake_load, ..
        } = sleep.parameters;
        let weight = dot(self.gravity, self.gravity).sqrt();
        let mut changes = SleepChanges::default();
        let p = &mut self.particles;
        sleep.woke.clear();
        sleep.woke.resize(p.len(), false);
        let load = self.fluid.as_ref();
        for i in 0..p.len() {
            if p.fixed[i] {
                continue;
            }
            if p.held[i] {
                let change = sub(mean_drag_at_rest(load, i), sleep.load_asleep[i]);
                let limit = wake_load * p.mass[i] * weight;
                let by_drag = dot(change, change) > limit * limit || sleep.shaken[i];
                if sleep.disturbed[i] || by_drag {
                    p.held[i] = false;
                    sleep.calm_for[i] = 0.0;
                    sleep.woke[i] = true;
                    changes.woken += 1;
                    changes.woken_by_drag += usize::from(by_drag && !sleep.disturbed[i]);
                }
            } else if sleep.disturbed[i] || sleep.shaken[i] {
                sleep.calm_for[i] = 0.0;
            } else {
                sleep.calm_for[i] += elapsed;
                if sleep.calm_for[i] >= time {
                    p.held[i] = true;
                    p.velocity[i] = [0.0; 3];
                    p.angular_velocity[i] = [0.0; 3];
                    sleep.load_asleep[i] = mean_drag_at_rest(load, i);
                    changes.fallen_asleep += 1;
                }
            }
        }
        changes
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::contact::{ContactModel, LinearSpringDashpot};
    use crate::particles::{ParticleBox, Particles};

    const DIAMETER: f64 = 1e-3;

    /// A square of 4 x 4 grains of 1 mm resting on the floor of a periodic box, settled, with
    /// the sleep of `parameters`.
    fn resting_layer(parameters: SleepParameters) -> (DemModel, f64) {
        let domain = ParticleBox::periodic_over_floor([4e-3, 4e-3, 0.02]);
        let mut particles = Particles::default();
        for k in 0..16 {
            let position = [
                (0.5 + (k % 4) as f64) * DIAMETER,
                (0.5 + (k / 4) as f64) * DIAMETER,
                0.5 * DIAMETER,
            ];
            particles.push(k, position, DIAMETER, 2650.0, false);
        }
        let mut model = DemModel::new(particles, domain, soft_law(), 0.1 * DIAMETER);
        let dt = model.contact_time(0.1) / 20.0;
        model.advance(dt, 4000);
        model.sleep = Some(Sleep::new(parameters));
        (model, dt)
    }

    /// The soft linear law of these tests: k_n 10 N/m, k_t 2/7 of it, e = e_t = 0.5, mu 0.4.
    fn soft_law() -> ContactModel {
        ContactModel::Linear(LinearSpringDashpot::new(
            10.0,
            10.0 * 2.0 / 7.0,
            0.5,
            0.5,
            0.4,
        ))
    }

    /// 120 grains of 1 mm poured at random (draws of `seed`) into the lowest 15 mm of a
    /// periodic box over a floor, still in the air.
    fn poured(seed: u64) -> DemModel {
        let domain = ParticleBox::periodic_over_floor([4e-3, 4e-3, 0.02]);
        let mut particles = Particles::default();
        let sizes = crate::particles::bed::SizeDistribution::Uniform(DIAMETER);
        let mut random = crate::particles::bed::Random::new(seed);
        crate::particles::bed::random_insertion(
            &mut particles,
            &domain,
            &sizes,
            2650.0,
            120,
            [0.6e-3, 0.015],
            &mut random,
        )
        .unwrap();
        DemModel::new(particles, domain, soft_law(), 0.1 * DIAMETER)
    }

    fn parameters() -> SleepParameters {
        SleepParameters {
            speed: 1e-3,
            time: 0.01,
            wake_load: 0.1,
        }
    }

    /// No turbulent walk: its spread is zero at every height.
    fn no_walk(_height: f64) -> f64 {
        0.0
    }

    /// Advance `steps` DEM steps of `dt` in blocks of 20, testing the sleep between blocks as
    /// a coupled run does between fluid steps.
    fn run(model: &mut DemModel, dt: f64, blocks: usize) {
        run_under_walk(model, dt, blocks, no_walk);
    }

    /// [`run`] under a walk of spread `walk_spread(z)` (m/s).
    fn run_under_walk(
        model: &mut DemModel,
        dt: f64,
        blocks: usize,
        walk_spread: impl Fn(f64) -> f64,
    ) {
        for _ in 0..blocks {
            model.update_sleep(20.0 * dt, &walk_spread);
            model.advance(dt, 20);
        }
    }

    /// Grains at rest fall asleep once calm for the sleep time, not before, and stay where they
    /// were; asleep, their pairs leave the list.
    #[test]
    fn a_resting_layer_falls_asleep_after_the_sleep_time_and_stays_put() {
        let (mut model, dt) = resting_layer(parameters());
        let start = model.particles.position.clone();
        let blocks_to_sleep = (0.01 / (20.0 * dt)).ceil() as usize;
        run(&mut model, dt, blocks_to_sleep - 1);
        assert_eq!(model.particles.asleep_count(), 0);
        run(&mut model, dt, 2);
        assert_eq!(model.particles.asleep_count(), 16);
        run(&mut model, dt, 50);
        for (before, after) in start.iter().zip(&model.particles.position) {
            let moved = sub(*after, *before);
            assert!(
                dot(moved, moved).sqrt() < 1e-3 * DIAMETER,
                "moved {moved:?}"
            );
        }
        let listed: usize = model
            .neighbours
            .chunks
            .iter()
            .map(|chunk| chunk.neighbours.len())
            .sum();
        assert_eq!(listed, 0, "pairs of sleeping grains stay listed");
    }

    /// A grain dropped into a hollow of the sleeping layer wakes the four grains it reaches; it
    /// comes to rest in the hollow, on top of the layer, and all seventeen then sleep again.
    #[test]
    fn a_grain_falling_on_a_sleeping_layer_wakes_it() {
        let (mut model, dt) = resting_layer(parameters());
        run(&mut model, dt, 200);
        assert_eq!(model.particles.asleep_count(), 16);
        let position = [DIAMETER, DIAMETER, 1.8 * DIAMETER];
        model.particles.push(16, position, DIAMETER, 2650.0, false);
        model.particles.velocity[16] = [0.0, 0.0, -0.2];
        let mut model = rebuilt(model);
        let mut woken = 0;
        for _ in 0..400 {
            woken = woken.max(16 - model.particles.asleep_count());
            model.update_sleep(20.0 * dt, no_walk);
            model.advance(dt, 20);
        }
        assert!(woken >= 4, "only {woken} grains woke");
        let top = model.particles.position[model.particles.len() - 1][2];
        let hollow = (0.5 + 0.5f64.sqrt()) * DIAMETER;
        assert!(
            (top - hollow).abs() < 0.02 * DIAMETER,
            "the dropped grain rests at z = {top}"
        );
        assert_eq!(model.particles.asleep_count(), 17);
    }

    /// A grain that wakes gets back its contacts' histories as they were when it fell asleep:
    /// a random bed of 120 grains settled on the floor (friction holds it, so its tangential
    /// springs are stretched) sleeps, then every grain is woken by a drag change.
    #[test]
    fn a_woken_bed_gets_its_contact_histories_back() {
        let mut model = poured(7);
        let dt = model.contact_time(0.1) / 20.0;
        model.settling_damping = 20.0;
        model.advance(dt, 30_000);
        model.settling_damping = 0.0;
        model.set_fluid_load(FluidLoad::zero(120));
        model.sleep = Some(Sleep::new(parameters()));
        let asleep_before = |model: &DemModel| model.particles.asleep_count();
        let mut before = None;
        for _ in 0..400 {
            if asleep_before(&model) == 0 {
                before = Some(model.histories_by_id());
            }
            run(&mut model, dt, 1);
        }
        let before = before.unwrap();
        assert_eq!(model.particles.asleep_count(), 120);
        let stretched = before.values().filter(|h| h.stretch != [0.0; 3]).count();
        assert!(stretched > 100, "only {stretched} stretched contacts");
        let load = model.fluid.as_mut().unwrap();
        load.drag_coefficient.fill(1.0);
        load.fluid_velocity.fill([1.0, 0.0, 0.0]);
        assert_eq!(model.update_sleep(20.0 * dt, no_walk).woken, 120);
        let after = model.histories_by_id();
        for (pair, history) in &before {
            assert_eq!(after.get(pair), Some(history), "pair {pair:?}");
        }
    }

    /// The same model with the grains it holds now (a new list, histories and loads sized).
    fn rebuilt(model: DemModel) -> DemModel {
        let mut fresh = DemModel::new(model.particles.clone(), model.domain, model.law, 0.1e-3);
        fresh.sleep = model.sleep.clone();
        fresh
    }

    /// A sleeping grain wakes when the mean flow's drag on it changes by more than the wake
    /// load, not when it changes by less, nor when the pressure's force, the exchange forces or
    /// the turbulent walk's fluctuation change.
    #[test]
    fn a_change_of_the_drag_wakes_a_sleeping_grain() {
        let (mut model, dt) = resting_layer(parameters());
        model.set_fluid_load(FluidLoad::zero(16));
        run(&mut model, dt, 200);
        assert_eq!(model.particles.asleep_count(), 16);
        let weight = model.particles.mass[3] * 9.81;
        let load = model.fluid.as_mut().unwrap();
        load.drag_coefficient[3] = 1e-3;
        load.fluid_velocity[3] = [0.05 * weight / 1e-3, 0.0, 0.0];
        load.drag_coefficient[5] = 1e-3;
        load.fluid_velocity[5] = [0.15 * weight / 1e-3, 0.0, 0.0];
        load.external[7] = [0.5 * weight, 0.0, 0.0];
        load.exchange[9] = [0.5 * weight, 0.0, 0.0];
        load.drag_coefficient[11] = 1e-3;
        load.turbulent_velocity[11] = [0.0, 0.5 * weight / 1e-3, 0.0];
        load.fluid_velocity[11] = load.turbulent_velocity[11];
        let changes = model.update_sleep(20.0 * dt, no_walk);
        assert_eq!((changes.woken, changes.woken_by_drag), (1, 1));
        assert!(!model.particles.is_asleep(5));
        for calm in [3, 7, 9, 11] {
            assert!(model.particles.is_asleep(calm), "grain {calm} woke");
        }
    }

    /// The walk's spread keeps a grain awake where its drag's swing `K sigma` exceeds the wake
    /// load and lets it sleep below (grain by grain: half the layer has a tenth of the drag
    /// coefficient), and wakes a sleeping grain once the swing grows past the wake load.
    #[test]
    fn a_grain_the_walk_shakes_does_not_sleep() {
        let (mut model, dt) = resting_layer(parameters());
        model.set_fluid_load(FluidLoad::zero(16));
        let weight = model.particles.mass[0] * 9.81;
        let load = model.fluid.as_mut().unwrap();
        for (i, coefficient) in load.drag_coefficient.iter_mut().enumerate() {
            *coefficient = if i % 2 == 0 { 1e-3 } else { 1e-4 };
        }
        // K sigma: 0.15 weight for the even grains, 0.015 for the odd ones.
        let shaking = |_height: f64| 0.15 * weight / 1e-3;
        run_under_walk(&mut model, dt, 200, shaking);
        for i in 0..16 {
            assert_eq!(model.particles.is_asleep(i), i % 2 == 1, "grain {i}");
        }
        let calming = |_height: f64| 0.05 * weight / 1e-3;
        run_under_walk(&mut model, dt, 200, calming);
        assert_eq!(model.particles.asleep_count(), 16);
        let changes = model.update_sleep(20.0 * dt, shaking);
        assert_eq!((changes.woken, changes.woken_by_drag), (8, 8));
    }

    /// Sleep's bookkeeping changes nothing until a grain falls asleep: 120 grains poured onto
    /// the floor, landing and piling up, once with a sleep time no grain reaches and once
    /// without sleep, are at the same positions and velocities after 2000 steps, bit for bit.
    #[test]
    fn sleep_that_never_holds_a_grain_leaves_the_run_bit_for_bit() {
        let (mut without, mut with) = (poured(11), poured(11));
        with.sleep = Some(Sleep::new(SleepParameters {
            time: 1e9,
            ..parameters()
        }));
        let dt = without.contact_time(0.1) / 20.0;
        run(&mut without, dt, 100);
        run_under_walk(&mut with, dt, 100, |_height| 1.0);
        assert_eq!(with.particles.asleep_count(), 0);
        let moving = without
            .particles
            .velocity
            .iter()
            .filter(|v| dot(**v, **v) > 1e-6)
            .count();
        let touching = without.histories_by_id().len();
        println!("{moving} of 120 grains faster than 1 mm/s, {touching} contacts with a history");
        assert!(moving > 10, "only {moving} grains still moving");
        assert!(touching > 20, "only {touching} contacts");
        assert_eq!(with.particles.position, without.particles.position);
        assert_eq!(with.particles.velocity, without.particles.velocity);
        assert_eq!(
            with.particles.angular_velocity,
            without.particles.angular_velocity
        );
    }
}
