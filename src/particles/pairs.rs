//! Particle–particle contacts evaluated a batch of pairs at a time.
//!
//! One pair at a time, the contact law leaves the CPU's vector units idle and costs a
//! mispredicted branch on many pairs (touching or not is close to a coin toss in a dense bed).
//! The force loop therefore first sifts a chunk's listed pairs by distance: a pair farther
//! apart than touching (or than the lubrication range) contributes nothing, so only the others
//! enter a batch ([`super::sieve`]; the history of a pair not kept is zeroed with the others of
//! its stretch of the list). A full batch of [`BATCH`] pairs gathers the rest of its inputs
//! into one array per component ([`PairBatch::gather`]), runs the contact geometry and the
//! contact law over all lanes with selects in place of branches ([`PairBatch::evaluate`], a
//! loop the compiler turns into vector instructions: 2 lanes with SSE2, 4 with AVX2, 8 with
//! AVX-512, the widest the CPU has chosen at run time), and then adds the loads to the grains in
//! list order, as before. Each lane performs exactly the operations of the one-pair form (IEEE
//! add, multiply, divide and square root; nothing fused or reordered), so the forces do not
//! depend on the vector width.

use super::Particles;
use super::contact::{
    ContactForce, ContactGeometry, ContactHistory, ContactLaw, WetRestitution, add, cross,
    dashpot_factor, dot, rotate_by_series, rotate_into_plane, scale, select, sub,
};

/// Pairs per batch: enough lanes for the widest vectors several times over, few enough that a
/// batch stays in the L1 cache (about 18 kB).
pub const BATCH: usize = 64;

/// The inputs and results of one batch of pairs `a`-`b` (lane k is the batch's k-th pair).
pub struct PairBatch {
    /// Pairs in the batch (the lanes beyond are stale and ignored).
    pub len: usize,
    /// The owner a, as an index within its chunk.
    pub owner: [u32; BATCH],
    /// The partner b (a grain index), the pair's place in its chunk's list, and its slot in
    /// the chunk's `partner_loads` (meaningful when b lives in another chunk).
    pub partner: [u32; BATCH],
    pub pair: [u32; BATCH],
    pub slot: [u32; BATCH],
    /// x_b - x_a, nearest periodic image (m).
    pub separation: [[f64; BATCH]; 3],
    /// v_a - v_b (m/s).
    velocity_difference: [[f64; BATCH]; 3],
    /// R_a w_a + R_b w_b (m/s).
    surface_spin: [[f64; BATCH]; 3],
    /// w_a - w_b (rad/s), gathered only for a law that resists rolling.
    spin_difference: [[f64; BATCH]; 3],
    owner_radius: [f64; BATCH],
    partner_radius: [f64; BATCH],
    owner_mass: [f64; BATCH],
    partner_mass: [f64; BATCH],
    owner_held: [bool; BATCH],
    partner_held: [bool; BATCH],
    /// Tangential stretch (m): read before, the updated one after (zero if not touching).
    history: [[f64; BATCH]; 3],
    /// The factor on the normal dashpot ([`ContactHistory::damping_scale`]): read before, the
    /// contact's after (zero if not touching).
    damping_scale: [f64; BATCH],
    /// The geometry: unit normal, overlap (m), contact-point velocity (m/s), effective mass
    /// (kg), and whether the series turned the history.
    normal: [[f64; BATCH]; 3],
    overlap: [f64; BATCH],
    relative_velocity: [[f64; BATCH]; 3],
    effective_mass: [f64; BATCH],
    series_holds: [bool; BATCH],
    /// Results: touching or not, the overlap over the smaller diameter (zero when not
    /// touching), the force on a (N) and the torques of the tangential force on a and on b
    /// (N m), all zero when not touching.
    pub touching: [bool; BATCH],
    pub relative_overlap: [f64; BATCH],
    pub force: [[f64; BATCH]; 3],
    pub owner_torque: [[f64; BATCH]; 3],
    pub partner_torque: [[f64; BATCH]; 3],
}

