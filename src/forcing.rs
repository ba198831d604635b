//! Forcing: the horizontal body force per unit mass `a(t)` (m/s^2) that stands for the
//! wave/current pressure gradient, `a = -(1/rho) dp_driving/dx` (docs/theory.md §1, thesis 4.4).
//!
//! For a free stream `U0(t)` outside the boundary layer (an oscillatory flow tunnel),
//! `a(t) = dU0/dt`; a constant `mean_acceleration` adds a current. Kinds:
//! - constant: `a = a0`;
//! - sinusoidal: `U0 = U1 cos(w t + phase)`, `a = -U1 w sin(w t + phase)`, `w = 2 pi / T`;
//! - second-order Stokes: `U0 = U1 cos(w t + phase) + U2 cos(2 (w t + phase))` (skewed waves,
//!   net onshore transport when U2 > 0);
//! - table: piecewise-linear `a(t)`, or `U0(t)` whose slope is `a`, optionally repeated.
//!
//! A bed slope S = sin(alpha) tilts gravity to `g (S, 0, -sqrt(1 - S^2))`. Its along-slope part
//! is not a pressure gradient: it pulls the fluid with `g S` per unit mass and each grain with
//! its own weight `m g S`, so [`BodyForce::fluid_acceleration`] adds it for the fluid while the
//! grains' pressure-gradient force sees only `a(t)` (an open channel on an incline, Maurin et
//! al. 2015; SedFoam's `tilt`).
//!
//! A held mean current: [`CurrentControl`] adds to a(t) the mean pressure gradient that keeps
//! the current in the column, `u_lid(t) - U0(t)` (the plane-averaged velocity of the top fluid
//! layer less the oscillatory free stream), at a target `U_c`, as the recirculation of a
//! tunnel does: a proportional-integral law with time scale `tau`,
//! `a_c = 2 e / tau + (1 / tau^2) int e dt`, `e = U_c - (u_lid - U0)`, critically damped for a
//! current that responds to its forcing like `du/dt = a_c`.

use serde::{Deserialize, Serialize};

/// Magnitude of gravity (m/s^2).
pub const GRAVITY: f64 = 9.81;

/// What a forcing table's second column holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableColumn {
    /// a(t) in m/s^2.
    Acceleration,
    /// U0(t) in m/s.
    Velocity,
}

/// A time series read from a file: strictly increasing `times` (s) and `values`.
#[derive(Clone, Debug, PartialEq)]
pub struct ForcingTable {
    pub times: Vec<f64>,
    pub values: Vec<f64>,
    pub column: TableColumn,
    /// Repeat the table with period `last time - first time`.
    pub repeat: bool,
}

/// The body-force law a(t).
#[derive(Clone, Debug, PartialEq)]
pub enum Forcing {
    None,
    Constant {
        acceleration: f64,
    },
    Sinusoidal {
        amplitude: f64,
        period: f64,
        phase: f64,
    },
    Stokes2 {
        u1: f64,
        u2: f64,
        period: f64,
        phase: f64,
    },
    Table(ForcingTable),
}

/// The gravity vector (m/s^2) over a bed of slope S = sin(alpha): `g (S, 0, -sqrt(1 - S^2))`.
pub fn tilted_gravity(slope: f64) -> [f64; 3] {
    [
        GRAVITY * slope,
        0.0,
        -GRAVITY * (1.0 - slope * slope).sqrt(),
    ]
}

/// The controller of a held mean current (its state is part of a checkpoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurrentControl {
    /// Target current U_c (m/s).
    pub target: f64,
    /// Response time tau (s).
    pub time_scale: f64,
    /// Integral of the error, int e dt (m).
    integral: f64,
    /// Integral of the applied acceleration, int a_c dt (m/s).
    impulse: f64,
}

impl CurrentControl {
    pub fn new(target: f64, time_scale: f64) -> CurrentControl {
        CurrentControl {
            target,
            time_scale,
            integral: 0.0,
            impulse: 0.0,
        }
    }

    /// The acceleration (m/s^2) to apply over the next step of `dt` (s) when the current is
    /// `current` (m/s) at its start; books the step.
    pub fn advance(&mut self, current: f64, dt: f64) -> f64 {
        let error = self.target - current;
        let tau = self.time_scale;
        let acceleration = 2.0 * error / tau + self.integral / (tau * tau);
        self.integral += error * dt;
        self.impulse += acceleration * dt;
        acceleration
    }

