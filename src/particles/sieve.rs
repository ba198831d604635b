//! The sift of a chunk's listed pairs into batches ([`super::pairs`]).
//!
//! A listed pair `a`-`b` enters a batch only when its centres are closer than
//! `R_a + R_b + gap` (`gap` is the lubrication range, zero without lubrication):
//!
//! ```text
//! r = minimum_image(x_b - x_a),    kept  <=>  r . r < (R_a + R_b + gap)^2
//! ```
//!
//! A pair that is not kept does not touch, so it adds nothing. Every listed pair is sifted at
//! every DEM step, so this test costs as much as the contact law of the kept ones.
//!
//! Two forms give the same batches lane for lane, bit for bit:
//! - **one pair at a time** ([`Sieve::offer`]), on every CPU: each pair is written into the
//!   next lane, and the lane count goes up by one only when it is kept, so there is no branch;
//! - **four pairs at a time with AVX2** ([`Sieve::fill_avx2`]): the partners' centres and radii
//!   are loaded into vectors (each lane on its own, then shuffled into place: on the AMD Zen
//!   cores this is faster than the AVX2 gather instruction), and the separation, the minimum image and the test are made
//!   with the same IEEE operations as the scalar form (subtract, compare, multiply, add;
//!   nothing fused). The kept lanes are then compressed to the front of each vector (a
//!   permutation looked up by the mask of kept lanes) and stored after the batch's last kept
//!   lane with one vector store per array.
//!
//! Once four more pairs might not fit into the batch (more than `BATCH - 4` kept), the vector
//! form fills it one pair at a time, so that both forms hand on full batches, at the same pairs.

use super::contact::{dot, sub};
use super::pairs::{BATCH, PairBatch};
use super::{ParticleBox, Particles};

/// Where the sift of a chunk's list stands: the owner (its index within the chunk), the next
/// listed pair to offer, and the slot in the chunk's cross-chunk loads of the next pair whose
/// partner lives in another chunk.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SiftCursor {
    pub owner: usize,
    pub pair: usize,
    pub slot: usize,
}

/// What the sift of one chunk reads: the grains' centres (m) and radii (m), the box, the
/// lubrication range `gap` (m), and the chunk's grains `first..first + count`.
pub struct Sieve<'a> {
    position: &'a [[f64; 3]],
    radius: &'a [f64],
    domain: &'a ParticleBox,
    gap: f64,
    first: usize,
    count: usize,
}

