//! The one recipe that turns a validation condition into a case file.
//!
//! From the source come only the physics: grain diameter and density, fluid, forcing (a
//! steady drive, a slope, or a free stream matched to the measured velocities) and the
//! restitution and friction where the source states them. Everything else is this recipe, the
//! same for every condition (no per-condition tuning):
//!
//! | what | recipe |
//! |---|---|
//! | plan of the column | `PLAN_GRAINS` = 16 x 8 grain diameters, periodic in x and y (`--quick`: 8 x 4; `--plan XxY` for a variant, see `variants`) |
//! | cells | 4 D across; vertically D x clamp(round(delta_s / 10 D), 1, 4), so at least about ten cells span the expected sheet layer |
//! | porosity kernel | hat of half-width 2 D (at least a cell): narrower kernels on cells of 1 D let d(eps)/dt drive metre-per-second vertical velocities in the bed as grains cross the thin cells |
//! | expected sheet layer and erosion | Dohmen-Janssen et al. (2001) eqs. 4-7: delta_s = 13 theta D and d_c = 4.5 theta D (35 and 7.8 for D < 0.2 mm) |
//! | mobile bed | max(10 D, 3 d_c + 6 D) deep, at a packing of 0.6, on a hexagonal rough layer of fixed grains, poured and settled |
//! | contacts | linear spring-dashpot, k_n from an overlap of 4 % of D (`target_overlap`; 2 % before version 0.2.0) at an impact speed of max(0.3 m/s, 5 u*, U_max / 2), u* = sqrt(theta (s - 1) g D), U_max the peak free stream of an oscillatory row (grains thrown up into the wave boundary layer come down at up to about half of it: at 5 u* alone the I2 and E2 columns met overlaps of 5-6 % at the crest and stopped at the overlap guard); k_t = 2/7 k_n; restitution 0.9 and friction 0.4 unless the source gives them, the restitution falling with the collision's Stokes number in the fluid (`contact.wet_collisions = "legendre"`, e = e_dry exp(-35/St), since version 0.3.0) |
//! | start | steady runs: the log law of u* over the bed (z0 = 2.5 D / 30), so the flow does not jolt the bed; oscillatory runs: at rest, at the free stream's zero up-crossing |
//! | drag | Di Felice (1994), valid from Stokes flow to Re_p of 10^4 (the validation spans Re_p = 5 to 500); where the source measured the settling velocity w_s of its (non-spherical) grains, the drag is scaled by the factor that makes one grain settle at w_s in still water (`coupling.drag_factor`), as SedFoam's shape factor does |
//! | turbulence | the two-phase k-epsilon column closure (`fluid.turbulence = "k_epsilon"`; the mixing length before version 0.3.0), free-slip lid; turbulent dispersion of the grains by a well-mixed Langevin walk of sigma^2 = 2k/3 (`coupling.turbulent_dispersion`) |
//! | the fluid a grain sees | interpolated at the grain's own centre from the grid (`coupling.seen_fluid = "local"`; the porosity kernel's average before version 0.3.0); the porosity and the reaction keep the wide kernel |
//! | pore water | the porosity rate of the fluid's continuity centred on the step (`coupling.porosity_rate = "centred"`), with its own step bound of 2.9 drag relaxation times |
//! | bed | grains that stay calm with every neighbour sleep as fixed grains (`particles.sleep = true`) and wake when touched or when their drag changes |
//! | time steps | fluid: CFL 0.4, at most `MAX_FLUID_STEP` = 1 ms (0.2 ms before version 0.3.0), the vertical viscous stresses implicit (`time.vertical_diffusion = "implicit"`); DEM: t_c / 10 (the default `time.dem_fraction`; t_c / 20 before version 0.2.0) |
//! | oscillatory runs | one period of spin-up, then `PERIODS` periods compared |
//! | water above the bed in a tunnel column | up to z_match, the height where the source measured its free stream and mean current, so that the current held under the lid stands where it was measured (since version 0.3.0; 200 mm for the B rows, 108 mm for C11, 80 mm for MA5010 and FA5010, 250 mm for D12); where the source states none (the mobile-bed rows of Dohmen-Janssen et al.), max(20 mm, 2 delta_w), delta_w = 0.09 k_s (a / k_s)^0.82 the wave boundary layer (Fredsoe 1984 fit), k_s = 2.5 D, a = U_1 T / 2 pi (`validate --lid` for a variant) |