    /// The applied acceleration integrated over the run so far (m/s).
    pub fn impulse(&self) -> f64 {
        self.impulse
    }
}

/// A forcing law plus a constant current term.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyForce {
    pub forcing: Forcing,
    /// Added to a(t) (m/s^2).
    pub mean_acceleration: f64,
    /// Bed slope S = sin(alpha) (-); 0 on a level bed.
    pub slope: f64,
}

impl BodyForce {
    /// a(t) (m/s^2).
    pub fn acceleration(&self, t: f64) -> f64 {
        let base = match &self.forcing {
            Forcing::None => 0.0,
            Forcing::Constant { acceleration } => *acceleration,
            Forcing::Sinusoidal {
                amplitude,
                period,
                phase,
            } => {
                let omega = std::f64::consts::TAU / period;
                -amplitude * omega * (omega * t + phase).sin()
            }
            Forcing::Stokes2 {
                u1,
                u2,
                period,
                phase,
            } => {
                let omega = std::f64::consts::TAU / period;
                let angle = omega * t + phase;
                -u1 * omega * angle.sin() - 2.0 * u2 * omega * (2.0 * angle).sin()
            }
            Forcing::Table(table) => table.acceleration(t),
        };
        base + self.mean_acceleration
    }

    /// Body force per unit mass on the fluid along x (m/s^2): the driving pressure gradient
    /// a(t) plus the along-slope gravity.
    pub fn fluid_acceleration(&self, t: f64) -> f64 {
        self.acceleration(t) + tilted_gravity(self.slope)[0]
    }

    /// The free-stream velocity U0(t) (m/s) of the oscillatory part, where the kind defines one.
    pub fn free_stream(&self, t: f64) -> Option<f64> {
        match &self.forcing {
            Forcing::Sinusoidal {
                amplitude,
                period,
                phase,
            } => Some(amplitude * (std::f64::consts::TAU / period * t + phase).cos()),
            Forcing::Stokes2 {
                u1,
                u2,
                period,
                phase,
            } => {
                let angle = std::f64::consts::TAU / period * t + phase;
                Some(u1 * angle.cos() + u2 * (2.0 * angle).cos())
            }
            Forcing::Table(table) if table.column == TableColumn::Velocity => {
                Some(table.interpolate(t))
            }
            _ => None,
        }
    }

    /// Period of a periodic forcing (s).
    pub fn period(&self) -> Option<f64> {
        match &self.forcing {
            Forcing::Sinusoidal { period, .. } | Forcing::Stokes2 { period, .. } => Some(*period),
            Forcing::Table(table) if table.repeat => Some(table.span()),
            _ => None,
        }
    }

    /// Largest |U0| over one period or the table (m/s), for time-step estimates.
    pub fn free_stream_amplitude(&self) -> Option<f64> {
        match &self.forcing {
            Forcing::Sinusoidal { amplitude, .. } => Some(amplitude.abs()),
            Forcing::Stokes2 { u1, u2, .. } => Some(u1.abs() + u2.abs()),
            Forcing::Table(table) if table.column == TableColumn::Velocity => {
                Some(table.values.iter().fold(0.0_f64, |m, v| m.max(v.abs())))
            }
            _ => None,
        }
    }
}

impl ForcingTable {
    fn span(&self) -> f64 {
        self.times[self.times.len() - 1] - self.times[0]
    }

    /// Map t into the table's range (wrapping when repeated, clamping otherwise).
    fn local_time(&self, t: f64) -> f64 {
        let first = self.times[0];
        if self.repeat {
            first + (t - first).rem_euclid(self.span())
        } else {
            t.clamp(first, self.times[self.times.len() - 1])
        }
    }

    /// Index of the segment `[times[i], times[i+1]]` holding t.
    fn segment(&self, t: f64) -> usize {
        let upper = self.times.partition_point(|&time| time <= t);
        upper.clamp(1, self.times.len() - 1) - 1
    }

    /// Linear interpolation of the values at t.
    pub fn interpolate(&self, t: f64) -> f64 {
        let t = self.local_time(t);
        let i = self.segment(t);
        let fraction = (t - self.times[i]) / (self.times[i + 1] - self.times[i]);
        self.values[i] + fraction * (self.values[i + 1] - self.values[i])
    }