impl<'a> Sieve<'a> {
    pub fn new(
        particles: &'a Particles,
        domain: &'a ParticleBox,
        gap: f64,
        first: usize,
        count: usize,
    ) -> Sieve<'a> {
        Sieve {
            position: &particles.position,
            radius: &particles.radius,
            domain,
            gap,
            first,
            count,
        }
    }

    /// Offer the chunk's listed pairs (`offsets`, `neighbours` as in
    /// [`super::neighbours::NeighbourChunk`]) from `cursor` on, until the batch is handed on
    /// (returns false, `cursor` at the next pair) or the list is done (returns true). The
    /// batch must be empty.
    pub fn fill(
        &self,
        batch: &mut PairBatch,
        (offsets, neighbours): (&[usize], &[u32]),
        cursor: &mut SiftCursor,
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            if avx2_sift_available() && self.position.len() < (i32::MAX / 3) as usize {
                // SAFETY: the CPU has AVX2 and POPCNT, and every grain index times three fits
                // an i32 (the gathers' offsets).
                return unsafe { self.fill_avx2(batch, (offsets, neighbours), cursor) };
            }
        }
        self.fill_one_at_a_time(batch, (offsets, neighbours), cursor)
    }

    /// [`Sieve::fill`] one pair at a time.
    pub fn fill_one_at_a_time(
        &self,
        batch: &mut PairBatch,
        (offsets, neighbours): (&[usize], &[u32]),
        cursor: &mut SiftCursor,
    ) -> bool {
        let SiftCursor {
            mut owner,
            mut pair,
            mut slot,
        } = *cursor;
        while owner < self.count {
            let end = offsets[owner + 1];
            let sphere = self.sphere(self.first + owner);
            while pair < end {
                (pair, slot) = self.offer_listed(batch, (owner, sphere), neighbours, (pair, slot));
                if batch.is_full() {
                    *cursor = SiftCursor { owner, pair, slot };
                    return false;
                }
            }
            owner += 1;
        }
        *cursor = SiftCursor { owner, pair, slot };
        true
    }

    /// Offer the listed pair `pair` (owning `slot` if its partner lives in another chunk) of
    /// the chunk's `local`-th grain, at `sphere`; returns the next pair and the next slot.
    #[inline(always)]
    fn offer_listed(
        &self,
        batch: &mut PairBatch,
        (local, sphere): (usize, [f64; 4]),
        neighbours: &[u32],
        (pair, slot): (usize, usize),
    ) -> (usize, usize) {
        let partner = neighbours[pair] as usize;
        self.offer(batch, (local, sphere), (partner, pair, slot));
        (pair + 1, slot + self.outside(partner) as usize)
    }

    /// Offer the pair of the grain at `owner_sphere` (centre and radius, m; `local` within its
    /// chunk) with grain `partner`, the `pair`-th of the chunk's list and owning `slot` of its
    /// cross-chunk loads: it is written into the next lane and kept when its centres are closer
    /// than `R_a + R_b + gap`, else overwritten by the next offer. The test is the one the
    /// geometry makes, so a pair that is not kept does not touch.
    #[inline(always)]
    pub fn offer(
        &self,
        batch: &mut PairBatch,
        (local, owner_sphere): (usize, [f64; 4]),
        (partner, pair, slot): (usize, usize, usize),
    ) {
        let lane = batch.len;
        let [x, y, z, owner_radius] = owner_sphere;
        let separation = self
            .domain
            .minimum_image(sub(self.position[partner], [x, y, z]));
        let reach = owner_radius + self.radius[partner] + self.gap;
        for (axis, component) in separation.into_iter().enumerate() {
            batch.separation[axis][lane] = component;
        }
        batch.owner[lane] = local as u32;
        batch.partner[lane] = partner as u32;
        batch.pair[lane] = pair as u32;
        batch.slot[lane] = slot as u32;
        batch.len += (dot(separation, separation) < reach * reach) as usize;
    }

    /// Grain i's centre and radius (m).
    #[inline(always)]
    fn sphere(&self, i: usize) -> [f64; 4] {
        let [x, y, z] = self.position[i];
        [x, y, z, self.radius[i]]
    }

    /// Whether grain `partner` lives in another chunk.
    #[inline(always)]
    fn outside(&self, partner: usize) -> bool {
        partner.wrapping_sub(self.first) >= self.count
    }

    /// The separations `x_b - x_a` (m, nearest image) from the owner's `centre` (m) to the
    /// four grains `partners`, and which of them lie closer than `R_a + R_b + gap` (all ones
    /// in a lane that does, `owner_radius` being R_a in every lane).
    ///
    /// # Safety
    /// The CPU must have AVX2, and every partner must index the grains.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn separations_avx2(
        &self,
        centre: [std::arch::x86_64::__m256d; 3],
        owner_radius: std::arch::x86_64::__m256d,
        partners: std::arch::x86_64::__m128i,
    ) -> ([std::arch::x86_64::__m256d; 3], std::arch::x86_64::__m256d) {
        use std::arch::x86_64::*;
        let grains = [
            _mm_extract_epi32::<0>(partners),
            _mm_extract_epi32::<1>(partners),
            _mm_extract_epi32::<2>(partners),
            _mm_extract_epi32::<3>(partners),
        ]
        .map(|grain| grain as usize);
        // SAFETY: as the caller promises.
        let (partner_centre, partner_radius) = unsafe {
            (
                triples(self.position.as_ptr(), grains),
                singles(self.radius.as_ptr(), grains),
            )
        };
        let mut separation = [_mm256_setzero_pd(); 3];
        for (axis, component) in separation.iter_mut().enumerate() {
            *component = _mm256_sub_pd(partner_centre[axis], centre[axis]);
        }
        for (axis, component) in separation.iter_mut().take(2).enumerate() {
            if self.domain.periodic[axis] {
                *component = minimum_image_avx2(*component, self.domain.size[axis]);
            }
        }
        let [sx, sy, sz] = separation;
        let distance_squared = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(sx, sx), _mm256_mul_pd(sy, sy)),
            _mm256_mul_pd(sz, sz),
        );
        let gap = _mm256_set1_pd(self.gap);
        let reach = _mm256_add_pd(_mm256_add_pd(owner_radius, partner_radius), gap);
        let close = _mm256_cmp_pd::<_CMP_LT_OQ>(distance_squared, _mm256_mul_pd(reach, reach));
        (separation, close)
    }

    /// [`Sieve::fill`] four pairs at a time (see the module's doc).
    ///
    /// # Safety
    /// The CPU must have AVX2 and POPCNT, and `3 * self.position.len()` must fit an i32.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,popcnt")]
    unsafe fn fill_avx2(
        &self,
        batch: &mut PairBatch,
        (offsets, neighbours): (&[usize], &[u32]),
        cursor: &mut SiftCursor,
    ) -> bool {
        use std::arch::x86_64::*;
        let (mut owner, mut pair, mut slot) = (cursor.owner, cursor.pair, cursor.slot);
        let lane_numbers = _mm_setr_epi32(0, 1, 2, 3);
        let (first, count) = (self.first as i32, self.count as i32);
        let (chunk_below, chunk_end) = (_mm_set1_epi32(first - 1), _mm_set1_epi32(first + count));
        while owner < self.count {
            let end = offsets[owner + 1];
            let global_owner = self.first + owner;
            let sphere = self.sphere(global_owner);
            let [x, y, z, owner_radius] = sphere;
            let centre = [_mm256_set1_pd(x), _mm256_set1_pd(y), _mm256_set1_pd(z)];
            let owner_radius = _mm256_set1_pd(owner_radius);
            while pair < end {
                if batch.len > BATCH - 4 {
                    // Four more might not fit: the batch is filled one pair at a time.
                    (pair, slot) =
                        self.offer_listed(batch, (owner, sphere), neighbours, (pair, slot));
                    if batch.is_full() {
                        *cursor = SiftCursor { owner, pair, slot };
                        return false;
                    }
                    continue;
                }
                let offered = (end - pair).min(4);
                let valid = _mm_cmpgt_epi32(_mm_set1_epi32(offered as i32), lane_numbers);
                let listed = if pair + 4 <= neighbours.len() {
                    // SAFETY: pair + 4 <= neighbours.len().
                    unsafe { _mm_loadu_si128(neighbours.as_ptr().add(pair) as *const __m128i) }
                } else {
                    let mut padded = [global_owner as u32; 4];
                    padded[..offered].copy_from_slice(&neighbours[pair..end]);
                    // SAFETY: `padded` holds four u32.
                    unsafe { _mm_loadu_si128(padded.as_ptr() as *const __m128i) }
                };
                // Lanes past the owner's list read the owner itself (a valid address).
                let partners = _mm_blendv_epi8(_mm_set1_epi32(global_owner as i32), listed, valid);
                // SAFETY: every partner is a grain index.
                let (separation, close) =
                    unsafe { self.separations_avx2(centre, owner_radius, partners) };
                let valid_wide = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(valid));
                let kept = _mm256_movemask_pd(_mm256_and_pd(close, valid_wide)) as usize;
                let inside = _mm_and_si128(
                    _mm_cmpgt_epi32(partners, chunk_below),
                    _mm_cmpgt_epi32(chunk_end, partners),
                );
                let outside_lanes = _mm_andnot_si128(inside, valid);
                let outside = _mm_movemask_ps(_mm_castsi128_ps(outside_lanes)) as usize;
                // SAFETY: the table has 16 rows of four i32.
                let before = unsafe { _mm_loadu_si128(SLOTS_BEFORE[outside].as_ptr().cast()) };
                let slots = _mm_add_epi32(_mm_set1_epi32(slot as i32), before);
                let pairs = _mm_add_epi32(_mm_set1_epi32(pair as i32), lane_numbers);
                let lanes = KeptLanes {
                    separation,
                    partners,
                    pairs,
                    slots,
                };
                // SAFETY: len <= BATCH - 4 (checked above).
                unsafe { lanes.store_avx2(batch, owner, kept) };
                batch.len += kept.count_ones() as usize;
                slot += outside.count_ones() as usize;
                pair += offered;
                if batch.is_full() {
                    *cursor = SiftCursor { owner, pair, slot };
                    return false;
                }
            }
            owner += 1;
        }
        *cursor = SiftCursor { owner, pair, slot };
        true
    }
}