impl PairBatch {
    pub fn new() -> PairBatch {
        PairBatch {
            len: 0,
            owner: [0; BATCH],
            partner: [0; BATCH],
            pair: [0; BATCH],
            slot: [0; BATCH],
            separation: [[0.0; BATCH]; 3],
            velocity_difference: [[0.0; BATCH]; 3],
            surface_spin: [[0.0; BATCH]; 3],
            spin_difference: [[0.0; BATCH]; 3],
            owner_radius: [0.0; BATCH],
            partner_radius: [0.0; BATCH],
            owner_mass: [0.0; BATCH],
            partner_mass: [0.0; BATCH],
            owner_held: [false; BATCH],
            partner_held: [false; BATCH],
            history: [[0.0; BATCH]; 3],
            damping_scale: [0.0; BATCH],
            normal: [[0.0; BATCH]; 3],
            overlap: [0.0; BATCH],
            relative_velocity: [[0.0; BATCH]; 3],
            effective_mass: [0.0; BATCH],
            series_holds: [true; BATCH],
            touching: [false; BATCH],
            relative_overlap: [0.0; BATCH],
            force: [[0.0; BATCH]; 3],
            owner_torque: [[0.0; BATCH]; 3],
            partner_torque: [[0.0; BATCH]; 3],
        }
    }

    /// The rest of the kept lanes' inputs: both grains' velocities, spins, radii, masses and
    /// held flags (fixed or asleep; the chunk's grains begin at `first`), the pairs' contact histories from
    /// the chunk's `history`, and with `rolling` the difference of the spins.
    #[inline(always)]
    pub fn gather(
        &mut self,
        particles: &Particles,
        first: usize,
        history: &[ContactHistory],
        rolling: bool,
    ) {
        for lane in 0..self.len {
            let (owner, partner) = (
                first + self.owner[lane] as usize,
                self.partner[lane] as usize,
            );
            let (owner_radius, partner_radius) =
                (particles.radius[owner], particles.radius[partner]);
            let velocity_difference = sub(particles.velocity[owner], particles.velocity[partner]);
            let surface_spin = add(
                scale(particles.angular_velocity[owner], owner_radius),
                scale(particles.angular_velocity[partner], partner_radius),
            );
            set_lane(&mut self.velocity_difference, lane, velocity_difference);
            set_lane(&mut self.surface_spin, lane, surface_spin);
            if rolling {
                let spin_difference = sub(
                    particles.angular_velocity[owner],
                    particles.angular_velocity[partner],
                );
                set_lane(&mut self.spin_difference, lane, spin_difference);
            }
            let ContactHistory {
                stretch,
                damping_scale,
            } = history[self.pair[lane] as usize];
            set_lane(&mut self.history, lane, stretch);
            self.damping_scale[lane] = damping_scale;
            self.owner_radius[lane] = owner_radius;
            self.partner_radius[lane] = partner_radius;
            self.owner_mass[lane] = particles.mass[owner];
            self.partner_mass[lane] = particles.mass[partner];
            self.owner_held[lane] = particles.held[owner];
            self.partner_held[lane] = particles.held[partner];
        }
    }

    /// The updated contact history of lane k (zero when not touching).
    #[inline(always)]
    pub fn history_of(&self, lane: usize) -> ContactHistory {
        ContactHistory {
            stretch: lane_of(&self.history, lane),
            damping_scale: self.damping_scale[lane],
        }
    }

    pub fn is_full(&self) -> bool {
        self.len == BATCH
    }

    /// The force on a and the torques on a and b of lane k after [`PairBatch::evaluate`].
    #[inline(always)]
    pub fn loads_of(&self, lane: usize) -> ([f64; 3], [f64; 3], [f64; 3]) {
        (
            lane_of(&self.force, lane),
            lane_of(&self.owner_torque, lane),
            lane_of(&self.partner_torque, lane),
        )
    }