/// Plan of the column in grain diameters (x, y).
pub const PLAN_GRAINS: [f64; 2] = [16.0, 8.0];
/// Plan of the `--quick` columns in grain diameters.
pub const QUICK_PLAN_GRAINS: [f64; 2] = [8.0, 4.0];
/// Horizontal cell size in grain diameters.
pub const HORIZONTAL_CELL_GRAINS: f64 = 4.0;
/// Bulk solid fraction of the poured bed, for the grain count.
pub const BED_PACKING: f64 = 0.6;
/// Contact overlap (fraction of D) at the impact speed, which sets k_n: 4 % since version
/// 0.2.0 (2 % before). The contact time grows with the overlap (t_c = pi delta / v for a linear
/// spring), so the DEM step doubles; B8 on the quick plan carried +77.9 and +80.7 (seed 1),
/// +82.9 and +81.3 (seed 2) e-6 m^2/s in its compared periods under it and t_c/10, against
/// +77.7 under 2 % and t_c/20 (validation/README.md, "The DEM step and the contacts' softness").
pub const TARGET_OVERLAP: f64 = 0.04;
/// Smallest impact speed of the target overlap (m/s).
pub const MIN_IMPACT_SPEED: f64 = 0.3;
/// Impact speed of the target overlap in friction velocities.
pub const IMPACT_FRICTION_VELOCITIES: f64 = 5.0;
/// Impact speed of the target overlap as a fraction of the peak free stream (oscillatory rows).
pub const IMPACT_FREE_STREAM_FRACTION: f64 = 0.5;
/// The neighbour lists' skin, in diameters of the grains' contact distance (`particles.skin`).
pub const SKIN: f64 = 0.25;
/// Periods compared after the one period of spin-up.
pub const PERIODS: usize = 3;
/// Largest fluid step (s), `time.max_dt`: 1 ms since version 0.3.0 (0.2 ms before). Under it
/// the automatic step is set by the CFL number, the pore water's bound of the centred porosity
/// rate and the step's growth limit; B8 on the quick plan carried 27.29 +- 2.19 (three seeds)
/// under it against 27.83 +- 1.26 under 0.2 ms (validation/README.md, "The pore water's step
/// bound, ...").
pub const MAX_FLUID_STEP: f64 = 1.0e-3;

/// The grains and fluid of a condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Grain diameter D (m).
    pub diameter: f64,
    /// Grain density (kg/m^3).
    pub grain_density: f64,
    /// Fluid density (kg/m^3) and dynamic viscosity (Pa s).
    pub fluid_density: f64,
    pub viscosity: f64,
    /// Normal restitution and friction coefficient of the contacts.
    pub restitution: f64,
    pub friction: f64,
    /// Measured settling velocity of one grain in still water (m/s), where the source gives it.
    pub settling_velocity: Option<f64>,
}

impl Material {
    /// Reduced gravity (s - 1) g of the grains in the fluid (m/s^2).
    pub fn reduced_gravity(&self) -> f64 {
        (self.grain_density / self.fluid_density - 1.0) * sheetflow::forcing::GRAVITY
    }

    /// The transport-rate scale sqrt((s - 1) g D^3) (m^2/s): q_s = Phi times this.
    pub fn transport_scale(&self) -> f64 {
        (self.reduced_gravity() * self.diameter.powi(3)).sqrt()
    }

    /// The factor on the Di Felice drag that makes one grain settle at the measured velocity:
    /// its buoyant weight over the drag at that velocity in clear water (1 without one).
    pub fn drag_factor(&self) -> f64 {
        let Some(velocity) = self.settling_velocity else {
            return 1.0;
        };
        sheetflow::coupling::drag::DragModel::DiFelice.factor_for_settling_velocity(
            self.diameter,
            self.grain_density,
            velocity,
            self.fluid_density,
            self.viscosity,
        )
    }
}

/// How the flow is driven.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// A driving pressure gradient `acceleration` = -(1/rho) dp/dx (m/s^2).
    PressureGradient { acceleration: f64 },
    /// Gravity tilted by the slope S = sin(alpha).
    Slope { slope: f64 },
    /// Free stream U = current + U1 cos(w t + phase) + U2 cos(2 (w t + phase)) (m/s, s).
    Oscillatory {
        u1: f64,
        u2: f64,
        period: f64,
        current: f64,
        /// The height above the bed (m) where the source measured the free stream and its mean
        /// `current` (Kranenburg et al.'s z_match), for `validate --lid z_match`; None where the
        /// source does not state it.
        matching_height: Option<f64>,
    },
}

/// A validation column: material, drive, expected regime and run length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Column {
    pub material: Material,
    pub drive: Drive,
    /// Shields number the source gives (peak for waves), for the expected sheet layer.
    pub shields: f64,
    /// Water depth above the bed (m); None: the tunnel recipe.
    pub water_depth: Option<f64>,
    /// Start a steady run at the log law of the friction velocity (otherwise at rest).
    pub log_law_start: bool,
    /// End of a steady run (s); oscillatory runs last 1 + PERIODS periods.
    pub end: f64,
    /// `--quick`: the small plan.
    pub quick: bool,
    /// The plan in grain diameters (x, y) when a run asks for another than the recipe's
    /// (`validate --plan`, for the sensitivity to the domain's size); None: the recipe's.
    pub plan_grains: Option<[f64; 2]>,
    /// The geometric standard deviation sigma_g of the grains' sizes by mass when a run asks
    /// for a spread (`validate --size-spread`, [`SizeSpread`]); None: equal spheres of D.
    pub size_spread: Option<f64>,
}