/// One group's four lanes, before the kept ones are stored into a batch: the separations (m)
/// and the partners, places in the list and slots.
#[cfg(target_arch = "x86_64")]
struct KeptLanes {
    separation: [std::arch::x86_64::__m256d; 3],
    partners: std::arch::x86_64::__m128i,
    pairs: std::arch::x86_64::__m128i,
    slots: std::arch::x86_64::__m128i,
}

#[cfg(target_arch = "x86_64")]
impl KeptLanes {
    /// Store the lanes of the mask `kept` (bit k for lane k), in order, from the batch's lane
    /// `len` on, with `owner` (within its chunk) as their owner; the four lanes from `len` on
    /// are written, those past the kept ones with values that later offers overwrite.
    ///
    /// # Safety
    /// The CPU must have AVX2, and `batch.len <= BATCH - 4`.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn store_avx2(&self, batch: &mut PairBatch, owner: usize, kept: usize) {
        use std::arch::x86_64::*;
        // SAFETY: the tables have 16 rows of eight i32, and len <= BATCH - 4, so the four lanes
        // from len on lie inside every array of the batch.
        unsafe {
            let lane = batch.len;
            let wide = _mm256_loadu_si256(COMPRESS_F64[kept].as_ptr().cast());
            for (axis, component) in self.separation.into_iter().enumerate() {
                let packed = _mm256_permutevar8x32_ps(_mm256_castpd_ps(component), wide);
                let into = batch.separation[axis].as_mut_ptr().add(lane);
                _mm256_storeu_pd(into, _mm256_castps_pd(packed));
            }
            let narrow = _mm256_loadu_si256(COMPRESS_U32[kept].as_ptr().cast());
            let owners = _mm_set1_epi32(owner as i32);
            _mm_storeu_si128(batch.owner.as_mut_ptr().add(lane).cast(), owners);
            for (values, into) in [
                (self.partners, batch.partner.as_mut_ptr()),
                (self.pairs, batch.pair.as_mut_ptr()),
                (self.slots, batch.slot.as_mut_ptr()),
            ] {
                let wide_values = _mm256_castsi128_si256(values);
                let packed = _mm256_permutevar8x32_epi32(wide_values, narrow);
                let packed = _mm256_castsi256_si128(packed);
                _mm_storeu_si128(into.add(lane).cast(), packed);
            }
        }
    }
}