    /// a(t): the interpolated value, or the slope of the velocity table.
    pub fn acceleration(&self, t: f64) -> f64 {
        match self.column {
            TableColumn::Acceleration => self.interpolate(t),
            TableColumn::Velocity => {
                let local = self.local_time(t);
                if !self.repeat && (t < self.times[0] || t > self.times[self.times.len() - 1]) {
                    return 0.0;
                }
                let i = self.segment(local);
                (self.values[i + 1] - self.values[i]) / (self.times[i + 1] - self.times[i])
            }
        }
    }

    /// Parse a two-column text table (`time value` per line, separated by commas or spaces;
    /// `#` starts a comment). Errors name the line.
    pub fn parse(text: &str, column: TableColumn, repeat: bool) -> Result<ForcingTable, String> {
        let mut times = Vec::new();
        let mut values = Vec::new();
        for (number, line) in text.lines().enumerate() {
            let content = line.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let fields: Vec<&str> = content
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|field| !field.is_empty())
                .collect();
            let parsed: Vec<f64> = fields.iter().filter_map(|f| f.parse().ok()).collect();
            if fields.len() != 2 || parsed.len() != 2 || parsed.iter().any(|v| !v.is_finite()) {
                if times.is_empty() && parsed.is_empty() {
                    continue; // a header line
                }
                return Err(format!(
                    "line {}: expected two finite numbers `time value`, found `{content}`",
                    number + 1
                ));
            }
            if let Some(&last) = times.last()
                && parsed[0] <= last
            {
                return Err(format!(
                    "line {}: time {} does not increase (previous {last})",
                    number + 1,
                    parsed[0]
                ));
            }
            times.push(parsed[0]);
            values.push(parsed[1]);
        }
        if times.len() < 2 {
            return Err(format!(
                "a forcing table needs at least two rows, found {}",
                times.len()
            ));
        }
        Ok(ForcingTable {
            times,
            values,
            column,
            repeat,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoidal_acceleration_is_the_derivative_of_the_free_stream() {
        for forcing in [
            Forcing::Sinusoidal {
                amplitude: 1.5,
                period: 5.0,
                phase: 0.3,
            },
            Forcing::Stokes2 {
                u1: 1.2,
                u2: 0.3,
                period: 5.0,
                phase: 0.0,
            },
        ] {
            let body = BodyForce {
                forcing,
                mean_acceleration: 0.0,
                slope: 0.0,
            };
            for t in [0.0, 0.7, 2.1, 4.4] {
                let h = 1e-5;
                let derivative = (body.free_stream(t + h).unwrap()
                    - body.free_stream(t - h).unwrap())
                    / (2.0 * h);
                assert!((derivative - body.acceleration(t)).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn velocity_table_slope_and_repeat() {
        let table =
            ForcingTable::parse("# t U0\n0, 0\n1, 2\n2 0\n", TableColumn::Velocity, true).unwrap();
        assert_eq!(table.acceleration(0.5), 2.0);
        assert_eq!(table.acceleration(1.5), -2.0);
        assert_eq!(table.acceleration(2.5), 2.0);
        assert!((table.interpolate(3.25) - 1.5).abs() < 1e-12);
    }

    #[test]
    fn table_errors_name_the_line() {
        let error =
            ForcingTable::parse("0 1\n1 x\n", TableColumn::Acceleration, false).unwrap_err();
        assert!(error.contains("line 2"), "{error}");
        let error =
            ForcingTable::parse("0 1\n0 2\n", TableColumn::Acceleration, false).unwrap_err();
        assert!(error.contains("does not increase"), "{error}");
        let error = ForcingTable::parse("0 1\n", TableColumn::Acceleration, false).unwrap_err();
        assert!(error.contains("at least two"), "{error}");
    }

    /// A current with linear friction, du/dt = a_c - u / T_f, settles on its target with the
    /// controller holding exactly the acceleration that friction takes (U_c / T_f).
    #[test]
    fn the_current_control_settles_on_its_target_against_friction() {
        let (target, friction_time, dt) = (0.25, 3.0, 1e-3);
        let mut control = CurrentControl::new(target, 2.0);
        let mut current = 0.0;
        let mut last = 0.0;
        for _ in 0..40_000 {
            last = control.advance(current, dt);
            current += dt * (last - current / friction_time);
        }
        assert!((current - target).abs() < 1e-4, "{current}");
        assert!((last - target / friction_time).abs() < 1e-4, "{last}");
    }
}