/// Expected sheet-layer thickness delta_s and erosion depth d_c (m) at Shields number `theta`
/// (Dohmen-Janssen et al. 2001, eqs. 4-7).
pub fn expected_sheet_and_erosion(diameter: f64, theta: f64) -> (f64, f64) {
    let fine = diameter < 2e-4;
    let (sheet, erosion) = if fine { (35.0, 7.8) } else { (13.0, 4.5) };
    (sheet * theta * diameter, erosion * theta * diameter)
}

/// Depth of the mobile bed (m).
pub fn bed_depth(diameter: f64, theta: f64) -> f64 {
    let (_, erosion) = expected_sheet_and_erosion(diameter, theta);
    (10.0 * diameter).max(3.0 * erosion + 6.0 * diameter)
}

/// Vertical cell size (m).
pub fn vertical_cell(diameter: f64, theta: f64) -> f64 {
    let (sheet, _) = expected_sheet_and_erosion(diameter, theta);
    diameter * (sheet / (10.0 * diameter)).round().clamp(1.0, 4.0)
}

/// Wave boundary-layer thickness (m) for orbital amplitude `excursion` (m) over grains of
/// `diameter` (Fredsoe 1984 fit, k_s = 2.5 D).
pub fn wave_boundary_layer(excursion: f64, diameter: f64) -> f64 {
    let roughness = 2.5 * diameter;
    0.09 * roughness * (excursion / roughness).powf(0.82)
}

/// Second-order Stokes amplitudes (U1, U2) whose largest and smallest velocities are `u_on`
/// (> 0) and `u_off` (< 0): the largest is U1 + U2 at the crest; the smallest is U2 - U1 while
/// U2 <= U1 / 4 and -U1^2 / (8 U2) - U2 beyond (the trough splits in two).
pub fn stokes2_matched(u_on: f64, u_off: f64) -> (f64, f64) {
    let trough = |u2: f64| {
        let u1 = u_on - u2;
        if u2 <= 0.25 * u1 {
            u2 - u1
        } else {
            -u1 * u1 / (8.0 * u2) - u2
        }
    };
    // The trough rises monotonically with U2 from -u_on at U2 = 0; bisect.
    let (mut low, mut high) = (0.0, 0.5 * u_on);
    for _ in 0..200 {
        let middle = 0.5 * (low + high);
        if trough(middle) < u_off {
            low = middle;
        } else {
            high = middle;
        }
    }
    let u2 = 0.5 * (low + high);
    (u_on - u2, u2)
}

/// Phase (degrees) at which the free stream U1 cos(p) + U2 cos(2 p) is zero and rising, so a
/// run starting from rest starts at that phase.
pub fn upcrossing_phase(u1: f64, u2: f64) -> f64 {
    let cosine = if u2.abs() < 1e-12 {
        0.0
    } else {
        (-u1 + (u1 * u1 + 8.0 * u2 * u2).sqrt()) / (4.0 * u2)
    };
    -cosine.acos().to_degrees()
}

/// Number of mobile grains of a bed `depth` deep over `area`.
/// A spread of grain sizes as a sieve analysis states it: log-normal by mass around the
/// source's D50 (m) with the geometric standard deviation `sigma_g` (-), in
/// [`SPREAD_CLASSES`] sieve classes half a `ln sigma_g` wide, centred at D50 sigma_g^-1,
/// sigma_g^-1/2, D50, sigma_g^1/2 and sigma_g, each holding the log-normal's mass between its
/// edges, over the central 79 % of the mass (D11 to D89; renormalised). Sieved quartz sands
/// state sigma_g = 1.29-1.33 (Dohmen-Janssen et al. 2001, Table 1: 1.30, 1.29 and 1.33 for
/// their 0.13, 0.21 and 0.32 mm sands). The classes are symmetric about D50 by mass, so the
/// median by mass is D50; the largest grain is D50 sigma_g, 1.3 D50 at 1.3, for which the quick
/// plan widens to 8 x 5 D50 ([`Column::plan_in_grains`]); under one contact stiffness the
/// smallest pair's contact time is 0.67 of two D50 grains' (t_c grows as the square root of
/// the pair's mass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SizeSpread {
    /// Median diameter by mass D50 (m).
    pub d50: f64,
    /// Geometric standard deviation (-), at least 1.
    pub sigma_g: f64,
}

