//! The run summary, written as `summary.md` and `summary.json` at the end of every run: for a
//! sheet-flow run the regime, its measured transport beside the transport formulae for the same
//! conditions, the sheet-layer levels, and its cost ([`Summary`]); for a run without grains the
//! flow regime and the cost ([`FlowSummary`]).

use crate::formulae::oscillatory::{self, WaveCycle};
use crate::formulae::{Sediment, steady, threshold};
use serde::{Deserialize, Serialize};

use super::phase::PeriodSummary;

/// One output time's sediment diagnostics (the sediment columns of series.csv).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct SedimentSample {
    pub time: f64,
    pub transport: f64,
    pub shields: f64,
    pub thickness: f64,
    pub erosion: f64,
}

/// The free stream of a periodic run, for the wave formulae: U0 + U1 cos + U2 cos 2.
#[derive(Clone, Copy, Debug)]
pub struct FreeStream {
    pub mean: f64,
    pub u1: f64,
    pub u2: f64,
    pub period: f64,
}

/// Everything the summary reports.
#[derive(Clone, Debug)]
pub struct Summary {
    pub sediment: Sediment,
    pub dimensionless_diameter: f64,
    pub critical_shields: f64,
    pub settling_velocity: f64,
    /// Mean Shields number over the averaging window (steady) or its largest |theta| (waves).
    pub shields: f64,
    /// How `shields` was obtained, in words.
    pub shields_source: &'static str,
    /// Settling velocity over the friction velocity sqrt(tau/rho).
    pub settling_over_friction: f64,
    /// Measured net transport rate (m^2/s) and Einstein number.
    pub transport: f64,
    pub einstein: f64,
    /// Formula name and its Einstein number for the same conditions.
    pub formulae: Vec<(&'static str, f64)>,
    pub mean_thickness: f64,
    pub max_erosion: f64,
    /// What the averages cover, in words.
    pub window: String,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    /// Wall time of the run by phase (s), by name (empty when not measured).
    pub phase_seconds: Vec<(&'static str, f64)>,
    /// Fluid steps by the bound that set their length, by name (empty when not counted;
    /// `simulation::StepBound`).
    pub step_bounds: Vec<(&'static str, u64)>,
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, count) = values
        .filter(|v| v.is_finite())
        .fold((0.0, 0usize), |(s, c), v| (s + v, c + 1));
    if count == 0 {
        f64::NAN
    } else {
        sum / count as f64
    }
}

/// What the summary compares: the averaging window, the measured transport (m^2/s) and
/// Shields number with where it comes from, and the formulae's Einstein numbers at it.
struct Regime {
    window: String,
    transport: f64,
    shields: f64,
    shields_source: &'static str,
    formulae: Vec<(&'static str, f64)>,
}

/// The regime of a run under a periodic free stream: the mean net transport of the periods
/// after the spin-up, the peak skin-friction Shields number of the free stream, and the wave
/// formulae.
fn oscillatory_regime(
    sediment: &Sediment,
    periods: &[PeriodSummary],
    spin_up: f64,
    stream: &FreeStream,
) -> Regime {
    let critical = threshold::critical_shields(sediment);
    let settling = threshold::settling_velocity_soulsby(sediment);
    let scale = sediment.transport_scale();
    let counted: Vec<&PeriodSummary> = periods
        .iter()
        .filter(|p| p.index as f64 >= spin_up.floor())
        .collect();
    let cycle = WaveCycle::stokes2(stream.mean, stream.u1, stream.u2, stream.period, 2000);
    let (friction_factor, _) = oscillatory::friction(sediment, &cycle);
    let ribberink = oscillatory::ribberink_wave(sediment, &cycle, critical);
    let lag = oscillatory::phase_lag_factor(
        stream.mean,
        cycle.amplitude(),
        oscillatory::phase_lag_parameter(
            sediment,
            friction_factor,
            cycle.amplitude(),
            stream.period,
            settling,
        ),
    );
    let peak = cycle
        .velocity
        .iter()
        .map(|u| oscillatory::wave_shields(sediment, friction_factor, *u).abs())
        .fold(0.0, f64::max);
    Regime {
        window: format!("{} periods after {spin_up} of spin-up", counted.len()),
        transport: mean(counted.iter().map(|p| p.net_transport)),
        shields: peak,
        shields_source: "peak skin-friction theta' of the free stream (Swart f_w)",
        formulae: vec![
            ("Ribberink (1998) quasi-steady", ribberink),
            ("Ribberink with Dohmen-Janssen phase lag", ribberink * lag),
            (
                "Madsen & Grant (1976)",
                oscillatory::madsen_grant(sediment, &cycle, friction_factor, settling) / scale,
            ),
            (
                "Bailard (1981)",
                oscillatory::bailard(sediment, &cycle, friction_factor, settling) / scale,
            ),
            (
                "Dibajnia & Watanabe (1992)",
                oscillatory::dibajnia_watanabe(sediment, &cycle, settling) / scale,
            ),
        ],
    }
}

/// The regime of a steady run: means over the second half of the run (to `end`, s) of the
/// transport and the column-balance Shields number, and the steady formulae.
fn steady_regime(samples: &[SedimentSample], end: f64, critical: f64) -> Regime {
    let window: Vec<&SedimentSample> = samples.iter().filter(|s| s.time >= 0.5 * end).collect();
    let shields = mean(window.iter().map(|s| s.shields));
    Regime {
        window: format!("the second half of the run ({} outputs)", window.len()),
        transport: mean(window.iter().map(|s| s.transport)),
        shields,
        shields_source: "mean theta from the column momentum balance",
        formulae: vec![
            (
                "Meyer-Peter & Mueller (1948)",
                steady::meyer_peter_muller(shields),
            ),
            ("Wong & Parker (2006)", steady::wong_parker(shields)),
            ("Wilson (1987)", steady::wilson(shields)),
            (
                "Ribberink (1998) steady",
                steady::ribberink_steady(shields, critical),
            ),
        ],
    }
}

impl Summary {
    /// The summary of a run: `samples` at the output times, completed `periods` (periodic
    /// forcing, after `spin_up` periods), the free stream of a wave run, and the cost.
    pub fn new(
        sediment: Sediment,
        samples: &[SedimentSample],
        periods: &[PeriodSummary],
        spin_up: f64,
        free_stream: Option<FreeStream>,
        wall_seconds: f64,
        particle_steps_per_second: f64,
    ) -> Summary {
        let critical = threshold::critical_shields(&sediment);
        let settling = threshold::settling_velocity_soulsby(&sediment);
        let scale = sediment.transport_scale();
        let end = samples.last().map_or(0.0, |s| s.time);
        let Regime {
            window,
            transport,
            shields,
            shields_source,
            formulae,
        } = match free_stream {
            Some(stream) => oscillatory_regime(&sediment, periods, spin_up, &stream),
            None => steady_regime(samples, end, critical),
        };
        let friction_velocity = (shields.abs() * sediment.reduced_gravity() * sediment.d50).sqrt();
        Summary {
            dimensionless_diameter: sediment.dimensionless_diameter(),
            critical_shields: critical,
            settling_velocity: settling,
            shields,
            shields_source,
            settling_over_friction: settling / friction_velocity,
            transport,
            einstein: transport / scale,
            formulae,
            mean_thickness: mean(
                samples
                    .iter()
                    .filter(|s| s.time >= 0.5 * end)
                    .map(|s| s.thickness),
            ),
            max_erosion: samples
                .iter()
                .map(|s| s.erosion)
                .filter(|e| e.is_finite())
                .fold(f64::NAN, f64::max),
            window,
            wall_seconds,
            particle_steps_per_second,
            phase_seconds: Vec::new(),
            step_bounds: Vec::new(),
            sediment,
        }
    }

    /// `summary.md`.
    pub fn markdown(&self) -> String {
        let mut text = String::from(
            "# sheetflow run summary\n\n## Regime\n\n| quantity | value |\n|---|---|\n",
        );
        let shields = format!("Shields number: {}", self.shields_source);
        let rows = [
            ("D50 (m)", self.sediment.d50),
            ("grain density (kg/m^3)", self.sediment.grain_density),
            ("D* (-)", self.dimensionless_diameter),
            (
                "critical Shields number (Soulsby & Whitehouse)",
                self.critical_shields,
            ),
            (shields.as_str(), self.shields),
            (
                "settling velocity w_s (m/s, Soulsby)",
                self.settling_velocity,
            ),
            ("w_s / u*", self.settling_over_friction),
        ];
        for (name, value) in rows {
            text.push_str(&format!("| {name} | {value:.4e} |\n"));
        }
        text.push_str(&format!(
            "\n## Transport ({})\n\n| | Phi | q_s (m^2/s) |\n|---|---|---|\n| **measured** | {:.4} | {:.4e} |\n",
            self.window, self.einstein, self.transport
        ));
        let scale = self.sediment.transport_scale();
        for (name, phi) in &self.formulae {
            text.push_str(&format!("| {name} | {phi:.4} | {:.4e} |\n", phi * scale));
        }
        text.push_str(&format!(
            "\n## Sheet layer\n\n- mean sheet-layer thickness delta_s: {:.4e} m\n- largest erosion depth d_c: {:.4e} m\n\n## Cost\n\n- wall time: {:.1} s\n- DEM particle-steps per second: {:.3e}\n",
            self.mean_thickness, self.max_erosion, self.wall_seconds, self.particle_steps_per_second
        ));
        text.push_str(&phase_line(&self.phase_seconds, self.wall_seconds));
        text.push_str(&step_bound_line(&self.step_bounds));
        text
    }

    /// `summary.json` (numbers that are not finite are written as null).
    pub fn json(&self) -> String {
        let number = json_number;
        let formulae: Vec<String> = self
            .formulae
            .iter()
            .map(|(name, phi)| format!("    {{\"name\": \"{name}\", \"phi\": {}}}", number(*phi)))
            .collect();
        format!(
            "{{\n  \"d50\": {},\n  \"grain_density\": {},\n  \"d_star\": {},\n  \"critical_shields\": {},\n  \"shields\": {},\n  \"settling_velocity\": {},\n  \"settling_over_friction_velocity\": {},\n  \"window\": \"{}\",\n  \"q_s\": {},\n  \"phi\": {},\n  \"formulae\": [\n{}\n  ],\n  \"mean_delta_s\": {},\n  \"max_erosion_depth\": {},\n  \"wall_seconds\": {},\n  \"particle_steps_per_second\": {},\n  \"phase_seconds\": {{{}}},\n  \"fluid_steps_by_bound\": {{{}}}\n}}\n",
            number(self.sediment.d50),
            number(self.sediment.grain_density),
            number(self.dimensionless_diameter),
            number(self.critical_shields),
            number(self.shields),
            number(self.settling_velocity),
            number(self.settling_over_friction),
            self.window,
            number(self.transport),
            number(self.einstein),
            formulae.join(",\n"),
            number(self.mean_thickness),
            number(self.max_erosion),
            number(self.wall_seconds),
            number(self.particle_steps_per_second),
            phase_fields(&self.phase_seconds),
            step_bound_fields(&self.step_bounds),
        )
    }
}

/// The summary of a run without grains: the flow at its end and the cost of the run.
#[derive(Clone, Debug)]
pub struct FlowSummary {
    /// Simulated time at the end (s).
    pub time: f64,
    /// Volume-mean velocity along x (m/s).
    pub bulk_velocity: f64,
    /// Shear stress on the bottom wall (Pa).
    pub wall_stress: f64,
    /// Fluid density (kg/m^3).
    pub density: f64,
    /// Kinematic viscosity (m^2/s).
    pub kinematic_viscosity: f64,
    /// Height of the domain (m).
    pub depth: f64,
    /// Largest |div(eps u) + d(eps)/dt| (1/s): the projection's residual.
    pub max_divergence: f64,
    /// Wall time of the run (s).
    pub wall_seconds: f64,
    /// Fluid cell-steps per second of wall time.
    pub cell_steps_per_second: f64,
    /// Wall time by phase (s), named as in [`Summary::phase_seconds`].
    pub phase_seconds: Vec<(&'static str, f64)>,
    /// Fluid steps by the bound that set their length, as in [`Summary::step_bounds`].
    pub step_bounds: Vec<(&'static str, u64)>,
}

impl FlowSummary {
    /// u* = sqrt(|tau_w| / rho) (m/s).
    pub fn friction_velocity(&self) -> f64 {
        (self.wall_stress.abs() / self.density).sqrt()
    }

    /// The (name, value) rows of the regime: bulk and friction Reynolds numbers over the depth.
    fn regime(&self) -> [(&'static str, &'static str, f64); 7] {
        let reynolds = |velocity: f64| velocity.abs() * self.depth / self.kinematic_viscosity;
        [
            ("time", "time (s)", self.time),
            ("bulk_velocity", "bulk velocity U (m/s)", self.bulk_velocity),
            (
                "wall_stress",
                "bottom wall stress tau_w (Pa)",
                self.wall_stress,
            ),
            (
                "friction_velocity",
                "friction velocity u* (m/s)",
                self.friction_velocity(),
            ),
            (
                "bulk_reynolds",
                "bulk Reynolds number U H / nu",
                reynolds(self.bulk_velocity),
            ),
            (
                "friction_reynolds",
                "friction Reynolds number u* H / nu",
                reynolds(self.friction_velocity()),
            ),
            (
                "max_divergence",
                "largest divergence (1/s)",
                self.max_divergence,
            ),
        ]
    }

    /// `summary.md`.
    pub fn markdown(&self) -> String {
        let mut text = String::from(
            "# sheetflow run summary\n\n## Flow at the end\n\n| quantity | value |\n|---|---|\n",
        );
        for (_, name, value) in self.regime() {
            text.push_str(&format!("| {name} | {value:.4e} |\n"));
        }
        text.push_str(&format!(
            "\n## Cost\n\n- wall time: {:.1} s\n- fluid cell-steps per second: {:.3e}\n",
            self.wall_seconds, self.cell_steps_per_second
        ));
        text.push_str(&phase_line(&self.phase_seconds, self.wall_seconds));
        text.push_str(&step_bound_line(&self.step_bounds));
        text
    }

    /// `summary.json` (numbers that are not finite are written as null).
    pub fn json(&self) -> String {
        let mut fields: Vec<String> = self
            .regime()
            .iter()
            .map(|(key, _, value)| format!("  \"{key}\": {}", json_number(*value)))
            .collect();
        fields.push(format!(
            "  \"wall_seconds\": {}",
            json_number(self.wall_seconds)
        ));
        fields.push(format!(
            "  \"cell_steps_per_second\": {}",
            json_number(self.cell_steps_per_second)
        ));
        fields.push(format!(
            "  \"phase_seconds\": {{{}}}",
            phase_fields(&self.phase_seconds)
        ));
        fields.push(format!(
            "  \"fluid_steps_by_bound\": {{{}}}",
            step_bound_fields(&self.step_bounds)
        ));
        format!("{{\n{}\n}}\n", fields.join(",\n"))
    }
}

/// A JSON number, or null where it is not finite.
fn json_number(value: f64) -> String {
    if value.is_finite() {
        format!("{value:e}")
    } else {
        "null".into()
    }
}

/// `"name": seconds` pairs of the wall time by phase.
fn phase_fields(phases: &[(&'static str, f64)]) -> String {
    phases
        .iter()
        .map(|(name, seconds)| format!("\"{name}\": {}", json_number(*seconds)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The markdown line of the wall time by phase, with each phase's share; empty without phases.
fn phase_line(phases: &[(&'static str, f64)], wall_seconds: f64) -> String {
    if phases.is_empty() {
        return String::new();
    }
    let phases: Vec<String> = phases
        .iter()
        .map(|(name, seconds)| {
            let share = 100.0 * seconds / wall_seconds.max(1e-9);
            format!("{name} {seconds:.1} s ({share:.0} %)")
        })
        .collect();
    format!("- wall time by phase: {}\n", phases.join(", "))
}

/// `"name": steps` pairs of the fluid steps by the bound that set them.
fn step_bound_fields(bounds: &[(&'static str, u64)]) -> String {
    bounds
        .iter()
        .map(|(name, steps)| format!("\"{name}\": {steps}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The markdown line of the fluid steps by the bound that set their length, with each bound's
/// share; empty without counts.
fn step_bound_line(bounds: &[(&'static str, u64)]) -> String {
    let total: u64 = bounds.iter().map(|(_, steps)| steps).sum();
    if total == 0 {
        return String::new();
    }
    let bounds: Vec<String> = bounds
        .iter()
        .map(|(name, steps)| {
            let share = 100.0 * *steps as f64 / total as f64;
            format!("{name} {steps} ({share:.0} %)")
        })
        .collect();
    format!(
        "- fluid steps: {total}, their length set by: {}\n",
        bounds.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flow_summary_gives_the_reynolds_numbers_of_its_flow() {
        let summary = FlowSummary {
            time: 10.0,
            bulk_velocity: 0.2,
            wall_stress: 0.4,
            density: 1000.0,
            kinematic_viscosity: 1e-6,
            depth: 0.05,
            max_divergence: 1e-12,
            wall_seconds: 3.0,
            cell_steps_per_second: 1e7,
            phase_seconds: vec![("fluid", 2.5), ("outputs_and_rest", 0.5)],
            step_bounds: vec![("advective", 30), ("landing", 10)],
        };
        // u* = sqrt(0.4 / 1000) = 0.02 m/s; Re = 0.2 * 0.05 / 1e-6 = 1e4; Re_tau = 1000.
        assert!((summary.friction_velocity() - 0.02).abs() < 1e-15);
        let value = |key: &str| {
            summary
                .regime()
                .iter()
                .find(|(k, _, _)| *k == key)
                .map(|(_, _, v)| *v)
                .unwrap()
        };
        assert!((value("bulk_reynolds") / 1e4 - 1.0).abs() < 1e-12);
        assert!((value("friction_reynolds") / 1e3 - 1.0).abs() < 1e-12);
        let json = summary.json();
        assert!(json.contains("\"bulk_reynolds\": 1.0"), "{json}");
        assert_eq!(json.matches('{').count(), json.matches('}').count());
        let markdown = summary.markdown();
        assert!(
            markdown.contains("friction Reynolds number")
                && markdown.contains("fluid 2.5 s (83 %)")
                && markdown.contains(
                    "fluid steps: 40, their length set by: advective 30 (75 %), landing 10 (25 %)"
                )
        );
        assert!(
            json.contains("\"fluid_steps_by_bound\": {\"advective\": 30, \"landing\": 10}"),
            "{json}"
        );
    }

    #[test]
    fn steady_summary_sets_the_measured_transport_beside_the_formulae() {
        let sediment = Sediment::quartz_in_water(2.5e-4);
        let samples: Vec<SedimentSample> = (0..10)
            .map(|i| SedimentSample {
                time: i as f64 * 0.1,
                transport: if i < 5 { 0.0 } else { 2e-5 },
                shields: if i < 5 { f64::NAN } else { 1.0 },
                thickness: 1e-3,
                erosion: 1e-4 * i as f64,
            })
            .collect();
        let summary = Summary::new(sediment, &samples, &[], 0.0, None, 12.0, 5e6);
        assert!((summary.transport - 2e-5).abs() < 1e-18);
        assert!((summary.shields - 1.0).abs() < 1e-15);
        assert_eq!(summary.formulae[0].1, steady::meyer_peter_muller(1.0));
        assert!((summary.max_erosion - 9e-4).abs() < 1e-18);
        let markdown = summary.markdown();
        assert!(markdown.contains("Meyer-Peter") && markdown.contains("**measured**"));
        let json = summary.json();
        assert!(json.contains("\"phi\": ") && json.contains("\"formulae\": ["));
        assert_eq!(json.matches('{').count(), json.matches('}').count());
    }
}