/// The x, y and z components of `values[i]` for the four indices `at`, one vector per
/// component (lane k from `at[k]`).
///
/// # Safety
/// `values` must point to an array holding every index in `at`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn triples(values: *const [f64; 3], at: [usize; 4]) -> [std::arch::x86_64::__m256d; 3] {
    use std::arch::x86_64::*;
    // SAFETY: as the caller promises.
    unsafe {
        let first = |k: usize| values.add(at[k]) as *const f64;
        let [a, b, c, d] = [0, 1, 2, 3].map(|k| _mm_loadu_pd(first(k)));
        let z = [0, 1, 2, 3].map(|k| first(k).add(2));
        let x = _mm256_set_m128d(_mm_unpacklo_pd(c, d), _mm_unpacklo_pd(a, b));
        let y = _mm256_set_m128d(_mm_unpackhi_pd(c, d), _mm_unpackhi_pd(a, b));
        [x, y, singles_at(z)]
    }
}

/// `values[i]` for the four indices `at` (lane k from `at[k]`).
///
/// # Safety
/// `values` must point to an array holding every index in `at`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn singles(values: *const f64, at: [usize; 4]) -> std::arch::x86_64::__m256d {
    // SAFETY: as the caller promises.
    unsafe { singles_at(at.map(|i| values.add(i))) }
}

/// The four f64 at `addresses` (lane k from `addresses[k]`).
///
/// # Safety
/// Every address must be valid for an f64 read.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn singles_at(addresses: [*const f64; 4]) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    // SAFETY: as the caller promises.
    unsafe {
        let low = _mm_loadh_pd(_mm_load_sd(addresses[0]), addresses[1]);
        let high = _mm_loadh_pd(_mm_load_sd(addresses[2]), addresses[3]);
        _mm256_set_m128d(high, low)
    }
}