/// Sieve classes of a [`SizeSpread`].
pub const SPREAD_CLASSES: usize = 5;

/// Width of a sieve class of a [`SizeSpread`] in units of `ln sigma_g`.
const SPREAD_CLASS_WIDTH: f64 = 0.5;

impl SizeSpread {
    /// The classes as [diameter (m), fraction by number] pairs, the program's
    /// `particles.size_distribution.list`.
    pub fn classes(&self) -> Vec<[f64; 2]> {
        let by_mass = self.mass_fractions();
        let numbers: Vec<f64> = by_mass
            .iter()
            .map(|[diameter, mass]| mass / diameter.powi(3))
            .collect();
        let total: f64 = numbers.iter().sum();
        by_mass
            .iter()
            .zip(numbers)
            .map(|([diameter, _], number)| [*diameter, number / total])
            .collect()
    }

    /// The classes as [diameter (m), fraction by mass] pairs.
    pub fn mass_fractions(&self) -> Vec<[f64; 2]> {
        let half = (SPREAD_CLASSES / 2) as f64;
        let pairs: Vec<[f64; 2]> = (0..SPREAD_CLASSES)
            .map(|class| {
                let centre = (class as f64 - half) * SPREAD_CLASS_WIDTH;
                let edges = [
                    centre - 0.5 * SPREAD_CLASS_WIDTH,
                    centre + 0.5 * SPREAD_CLASS_WIDTH,
                ];
                let diameter = self.d50 * self.sigma_g.powf(centre);
                [diameter, standard_normal_mass(edges)]
            })
            .collect();
        let total: f64 = pairs.iter().map(|pair| pair[1]).sum();
        pairs.iter().map(|&[d, mass]| [d, mass / total]).collect()
    }

    /// The mean grain volume by number over that of a D50 grain (-).
    pub fn mean_volume_fraction(&self) -> f64 {
        self.classes()
            .iter()
            .map(|[diameter, number]| number * (diameter / self.d50).powi(3))
            .sum()
    }

    /// The median diameter by number (m), as the program takes it from the list.
    pub fn number_median(&self) -> f64 {
        sheetflow::particles::bed::SizeDistribution::list(&self.classes()).median()
    }
}

/// The standard normal distribution's probability between `edges` (Simpson's rule on 400
/// intervals over a bin of half a standard deviation: its error, of order h^4, lies far below
/// the 2e-4 to which the test compares the bins with the normal's tabulated masses).
fn standard_normal_mass(edges: [f64; 2]) -> f64 {
    let intervals = 400;
    let step = (edges[1] - edges[0]) / intervals as f64;
    let density = |z: f64| (-0.5 * z * z).exp() / std::f64::consts::TAU.sqrt();
    let inner: f64 = (1..intervals)
        .map(|i| {
            let weight = if i % 2 == 1 { 4.0 } else { 2.0 };
            weight * density(edges[0] + i as f64 * step)
        })
        .sum();
    step / 3.0 * (density(edges[0]) + inner + density(edges[1]))
}

pub fn grain_count(diameter: f64, depth: f64, area: f64) -> usize {
    let grain = std::f64::consts::PI / 6.0 * diameter.powi(3);
    (BED_PACKING * depth * area / grain).round() as usize
}

impl Column {
    /// Friction velocity sqrt(theta (s - 1) g D) of the source's Shields number (m/s).
    pub fn friction_velocity(&self) -> f64 {
        (self.shields * self.material.reduced_gravity() * self.material.diameter).sqrt()
    }

    /// The impact speed at which contacts overlap by [`TARGET_OVERLAP`] (m/s):
    /// max([`MIN_IMPACT_SPEED`], [`IMPACT_FRICTION_VELOCITIES`] u*,
    /// [`IMPACT_FREE_STREAM_FRACTION`] U_max), U_max = |current| + U1 + U2 the peak free stream
    /// of an oscillatory drive (zero for a steady one).
    pub fn impact_speed(&self) -> f64 {
        let peak_free_stream = match self.drive {
            Drive::Oscillatory {
                u1, u2, current, ..
            } => current.abs() + u1.abs() + u2.abs(),
            _ => 0.0,
        };
        (IMPACT_FRICTION_VELOCITIES * self.friction_velocity())
            .max(MIN_IMPACT_SPEED)
            .max(IMPACT_FREE_STREAM_FRACTION * peak_free_stream)
    }

