//! Assembly of a simulation from a case: the model with its fluid, grains, coupling and
//! forcing, the step policy, and the output plan; and a run prepared in its output directory
//! ([`Simulation::prepare`]), for any program that drives one (the command line, a script).

use std::path::Path;

use crate::case;
use crate::case::schema::TimeStep;
use crate::case::{CaseError, LoadedCase};
use crate::coupling::Coupling;
use crate::diagnostics::phase::PeriodIntegrals;
use crate::fluid::FluidModel;
use crate::output::run_directory::{self, RunLock};

use super::{OutputPlan, Simulation, StepPolicy, Writers};

/// A simulation ready to start in its output directory.
pub struct PreparedRun {
    pub simulation: Simulation,
    /// Keeps a second run out of the directory while it lives.
    pub lock: RunLock,
    /// What was found on the way, for the caller to show: the case's warnings, a lock taken
    /// over, temporary files of an interrupted write removed.
    pub notes: Vec<String>,
}

impl Simulation {
    /// Everything a run does before its time loop, in `directory`: claim the directory (lock
    /// it; a fresh run, `restart` None, refuses an earlier run there unless `overwrite`, which
    /// clears it), check that the case fits the memory and the disk, build the simulation with
    /// its writers, and record the provenance (`command`, the thread count, and the run
    /// directory and time a restart continues from). Then [`Simulation::start`] (the settling
    /// stage, or the checkpointed state) and [`Simulation::run`]:
    ///
    /// ```no_run
    /// # fn main() -> Result<(), String> {
    /// use sheetflow::simulation::Simulation;
    /// let loaded = sheetflow::case::load(std::path::Path::new("cases/channel.toml"), &[])
    ///     .map_err(|error| error.to_string())?;
    /// let directory = std::path::Path::new("runs/channel");
    /// let mut prepared = Simulation::prepare(&loaded, directory, None, false, &[])?;
    /// prepared.simulation.start(None)?;
    /// prepared.simulation.run(&mut |_| {}).map_err(|error| error.to_string())?;
    /// # Ok(())
    /// # }
    /// ```
    pub fn prepare(
        loaded: &LoadedCase,
        directory: &Path,
        restart: Option<(&Path, f64)>,
        overwrite: bool,
        command: &[String],
    ) -> Result<PreparedRun, String> {
        let (lock, mut notes) = run_directory::claim(directory, restart.is_none(), overwrite)?;
        notes.extend(
            case::warnings(&loaded.case)
                .into_iter()
                .map(|warning| format!("warning: {warning}")),
        );
        case::memory::check_case_fits(&loaded.case, &loaded.directory)?;
        let simulation =
            Simulation::from_case(loaded, Some(directory)).map_err(|error| error.to_string())?;
        crate::output::preflight(directory, simulation.output_estimate())?;
        crate::output::record_provenance(directory, command, rayon::current_num_threads(), restart)
            .map_err(|error| {
                format!(
                    "cannot write {}/provenance.toml: {error}",
                    directory.display()
                )
            })?;
        Ok(PreparedRun {
            simulation,
            lock,
            notes,
        })
    }

    /// Build the simulation of a loaded case, writing into `directory` (None: no output).
    pub fn from_case(
        loaded: &LoadedCase,
        directory: Option<&Path>,
    ) -> Result<Simulation, CaseError> {
        let spec = &loaded.case;
        let grid = case::grid(spec);
        let body_force = case::body_force(spec, &loaded.directory)?;
        let mut model = FluidModel::new(grid, case::fluid_parameters(spec));
        let porosity = spec.fluid.porosity.clone();
        model.set_porosity(|_, _, z| case::porosity_at(&porosity, z));
        let free_stream = body_force.free_stream(0.0).unwrap_or(0.0);
        model
            .set_velocity(case::initial_velocity(spec, free_stream))
            .map_err(|failure| CaseError {
                messages: vec![format!("initial velocity: {failure}")],
            })?;
        let policy = match spec.time.dt {
            TimeStep::Fixed(dt) => StepPolicy::Fixed(dt),
            TimeStep::Auto(_) => StepPolicy::Auto {
                cfl: spec.time.cfl,
                max_dt: spec
                    .time
                    .max_dt
                    .unwrap_or_else(|| case::keys::default_for_end("time.max_dt", spec.time.end)),
            },
        };
        let mut simulation = Simulation::new(model, body_force, spec.time.end, policy);
        simulation.model.current = case::current_control(spec);
        simulation.model.dem = case::dem::dem_model(spec, &loaded.directory)?;
        if simulation.model.dem.is_some() {
            simulation.model.dem_dt = case::dem::dem_dt(spec);
            simulation.contact_time = case::dem::contact_time(spec);
            simulation.overlap_limit = case::dem::overlap_limit(spec);
            simulation.settle_spec = spec.settle.clone();
            simulation.model.coupling = case::coupling::coupling_parameters(spec)
                .map(|parameters| Coupling::new(&simulation.model.fluid.grid, parameters));
            if let Some(dem) = &mut simulation.model.dem {
                dem.lubrication = case::coupling::lubrication(spec);
            }
            simulation.period_integrals = simulation
                .model
                .body_force
                .period()
                .map(PeriodIntegrals::new);
        }
        if let Some(directory) = directory {
            simulation.set_output(output_plan(spec, directory));
        }
        Ok(simulation)
    }

    /// Attach output writers.
    pub fn set_output(&mut self, plan: OutputPlan) {
        let has_free_stream = self.model.body_force.free_stream(0.0).is_some();
        let period = self
            .model
            .body_force
            .period()
            .filter(|_| self.model.dem.is_some());
        self.writers = Some(Writers::new(plan, has_free_stream, period));
    }
}

/// The output plan of a case writing into `directory`.
fn output_plan(spec: &case::Case, directory: &Path) -> OutputPlan {
    let every = spec
        .output
        .every
        .unwrap_or_else(|| case::keys::default_for_end("output.every", spec.time.end));
    OutputPlan {
        directory: directory.to_path_buf(),
        every,
        every_steps: spec.output.every_steps,
        writers: spec.output.writers.clone(),
        vtk_every: spec.output.vtk_every.unwrap_or(every),
        phase_bins: spec.output.phase_bins,
        spin_up_periods: spec.output.spin_up_periods,
        resolved_case: case::to_toml(spec),
        checkpoint_every: spec.output.checkpoint_every,
        checkpoint_wall_seconds: 60.0 * spec.output.checkpoint_wall_minutes,
    }
}