    /// Geometry and law of every lane, with the widest vector instructions this CPU has; the
    /// lanes' histories are updated in place (zero when not touching). With `wet`, a contact's
    /// first touch fixes its normal dashpot by the wet restitution.
    pub fn evaluate<L: ContactLaw>(&mut self, law: &L, wet: Option<&WetRestitution>, dt: f64) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") && !avx512_declined() {
                // SAFETY: the CPU has AVX-512F.
                return unsafe { self.evaluate_avx512(law, wet, dt) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2.
                return unsafe { self.evaluate_avx2(law, wet, dt) };
            }
        }
        self.evaluate_lanes(law, wet, dt)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn evaluate_avx512<L: ContactLaw>(&mut self, law: &L, wet: Option<&WetRestitution>, dt: f64) {
        self.evaluate_lanes(law, wet, dt)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn evaluate_avx2<L: ContactLaw>(&mut self, law: &L, wet: Option<&WetRestitution>, dt: f64) {
        self.evaluate_lanes(law, wet, dt)
    }

    /// The lane loops proper, over every lane (stale lanes included: a fixed trip count): the
    /// geometry with the histories turned into the tangent planes by the series, the exact
    /// turn for the (rare) lanes where the series does not hold, then the law.
    #[inline(always)]
    fn evaluate_lanes<L: ContactLaw>(&mut self, law: &L, wet: Option<&WetRestitution>, dt: f64) {
        for lane in 0..BATCH {
            self.geometry(lane);
        }
        for lane in 0..self.len {
            if !self.series_holds[lane] {
                let normal = lane_of(&self.normal, lane);
                let turned = rotate_into_plane(lane_of(&self.history, lane), normal);
                set_lane(&mut self.history, lane, turned);
            }
        }
        // The law's loop twice, so that the dry one is compiled without the wet law's branch.
        match wet {
            Some(wet) => {
                for lane in 0..BATCH {
                    self.law(law, Some(wet), dt, lane);
                }
            }
            None => {
                for lane in 0..BATCH {
                    self.law(law, None, dt, lane);
                }
            }
        }
    }

    /// The contact geometry of lane k (as `pair_contact` has it), its history turned into the
    /// tangent plane by the series.
    #[inline(always)]
    fn geometry(&mut self, lane: usize) {
        let r = lane_of(&self.separation, lane);
        let (owner_radius, partner_radius) = (self.owner_radius[lane], self.partner_radius[lane]);
        let reach = owner_radius + partner_radius;
        let distance_squared = dot(r, r);
        let distance = distance_squared.sqrt();
        let normal = scale(r, 1.0 / distance);
        let spin = lane_of(&self.surface_spin, lane);
        let relative_velocity = add(
            lane_of(&self.velocity_difference, lane),
            cross(spin, normal),
        );
        let (owner_mass, partner_mass) = (self.owner_mass[lane], self.partner_mass[lane]);
        let both_mobile = owner_mass * partner_mass / (owner_mass + partner_mass);
        self.effective_mass[lane] = match (self.owner_held[lane], self.partner_held[lane]) {
            (false, true) => owner_mass,
            (true, false) => partner_mass,
            _ => both_mobile,
        };
        // Where the series does not hold, the stretch is kept for the exact turn.
        let stretch = lane_of(&self.history, lane);
        let (turned, series_holds) = rotate_by_series(stretch, normal);
        set_lane(
            &mut self.history,
            lane,
            select(series_holds, turned, stretch),
        );
        set_lane(&mut self.normal, lane, normal);
        set_lane(&mut self.relative_velocity, lane, relative_velocity);
        self.series_holds[lane] = series_holds;
        self.touching[lane] = distance_squared < reach * reach;
        self.overlap[lane] = reach - distance;
    }

    /// The contact law of lane k, its loads, and its history (zero when not touching).
    #[inline(always)]
    fn law<L: ContactLaw>(&mut self, law: &L, wet: Option<&WetRestitution>, dt: f64, lane: usize) {
        let (owner_radius, partner_radius) = (self.owner_radius[lane], self.partner_radius[lane]);
        let normal = lane_of(&self.normal, lane);
        let mut contact = ContactGeometry {
            normal,
            overlap: self.overlap[lane],
            relative_velocity: lane_of(&self.relative_velocity, lane),
            effective_mass: self.effective_mass[lane],
            effective_radius: owner_radius * partner_radius / (owner_radius + partner_radius),
            damping_scale: 1.0,
        };
        contact.damping_scale = dashpot_factor(self.damping_scale[lane], wet, &contact);
        let mut stretch = lane_of(&self.history, lane);
        let ContactForce { total, tangential } = law.force(&contact, &mut stretch, dt);
        // A pair that does not touch has no history and no load.
        let touching = self.touching[lane];
        let spin = select(touching, cross(normal, tangential), [0.0; 3]);
        set_lane(&mut self.history, lane, select(touching, stretch, [0.0; 3]));
        self.damping_scale[lane] = if touching { contact.damping_scale } else { 0.0 };
        set_lane(&mut self.force, lane, select(touching, total, [0.0; 3]));
        let (mut owner_torque, mut partner_torque) =
            (scale(spin, owner_radius), scale(spin, partner_radius));
        if law.resists_rolling() {
            // The tangential force is normal to n, so the normal force is total . n.
            let rolling = law.rolling_torque(
                normal,
                dot(total, normal),
                contact.effective_radius,
                lane_of(&self.spin_difference, lane),
            );
            let rolling = select(touching, rolling, [0.0; 3]);
            owner_torque = add(owner_torque, rolling);
            partner_torque = sub(partner_torque, rolling);
        }
        set_lane(&mut self.owner_torque, lane, owner_torque);
        set_lane(&mut self.partner_torque, lane, partner_torque);
        let smaller_radius = if owner_radius < partner_radius {
            owner_radius
        } else {
            partner_radius
        };
        self.relative_overlap[lane] = if touching {
            contact.overlap / (2.0 * smaller_radius)
        } else {
            0.0
        };
    }
}