    /// The plan in grain diameters: `plan_grains`, or the recipe's (`--quick`: the small one),
    /// widened where a size spread's largest grains need more room: the periodic minimum image
    /// needs three of the largest grains' list reach (their diameter times 1 + [`SKIN`])
    /// across, 4.9 D50 for sigma_g = 1.3, so the quick plan becomes 8 x 5 D50 under it.
    pub fn plan_in_grains(&self) -> [f64; 2] {
        let plan = match (self.plan_grains, self.quick) {
            (Some(grains), _) => grains,
            (None, true) => QUICK_PLAN_GRAINS,
            (None, false) => PLAN_GRAINS,
        };
        let largest = self.size_spread.map_or(1.0, |sigma_g| sigma_g);
        let least = (3.0 * (1.0 + SKIN) * largest).ceil();
        match self.plan_grains {
            Some(_) => plan,
            None => plan.map(|grains| grains.max(least)),
        }
    }

    fn plan(&self) -> [f64; 2] {
        self.plan_in_grains().map(|g| g * self.material.diameter)
    }

    /// Water depth above the bed (m): the case's; else for an oscillatory drive the height
    /// where the source measured its free stream and mean current (a tunnel row's z_match,
    /// since version 0.3.0), or, where it states none, twice the wave boundary layer (at least
    /// 20 mm).
    pub fn water(&self) -> f64 {
        match (self.water_depth, self.drive) {
            (Some(depth), _) => depth,
            (
                None,
                Drive::Oscillatory {
                    matching_height: Some(height),
                    ..
                },
            ) => height,
            (None, Drive::Oscillatory { u1, u2, period, .. }) => {
                let excursion = (u1 + u2) * period / std::f64::consts::TAU;
                (2.0 * wave_boundary_layer(excursion, self.material.diameter)).max(0.02)
            }
            (None, _) => 0.02,
        }
    }

    /// End time (s).
    pub fn end_time(&self) -> f64 {
        match self.drive {
            Drive::Oscillatory { period, .. } => (1 + PERIODS) as f64 * period,
            _ => self.end,
        }
    }

    /// The `[particles]` line of the grains' sizes, their number over a bed `bed` (m) deep on
    /// the plan `plan` (m), and the porosity kernel's half-width in the case's unit of
    /// diameters: equal spheres of D, or the size spread's sieve classes (more grains for the
    /// same bed, the kernel still 2 D50 wide in the unit of their number median).
    fn grain_sizes(&self, bed: f64, plan: [f64; 2]) -> (String, usize, f64) {
        let d = self.material.diameter;
        let equal_count = grain_count(d, bed, plan[0] * plan[1]);
        let Some(sigma_g) = self.size_spread else {
            return (format!("diameter = {d}"), equal_count, 2.0);
        };
        let spread = SizeSpread { d50: d, sigma_g };
        let count = (equal_count as f64 / spread.mean_volume_fraction()).round() as usize;
        let classes: Vec<String> = spread
            .classes()
            .iter()
            .map(|[diameter, number]| format!("[{diameter}, {number}]"))
            .collect();
        (
            format!("size_distribution = {{ list = [{}] }}", classes.join(", ")),
            count,
            2.0 * d / spread.number_median(),
        )
    }

    /// The case file text.
    pub fn case_text(&self, title: &str) -> String {
        let m = &self.material;
        let d = m.diameter;
        let plan = self.plan();
        let bed = bed_depth(d, self.shields);
        let dz = vertical_cell(d, self.shields);
        let rough = d;
        let bed_top = rough + bed;
        let height_raw = bed_top + self.water();
        let layers = (height_raw / dz).ceil() as usize;
        let height = layers as f64 * dz;
        let cells =
            plan.map(|size| ((size / (HORIZONTAL_CELL_GRAINS * d)).round() as usize).max(1));
        let (sizes, count, kernel_width) = self.grain_sizes(bed, plan);
        let end = self.end_time();
        let (forcing, output) = self.forcing_and_output(end);
        let initial = if self.log_law_start {
            format!(
                "initial_velocity = {{ log_law = {{ friction_velocity = {}, bed = {bed_top}, roughness = {} }} }}\n",
                self.friction_velocity(),
                2.5 * d / 30.0
            )
        } else {
            String::new()
        };
        let impact_speed = self.impact_speed();
        // Grains are poured from just above the rough layer up to twice the bed's depth.
        let insert = [rough + 0.75 * d, (rough + 2.0 * bed).min(height - 0.6 * d)];
        format!(
            "# {title}\n# Built by `sheetflow validate` from the validation recipe \
             (src/bin/sheetflow/validation/recipe.rs); every number below comes from the source's conditions \
             or from that recipe.\n\n\
             [domain]\nsize = [{}, {}, {height}]\ncells = [{}, {}, {layers}]\n\n\
             [boundaries]\nx = \"periodic\"\ny = \"periodic\"\nbottom = \"no_slip\"\ntop = \"free_slip\"\n\n\
             [fluid]\ndensity = {}\nviscosity = {}\nturbulence = \"k_epsilon\"\n{initial}\n\
             {forcing}\n\
             [particles]\n{sizes}\ndensity = {}\ncount = {count}\ninsert_between = [{}, {}]\n\
             rough_bed = \"hexagonal\"\nskin = {SKIN}\nsleep = true\n\n\
             [contact]\ntarget_overlap = {TARGET_OVERLAP}\nimpact_speed = {impact_speed}\n\
             restitution = {}\ntangential_restitution = {}\nfriction = {}\nwet_collisions = \"legendre\"\n\n\
             [settle]\ndamping = 100.0\ntolerance = 1e-4\nmin_time = 0.02\nmax_time = 2.0\n\n\
             [coupling]\ndrag = \"di_felice\"\nkernel_width = {kernel_width:?}\ndrag_factor = {}\nturbulent_dispersion = true\nseen_fluid = \"local\"\nporosity_rate = \"centred\"\n\n\
             [time]\nend = {end}\ndt = \"auto\"\ncfl = 0.4\nmax_dt = {MAX_FLUID_STEP:e}\nvertical_diffusion = \"implicit\"\n\n\
             {output}",
            plan[0],
            plan[1],
            cells[0],
            cells[1],
            m.fluid_density,
            m.viscosity,
            m.grain_density,
            insert[0],
            insert[1],
            m.restitution,
            m.restitution,
            m.friction,
            m.drag_factor(),
        )
    }