/// The minimum image of four separations along a periodic axis of `length` (m): as
/// [`ParticleBox::minimum_image`], `value - length * (+1, 0 or -1)`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn minimum_image_avx2(
    value: std::arch::x86_64::__m256d,
    length: f64,
) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    let (one, half) = (_mm256_set1_pd(1.0), 0.5 * length);
    let above = _mm256_cmp_pd::<_CMP_GT_OQ>(value, _mm256_set1_pd(half));
    let below = _mm256_cmp_pd::<_CMP_LT_OQ>(value, _mm256_set1_pd(-half));
    let images = _mm256_sub_pd(_mm256_and_pd(above, one), _mm256_and_pd(below, one));
    _mm256_sub_pd(value, _mm256_mul_pd(_mm256_set1_pd(length), images))
}

/// Whether this CPU runs [`Sieve::fill_avx2`], and the sift has not been declined by setting
/// the environment variable `SHEETFLOW_SCALAR_SIFT` (so that one machine can time both forms).
#[cfg(target_arch = "x86_64")]
fn avx2_sift_available() -> bool {
    static AVAILABLE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVAILABLE.get_or_init(|| {
        std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("popcnt")
            && std::env::var_os("SHEETFLOW_SCALAR_SIFT").is_none()
    })
}

/// For each mask of kept lanes (bit k for lane k of four f64), the 32-bit element indices that
/// move the kept lanes, in order, to the front of a vector of four f64 (two elements each).
const COMPRESS_F64: [[i32; 8]; 16] = compress_table(2);

/// The same for four u32 in the low half of a vector of eight.
const COMPRESS_U32: [[i32; 8]; 16] = compress_table(1);

/// For each mask of lanes whose partner lives in another chunk, how many such lanes come before
/// each lane.
const SLOTS_BEFORE: [[i32; 4]; 16] = slots_before();