/// True when the environment variable `SHEETFLOW_NO_AVX512` is set: the lanes then run on
/// AVX2 even where the CPU has AVX-512, so that one machine can time both paths (the forces are
/// the same bit for bit; see the module's doc).
#[cfg(target_arch = "x86_64")]
fn avx512_declined() -> bool {
    static DECLINED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *DECLINED.get_or_init(|| std::env::var_os("SHEETFLOW_NO_AVX512").is_some())
}

#[inline(always)]
fn set_lane(values: &mut [[f64; BATCH]; 3], lane: usize, value: [f64; 3]) {
    for (axis, component) in value.into_iter().enumerate() {
        values[axis][lane] = component;
    }
}

#[inline(always)]
fn lane_of(values: &[[f64; BATCH]; 3], lane: usize) -> [f64; 3] {
    [values[0][lane], values[1][lane], values[2][lane]]
}

#[cfg(test)]
pub(super) mod tests {
    use super::super::sieve::Sieve;
    use super::super::{Grain, ParticleBox, pair_contact};
    use super::*;
    use crate::particles::bed::Random;
    use crate::particles::contact::{
        HertzMindlin, LinearRolling, LinearSpringDashpot, rotate_into_plane,
    };

    /// Pairs (2k, 2k + 1) near contact, some across the periodic x boundary, some with a fixed
    /// grain, with histories from none to far out of the tangent plane, some touching for the
    /// first time (no dashpot factor yet).
    pub(in crate::particles) fn pairs_near_contact(
        count: usize,
    ) -> (Particles, ParticleBox, Vec<ContactHistory>) {
        let domain = ParticleBox::periodic_over_floor([2e-3, 2e-3, 2e-2]);
        let mut random = Random::new(17);
        let mut particles = Particles::default();
        let mut histories = Vec::new();
        let mut uniform = |low: f64, high: f64| low + (high - low) * random.uniform();
        for k in 0..count {
            let (da, db) = (uniform(1.5e-4, 2.5e-4), uniform(1.5e-4, 2.5e-4));
            let a = [uniform(0.0, 2e-3), uniform(0.0, 2e-3), uniform(1e-3, 1e-2)];
            let direction = [uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)];
            let length = dot(direction, direction).sqrt();
            let distance = uniform(0.95, 1.02) * 0.5 * (da + db);
            let b = domain.wrap(add(a, scale(direction, distance / length)));
            particles.push(2 * k as u64, a, da, 2650.0, k % 7 == 3);
            particles.push(2 * k as u64 + 1, b, db, 2650.0, k % 11 == 5);
            for grain in [2 * k, 2 * k + 1] {
                particles.velocity[grain] = [uniform(-0.1, 0.1), uniform(-0.1, 0.1), 0.0];
                particles.angular_velocity[grain] = [uniform(-99.0, 99.0), 0.0, uniform(-9.0, 9.0)];
            }
            let tilt = [0.0, 1e-6, 1e-3, 0.1, 1.0][k % 5];
            histories.push(ContactHistory {
                stretch: [uniform(-1e-7, 1e-7), uniform(-1e-7, 1e-7), tilt * 1e-7],
                damping_scale: [0.0, 1.0, 3.5][k % 3],
            });
        }
        (particles, domain, histories)
    }

    /// The batch gives, bit for bit, what `pair_contact`, `rotate_into_plane` and the law give
    /// one pair at a time: same operations, whatever the vector width (the widest this CPU has,
    /// or with `portable` the baseline one), dry or `wet`.
    fn batch_matches_one_pair_at_a_time<L: ContactLaw>(
        law: &L,
        wet: Option<&WetRestitution>,
        portable: bool,
    ) {
        let count = 2 * BATCH + 13;
        let (particles, domain, histories) = pairs_near_contact(count);
        let dt = 1e-6;
        let mut batch = PairBatch::new();
        let (mut touching, mut cases) = (0, 0);
        for first in (0..count).step_by(BATCH) {
            let pairs = first..(first + BATCH).min(count);
            // A gap that keeps every pair, so that lanes that do not touch are checked too.
            let sieve = Sieve::new(&particles, &domain, 1.0, 0, 2 * count);
            for k in pairs.clone() {
                let owner = (2 * k, sphere(&particles, 2 * k));
                sieve.offer(&mut batch, owner, (2 * k + 1, k, 0));
            }
            assert_eq!(batch.len, pairs.len());
            batch.gather(&particles, 0, &histories, law.resists_rolling());
            if portable {
                batch.evaluate_lanes(law, wet, dt);
            } else {
                batch.evaluate(law, wet, dt);
            }
            let history: Vec<ContactHistory> =
                (0..batch.len).map(|lane| batch.history_of(lane)).collect();
            for (lane, k) in pairs.enumerate() {
                let owner = Grain::of(&particles, 2 * k);
                let (force, owner_torque, partner_torque) = batch.loads_of(lane);
                cases += 1;
                match pair_contact(&particles, &domain, &owner, 2 * k + 1) {
                    Some(mut contact) => {
                        touching += 1;
                        contact.damping_scale =
                            dashpot_factor(histories[k].damping_scale, wet, &contact);
                        let expected =
                            one_pair_loads(law, &particles, k, &contact, histories[k], dt);
                        assert!(batch.touching[lane], "pair {k}");
                        assert_eq!(
                            (force, owner_torque),
                            (expected[0], expected[1]),
                            "pair {k}"
                        );
                        assert_eq!(partner_torque, expected[2], "pair {k}");
                        assert_eq!(history[lane].stretch, expected[3], "pair {k}");
                        assert_eq!(
                            history[lane].damping_scale, contact.damping_scale,
                            "pair {k}"
                        );
                        assert!(contact.damping_scale > 0.0, "pair {k}");
                        let smaller = owner.radius.min(particles.radius[2 * k + 1]);
                        let relative = contact.overlap / (2.0 * smaller);
                        assert_eq!(batch.relative_overlap[lane], relative, "pair {k}");
                    }
                    None => {
                        assert!(!batch.touching[lane], "pair {k}");
                        assert_eq!((force, owner_torque), ([0.0; 3], [0.0; 3]), "pair {k}");
                        assert_eq!(partner_torque, [0.0; 3], "pair {k}");
                        assert_eq!(history[lane], ContactHistory::NONE, "pair {k}");
                    }
                }
            }
            batch.len = 0;
        }
        // Both outcomes, in fair numbers.
        assert!(
            touching > cases / 4 && touching < 3 * cases / 4,
            "{touching} of {cases}"
        );
    }

    /// What the law gives one pair at a time for pair k (grains 2k and 2k + 1) in `contact`,
    /// from its `history`: the force on the owner, the owner's and the partner's torques and
    /// the new tangential stretch.
    fn one_pair_loads<L: ContactLaw>(
        law: &L,
        particles: &Particles,
        k: usize,
        contact: &ContactGeometry,
        history: ContactHistory,
        dt: f64,
    ) -> [[f64; 3]; 4] {
        let mut stretch = rotate_into_plane(history.stretch, contact.normal);
        let expected = law.force(contact, &mut stretch, dt);
        let spin = cross(contact.normal, expected.tangential);
        let (owner_radius, partner_radius) = (particles.radius[2 * k], particles.radius[2 * k + 1]);
        let (mut owner_torque, mut partner_torque) =
            (scale(spin, owner_radius), scale(spin, partner_radius));
        if law.resists_rolling() {
            let rolling = law.rolling_torque(
                contact.normal,
                dot(expected.total, contact.normal),
                contact.effective_radius,
                sub(
                    particles.angular_velocity[2 * k],
                    particles.angular_velocity[2 * k + 1],
                ),
            );
            assert!(dot(rolling, rolling) > 0.0, "pair {k}: no rolling torque");
            owner_torque = add(owner_torque, rolling);
            partner_torque = sub(partner_torque, rolling);
        }
        [expected.total, owner_torque, partner_torque, stretch]
    }

    /// Grain i's centre and radius.
    pub(in crate::particles) fn sphere(particles: &Particles, i: usize) -> [f64; 4] {
        let [x, y, z] = particles.position[i];
        [x, y, z, particles.radius[i]]
    }

    #[test]
    fn a_batch_of_linear_contacts_matches_one_pair_at_a_time() {
        let law = LinearSpringDashpot::new(10.0, 20.0 / 7.0, 0.9, 0.9, 0.4);
        batch_matches_one_pair_at_a_time(&law, None, false);
        batch_matches_one_pair_at_a_time(&law, None, true);
        let wet = WetRestitution::new(0.9, 1e-3, 0.1);
        batch_matches_one_pair_at_a_time(&law, Some(&wet), false);
        batch_matches_one_pair_at_a_time(&law, Some(&wet), true);
    }

    #[test]
    fn a_batch_of_hertz_mindlin_contacts_matches_one_pair_at_a_time() {
        let law = HertzMindlin {
            young_modulus: 1e7,
            poisson_ratio: 0.25,
            restitution: 0.9,
            friction: 0.4,
        };
        batch_matches_one_pair_at_a_time(&law, None, false);
        batch_matches_one_pair_at_a_time(&law, None, true);
    }

    #[test]
    fn a_batch_of_rolling_contacts_matches_one_pair_at_a_time() {
        let law = LinearRolling {
            linear: LinearSpringDashpot::new(10.0, 20.0 / 7.0, 0.9, 0.9, 0.4),
            rolling_friction: 0.1,
        };
        batch_matches_one_pair_at_a_time(&law, None, false);
        batch_matches_one_pair_at_a_time(&law, None, true);
    }
}