    fn forcing_and_output(&self, end: f64) -> (String, String) {
        let writers = "writers = [\"series\", \"profiles\", \"vtk\", \"plots\", \"checkpoint\"]";
        match self.drive {
            Drive::PressureGradient { acceleration } => (
                format!("[forcing]\nkind = \"constant\"\nacceleration = {acceleration}\n"),
                format!(
                    "[output]\nevery = {}\n{writers}\nvtk_every = {}\n",
                    end / 400.0,
                    end / 160.0
                ),
            ),
            Drive::Slope { slope } => (
                format!("[forcing]\nslope = {slope}\n"),
                format!(
                    "[output]\nevery = {}\n{writers}\nvtk_every = {}\n",
                    end / 400.0,
                    end / 160.0
                ),
            ),
            Drive::Oscillatory {
                u1,
                u2,
                period,
                current,
                ..
            } => {
                let phase = upcrossing_phase(u1, u2);
                let current = if current == 0.0 {
                    String::new()
                } else {
                    format!("current = {current}\n")
                };
                (
                    format!(
                        "[forcing]\nkind = \"stokes2\"\nu1 = {u1}\nu2 = {u2}\nperiod = {period}\nphase = {phase}\n{current}"
                    ),
                    format!(
                        "[output]\nevery = {}\n{writers}\nvtk_every = {}\nphase_bins = 12\nspin_up_periods = 1.0\n",
                        period / 72.0,
                        period / 12.0
                    ),
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matched_stokes_amplitudes_reproduce_the_measured_extremes() {
        // B8 of Ribberink & Al-Salem (1994): u_on = 1.27, u_off = -0.74 m/s. U2 > U1/4, so the
        // trough is split and the naive (u_on - u_off) / 2 would miss u_off.
        for (u_on, u_off) in [(1.27, -0.74), (1.23, -0.71), (1.0, -1.0), (1.4, -0.84)] {
            let (u1, u2) = stokes2_matched(u_on, u_off);
            let samples: Vec<f64> = (0..100_000)
                .map(|k| {
                    let p = std::f64::consts::TAU * k as f64 / 100_000.0;
                    u1 * p.cos() + u2 * (2.0 * p).cos()
                })
                .collect();
            let max = samples.iter().copied().fold(f64::MIN, f64::max);
            let min = samples.iter().copied().fold(f64::MAX, f64::min);
            assert!((max - u_on).abs() < 1e-9, "{u_on}: max {max}");
            assert!((min - u_off).abs() < 1e-6, "{u_off}: min {min}");
        }
        let (u1, u2) = stokes2_matched(1.0, -1.0);
        assert!((u1 - 1.0).abs() < 1e-9 && u2.abs() < 1e-9);
    }

    #[test]
    fn the_run_starts_where_the_free_stream_is_zero_and_rising() {
        let (u1, u2) = stokes2_matched(1.27, -0.74);
        let phase = upcrossing_phase(u1, u2).to_radians();
        let velocity = |p: f64| u1 * p.cos() + u2 * (2.0 * p).cos();
        assert!(velocity(phase).abs() < 1e-12);
        assert!(velocity(phase + 1e-3) > 0.0);
        assert!((upcrossing_phase(1.0, 0.0) + 90.0).abs() < 1e-12);
    }

    /// I2 (0.32 mm, 1.7 m/s sine plus 0.25 m/s, theta_w = 1.87): 5 u* is 0.49 m/s, half the
    /// 1.95 m/s peak free stream 0.975 m/s, which sets the stiffness; a steady column keeps
    /// 5 u*, or 0.3 m/s at a small u*.
    #[test]
    fn the_impact_speed_follows_the_faster_of_the_bed_and_the_free_stream() {
        let material = Material {
            diameter: 3.2e-4,
            grain_density: 2650.0,
            fluid_density: 1000.0,
            viscosity: 1e-3,
            restitution: 0.9,
            friction: 0.4,
            settling_velocity: None,
        };
        let wave = Column {
            material,
            drive: Drive::Oscillatory {
                u1: 1.7,
                u2: 0.0,
                period: 7.2,
                current: 0.25,
                matching_height: None,
            },
            shields: 1.87,
            water_depth: None,
            log_law_start: false,
            end: 0.0,
            quick: true,
            plan_grains: None,
            size_spread: None,
        };
        assert!((5.0 * wave.friction_velocity() - 0.4921).abs() < 1e-3);
        assert!((wave.impact_speed() - 0.975).abs() < 1e-12);
        let steady = Column {
            drive: Drive::PressureGradient { acceleration: 0.1 },
            ..wave
        };
        assert_eq!(steady.impact_speed(), 5.0 * steady.friction_velocity());
        let gentle = Column {
            shields: 0.1,
            ..steady
        };
        assert_eq!(gentle.impact_speed(), MIN_IMPACT_SPEED);
    }

    /// 0.21 mm quartz (2650 kg/m^3) in water (1000 kg/m^3): (s - 1) g = 1.65 x 9.81 =
    /// 16.1865 m/s^2, and sqrt((s - 1) g D^3) = 1.2243e-5 m^2/s.
    #[test]
    fn the_transport_scale_is_that_of_the_grain_in_its_fluid() {
        let material = Material {
            diameter: 2.1e-4,
            grain_density: 2650.0,
            fluid_density: 1000.0,
            ..crate::validation::quick_column("b8").material
        };
        assert!((material.reduced_gravity() - 1.65 * 9.81).abs() < 1e-12);
        let expected = (1.65 * 9.81 * 2.1e-4_f64.powi(3)).sqrt();
        assert!((material.transport_scale() / expected - 1.0).abs() < 1e-12);
        assert!((expected - 1.2243e-5).abs() < 1e-9);
    }

    #[test]
    fn the_recipe_scales_with_the_grain_and_the_shields_number() {
        // 0.21 mm at theta = 1.9: delta_s = 24.7 D (two-diameter cells), d_c = 8.55 D, bed
        // 3 d_c + 6 D = 31.65 D deep.
        let d = 2.1e-4;
        assert!((bed_depth(d, 1.9) / d - 31.65).abs() < 1e-9);
        assert!((vertical_cell(d, 1.9) / d - 2.0).abs() < 1e-12);
        // 3 mm at theta = 0.44: 3 x 1.98 D + 6 D = 11.94 D and one-diameter cells; at
        // theta = 0.2 the 10 D floor.
        assert!((bed_depth(3e-3, 0.44) / 3e-3 - 11.94).abs() < 1e-9);
        assert!((bed_depth(3e-3, 0.2) / 3e-3 - 10.0).abs() < 1e-12);
        assert!((vertical_cell(3e-3, 0.44) / 3e-3 - 1.0).abs() < 1e-12);
        // 0.6 of a 16 x 8 D plan, 10 D deep: 768 D^3 of solid, 1467 spheres.
        assert_eq!(grain_count(1e-3, 1e-2, 16e-3 * 8e-3), 1467);
    }

    /// The domain of a case text: size (m) and cells.
    fn domain_of(text: &str) -> ([f64; 3], [usize; 3], usize) {
        let table: toml::Table = toml::from_str(text).unwrap();
        let number = |value: &toml::Value| value.as_float().unwrap();
        let size = table["domain"]["size"].as_array().unwrap();
        let cells = table["domain"]["cells"].as_array().unwrap();
        (
            std::array::from_fn(|d| number(&size[d])),
            std::array::from_fn(|d| cells[d].as_integer().unwrap() as usize),
            table["particles"]["count"].as_integer().unwrap() as usize,
        )
    }

    #[test]
    fn a_plan_of_its_own_replaces_the_recipes() {
        let quick = crate::validation::quick_column("b8");
        let d = quick.material.diameter;
        let (size, cells, count) = domain_of(&quick.case_text("b8"));
        assert_eq!(quick.plan_in_grains(), QUICK_PLAN_GRAINS);
        assert!((size[0] / d - 8.0).abs() < 1e-9 && (size[1] / d - 4.0).abs() < 1e-9);
        assert_eq!([cells[0], cells[1]], [2, 1]);
        let wide = Column {
            plan_grains: Some([16.0, 4.0]),
            size_spread: None,
            ..quick
        };
        let (wide_size, wide_cells, wide_count) = domain_of(&wide.case_text("b8"));
        assert!((wide_size[0] / d - 16.0).abs() < 1e-9 && (wide_size[1] / d - 4.0).abs() < 1e-9);
        assert_eq!(wide_size[2], size[2]);
        assert_eq!(wide_cells, [4, 1, cells[2]]);
        // Twice the plan, twice the grains (to the rounding of the count).
        assert!((wide_count as f64 / count as f64 - 2.0).abs() < 2.0 / count as f64);
    }

    /// A spread's classes hold the log-normal's mass between their edges: at sigma_g = 1.3
    /// the middle class (D50) takes 0.251 of the mass of the central 79 %, the next 0.218 and
    /// the outer 0.156 each (the normal's 0.1974, 0.1747 and 0.1210 over 0.7887); by number the
    /// small grains dominate, and the mean grain holds the classes' mean volume.
    #[test]
    fn a_size_spread_holds_the_log_normals_mass_in_its_sieve_classes() {
        let spread = SizeSpread {
            d50: 2.1e-4,
            sigma_g: 1.3,
        };
        let by_mass = spread.mass_fractions();
        let expected = [0.1210, 0.1747, 0.1974, 0.1747, 0.1210].map(|p| p / 0.7887);
        for ([diameter, mass], expected) in by_mass.iter().zip(expected) {
            assert!(
                (mass - expected).abs() < 2e-4,
                "{diameter}: {mass} against {expected}"
            );
        }
        assert!((by_mass[2][0] - spread.d50).abs() < 1e-18);
        assert!((by_mass[4][0] / spread.d50 - 1.3).abs() < 1e-12);
        let classes = spread.classes();
        let total: f64 = classes.iter().map(|pair| pair[1]).sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert!(classes[0][1] > classes[2][1] && classes[2][1] > classes[4][1]);
        // The mass median is D50: below the middle class lie 0.373 of the mass.
        let below: f64 = by_mass[..2].iter().map(|pair| pair[1]).sum();
        assert!(below < 0.5 && below + by_mass[2][1] > 0.5, "{below}");
        let mean: f64 = classes
            .iter()
            .map(|[d, n]| n * (d / spread.d50).powi(3))
            .sum();
        assert!((spread.mean_volume_fraction() - mean).abs() < 1e-15);
        assert!(spread.mean_volume_fraction() > 0.8 && spread.mean_volume_fraction() < 0.9);
    }

    /// A column of a size spread keeps the recipe's bed: as many grains more as its mean grain
    /// is smaller, the kernel at 2 D50, the plan wide enough for its largest grains.
    #[test]
    fn a_size_spread_keeps_the_beds_depth_and_the_kernels_width() {
        let quick = crate::validation::quick_column("b8");
        let d = quick.material.diameter;
        let spread = Column {
            size_spread: Some(1.3),
            ..quick
        };
        let text = spread.case_text("b8");
        let table: toml::Table = toml::from_str(&text).unwrap();
        let particles = &table["particles"];
        assert!(particles.get("diameter").is_none());
        let listed = particles["size_distribution"]["list"].as_array().unwrap();
        assert_eq!(listed.len(), SPREAD_CLASSES);
        let largest = listed[SPREAD_CLASSES - 1].as_array().unwrap()[0]
            .as_float()
            .unwrap();
        assert!((largest / d - 1.3).abs() < 1e-12);
        let median = SizeSpread {
            d50: d,
            sigma_g: 1.3,
        }
        .number_median();
        let kernel = table["coupling"]["kernel_width"].as_float().unwrap();
        assert!((kernel * median / d - 2.0).abs() < 1e-12);
        // The quick plan widens to 8 x 5 D50 for the largest grains (1.3 D50).
        assert_eq!(spread.plan_in_grains(), [8.0, 5.0]);
        let same_plan = Column {
            plan_grains: Some([8.0, 5.0]),
            ..quick
        };
        let (_, _, equal) = domain_of(&same_plan.case_text("b8"));
        let (size, _, count) = domain_of(&text);
        assert!((size[1] / d - 5.0).abs() < 1e-9);
        let fraction = SizeSpread {
            d50: d,
            sigma_g: 1.3,
        }
        .mean_volume_fraction();
        assert!((count as f64 * fraction / equal as f64 - 1.0).abs() < 2e-3);
        let parsed = sheetflow::case::parse(&text, &[], "b8 with a size spread").unwrap();
        let resolved = sheetflow::case::resolve(parsed, std::path::Path::new("."));
        assert!(resolved.is_ok(), "{:?}", resolved.err());
    }
}