const fn compress_table(elements_per_lane: usize) -> [[i32; 8]; 16] {
    let mut table = [[0; 8]; 16];
    let mut mask = 0;
    while mask < 16 {
        let (mut kept, mut lane) = (0, 0);
        while lane < 4 {
            if mask & (1 << lane) != 0 {
                let mut element = 0;
                while element < elements_per_lane {
                    table[mask][kept * elements_per_lane + element] =
                        (lane * elements_per_lane + element) as i32;
                    element += 1;
                }
                kept += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
}

const fn slots_before() -> [[i32; 4]; 16] {
    let mut table = [[0; 4]; 16];
    let mut mask = 0;
    while mask < 16 {
        let mut lane = 1;
        while lane < 4 {
            table[mask][lane] = table[mask][lane - 1] + ((mask >> (lane - 1)) & 1) as i32;
            lane += 1;
        }
        mask += 1;
    }
    table
}

#[cfg(test)]
mod tests {
    use super::super::pairs::tests::{pairs_near_contact, sphere};
    use super::super::{Grain, pair_contact};
    use super::*;
    use crate::particles::bed::Random;

    /// Without a gap, a batch keeps exactly the pairs that touch, in the order offered.
    #[test]
    fn offers_keep_exactly_the_touching_pairs() {
        let count = 3 * BATCH;
        let (particles, domain, _) = pairs_near_contact(count);
        let sieve = Sieve::new(&particles, &domain, 0.0, 0, 2 * count);
        let mut batch = PairBatch::new();
        let mut kept = Vec::new();
        for k in 0..count {
            let before = batch.len;
            let owner = (2 * k, sphere(&particles, 2 * k));
            sieve.offer(&mut batch, owner, (2 * k + 1, k, 0));
            let owner = Grain::of(&particles, 2 * k);
            let touches = pair_contact(&particles, &domain, &owner, 2 * k + 1).is_some();
            assert_eq!(batch.len - before, touches as usize, "pair {k}");
            if touches {
                kept.push(k as u32);
            }
            if batch.is_full() {
                assert_eq!(&batch.pair[..], &kept[..BATCH]);
                kept.drain(..BATCH);
                batch.len = 0;
            }
        }
        assert_eq!(&batch.pair[..batch.len], &kept[..]);
    }

    /// One kept lane: owner, partner, place in the list, slot, and the separation's bits.
    type Lane = (u32, u32, u32, u32, [u64; 3]);

    /// Sift a whole list with `fill` (either form), a batch at a time; the kept lanes in order
    /// and the final cursor.
    fn sift_all(
        fill: impl Fn(&mut PairBatch, &mut SiftCursor) -> bool,
    ) -> (Vec<Lane>, SiftCursor, usize) {
        let (mut batch, mut cursor) = (PairBatch::new(), SiftCursor::default());
        let (mut lanes, mut batches) = (Vec::new(), 0);
        loop {
            let done = fill(&mut batch, &mut cursor);
            assert!(
                done || batch.is_full(),
                "handed on with {} lanes",
                batch.len
            );
            for lane in 0..batch.len {
                let separation = [0, 1, 2].map(|axis| batch.separation[axis][lane].to_bits());
                let (owner, partner) = (batch.owner[lane], batch.partner[lane]);
                lanes.push((
                    owner,
                    partner,
                    batch.pair[lane],
                    batch.slot[lane],
                    separation,
                ));
            }
            batch.len = 0;
            batches += 1;
            if done {
                return (lanes, cursor, batches);
            }
        }
    }

    /// The four-lane sift keeps the same pairs as the one-pair sift, in the same order, with the
    /// same separations bit for bit and the same slots: on a chunk in the middle of the grains
    /// (partners inside and outside it), with lists of 0 to 9 partners (full groups of four and
    /// partial ones), pairs across the periodic sides, and with and without a gap (one that
    /// keeps every pair among them, so that a group of four fills a batch to the last lane).
    #[test]
    fn four_lane_sift_keeps_what_the_one_pair_sift_keeps() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("skipped: this CPU has no AVX2");
            return;
        }
        let (particles, domain, _) = pairs_near_contact(400);
        let grains = particles.len();
        let (first, count) = (100, 600);
        let mut random = Random::new(5);
        let (mut offsets, mut neighbours) = (vec![0], Vec::new());
        for local in 0..count {
            let owner = first + local;
            let listed = (random.uniform() * 10.0) as usize;
            for k in 0..listed {
                // The grain's mate (near contact) first, then grains anywhere.
                let partner = if k == 0 {
                    owner ^ 1
                } else {
                    (random.uniform() * grains as f64) as usize % grains
                };
                neighbours.push(partner as u32);
            }
            offsets.push(neighbours.len());
        }
        let outside = neighbours
            .iter()
            .filter(|&&partner| !(first..first + count).contains(&(partner as usize)))
            .count();
        // A gap of 1 m keeps every pair, so that groups of four fill the batch exactly.
        for gap in [0.0, 1e-4, 1.0] {
            let sieve = Sieve::new(&particles, &domain, gap, first, count);
            let list = (&offsets[..], &neighbours[..]);
            let scalar = sift_all(|batch, cursor| sieve.fill_one_at_a_time(batch, list, cursor));
            // SAFETY: the CPU has AVX2 (checked above) and POPCNT (every AVX2 CPU has it).
            let vector = sift_all(|batch, cursor| unsafe { sieve.fill_avx2(batch, list, cursor) });
            let differs = (scalar.0.iter().zip(&vector.0)).position(|(a, b)| a != b);
            assert_eq!(differs, None, "gap {gap}: first differing lane");
            assert_eq!(scalar.0.len(), vector.0.len(), "gap {gap}");
            assert_eq!(scalar.1, vector.1, "gap {gap}");
            let end = SiftCursor {
                owner: count,
                pair: neighbours.len(),
                slot: outside,
            };
            assert_eq!(vector.1, end, "gap {gap}");
            // Enough kept pairs for several batches, and some dropped unless the gap keeps all.
            let (kept, listed) = (scalar.0.len(), neighbours.len());
            assert!(kept > 4 * BATCH, "{kept} of {listed}");
            assert_eq!(kept == listed, gap == 1.0, "{kept} of {listed}");
            assert_eq!(vector.2, scalar.2, "gap {gap}: batches");
        }
    }
}
