//! `sheetflow formula NAME [--key value]...`: evaluate a transport formula, a threshold or a
//! settling velocity (src/formulae). One key may be a range `low:high:count`, which prints a
//! table, one line per value. Every line is `key=value` pairs, inputs first.

use std::collections::BTreeMap;

use sheetflow::formulae::oscillatory::{self, WaveCycle};
use sheetflow::formulae::{Sediment, steady, threshold};

/// Input keys of a formula with their defaults (NaN: computed when not given).
type Keys = &'static [(&'static str, f64)];

/// Each formula's name, what it gives, and what it takes besides the sediment keys.
const FORMULAE: [(&str, &str, Keys); 12] = [
    (
        "critical_shields",
        "Soulsby & Whitehouse (1997) theta_cr and D*",
        &[],
    ),
    (
        "settling_velocity",
        "Soulsby (1997) and Ferguson & Church (2004) w_s (m/s)",
        &[],
    ),
    (
        "meyer_peter_muller",
        "Phi = 8 (theta - 0.047)^1.5",
        &[("theta", 1.0)],
    ),
    (
        "wong_parker",
        "Phi = 3.97 (theta - 0.0495)^1.5",
        &[("theta", 1.0)],
    ),
    ("wilson", "Phi = 11.8 theta^1.5", &[("theta", 1.0)]),
    (
        "ribberink",
        "steady: Phi = 10.4 (theta - theta_cr)^1.67",
        &[("theta", 1.0), ("theta_cr", f64::NAN)],
    ),
    (
        "ribberink_wave",
        "net Phi of the quasi-steady wave formula (m = 11, n = 1.65)",
        WAVE,
    ),
    ("madsen_grant", "net q_s = < 40 w_s D50 theta'^3 >", WAVE),
    ("bailard", "net q_s of Bailard's energetics model", WAVE),
    (
        "dibajnia_watanabe",
        "net q_s of Dibajnia & Watanabe (1992)",
        WAVE,
    ),
    (
        "swart",
        "wave friction factor f_w(k_s, a)",
        &[("ks", 1e-3), ("a", 1.0)],
    ),
    (
        "phase_lag",
        "Dohmen-Janssen phase-lag parameter p and reduction factor r",
        WAVE,
    ),
];

/// The wave keys: free stream u = u0 + u1 cos(w t) + u2 cos(2 w t) (m/s), period (s),
/// theta_cr (default Soulsby & Whitehouse) and w_s (default Soulsby).
const WAVE: Keys = &[
    ("u0", 0.0),
    ("u1", 1.5),
    ("u2", 0.0),
    ("period", 5.0),
    ("theta_cr", f64::NAN),
    ("w_s", f64::NAN),
];

/// The sediment keys and their defaults (quartz sand in fresh water at 20 C; d90 = 1.5 d50).
const SEDIMENT: [(&str, f64); 6] = [
    ("d50", 2e-4),
    ("d90", f64::NAN),
    ("rho_s", 2650.0),
    ("rho", 998.0),
    ("nu", 1.0e-3 / 998.0),
    ("g", 9.81),
];

/// A parsed value: one number or a range.
enum Value {
    One(f64),
    Range(f64, f64, usize),
}

fn usage() -> String {
    let mut text =
        String::from("formulae (sediment keys for all: --d50 --d90 --rho_s --rho --nu --g):\n");
    for (name, what, keys) in FORMULAE {
        let keys: Vec<String> = keys.iter().map(|(key, _)| format!("--{key}")).collect();
        text.push_str(&format!("  {name:<20} {what}  {}\n", keys.join(" ")));
    }
    text
}

fn parse_value(key: &str, text: &str) -> Result<Value, String> {
    let number = |part: &str| {
        part.trim()
            .parse::<f64>()
            .ok()
            .filter(|value| value.is_finite())
            .ok_or_else(|| format!("--{key} {text}: `{part}` is not a finite number"))
    };
    let parts: Vec<&str> = text.split(':').collect();
    match parts.as_slice() {
        [one] => Ok(Value::One(number(one)?)),
        [low, high, count] => {
            let count: usize = count
                .trim()
                .parse()
                .ok()
                .filter(|count| (2..=10_000).contains(count))
                .ok_or_else(|| {
                    format!(
                        "--{key} {text}: the count of a range low:high:count must be 2 to 10000"
                    )
                })?;
            Ok(Value::Range(number(low)?, number(high)?, count))
        }
        _ => Err(format!(
            "--{key} {text}: give a number or a range low:high:count"
        )),
    }
}

/// The command line of one formula, built from its keys: `--key VALUE` each, with its default
/// in the help (`sheetflow formula NAME --help`).
fn command_of(
    name: &'static str,
    what: &'static str,
    keys: &[(&'static str, f64)],
) -> clap::Command {
    let mut command = clap::Command::new(name)
        .about(what)
        .no_binary_name(true)
        .after_help("One key may be a range LOW:HIGH:COUNT, which prints one line per value.");
    for (key, default) in keys {
        let help = if default.is_nan() {
            "computed from the others when not given".to_string()
        } else {
            format!("default {default}")
        };
        command = command.arg(
            clap::Arg::new(*key)
                .long(*key)
                .value_name("VALUE")
                .allow_negative_numbers(true)
                .help(help),
        );
    }
    command
}

/// Run the command: `name` and its `--key value` arguments; returns the lines to print.
pub fn formula(name: &str, arguments: &[String]) -> Result<Vec<String>, String> {
    if ["list", "--help", "-h", "help"].contains(&name) {
        return Ok(usage().lines().map(str::to_string).collect());
    }
    let Some(&(known, what, keys)) = FORMULAE.iter().find(|(known, _, _)| *known == name) else {
        return Err(format!("unknown formula `{name}`\n{}", usage()));
    };
    let allowed: Vec<(&'static str, f64)> = SEDIMENT.iter().chain(keys.iter()).copied().collect();
    let matches = match command_of(known, what, &allowed).try_get_matches_from(arguments) {
        Ok(matches) => matches,
        Err(error) if error.kind() == clap::error::ErrorKind::DisplayHelp => {
            return Ok(error.to_string().lines().map(str::to_string).collect());
        }
        Err(error) => {
            let message = error.render().to_string();
            return Err(format!("{name}: {}", message.trim_start_matches("error: ")));
        }
    };
    let mut given: BTreeMap<String, Value> = BTreeMap::new();
    for (key, _) in &allowed {
        if let Some(text) = matches.get_one::<String>(key) {
            given.insert(key.to_string(), parse_value(key, text)?);
        }
    }
    let ranges: Vec<&String> = given
        .iter()
        .filter(|(_, value)| matches!(value, Value::Range(..)))
        .map(|(key, _)| key)
        .collect();
    if ranges.len() > 1 {
        return Err(format!("at most one key may be a range; given: {ranges:?}"));
    }
    let points: Vec<BTreeMap<&str, f64>> = match ranges.first() {
        None => vec![resolve(&allowed, &given, None)],
        Some(key) => {
            let Value::Range(low, high, count) = given[*key] else {
                unreachable!("ranges holds range keys only")
            };
            (0..count)
                .map(|i| {
                    let value = if i + 1 == count {
                        high
                    } else {
                        low + (high - low) * i as f64 / (count - 1) as f64
                    };
                    resolve(&allowed, &given, Some((key.as_str(), value)))
                })
                .collect()
        }
    };
    points.iter().map(|inputs| evaluate(name, inputs)).collect()
}

/// The inputs of one evaluation: given values, the range's value, else defaults.
fn resolve<'a>(
    allowed: &[(&'a str, f64)],
    given: &BTreeMap<String, Value>,
    range: Option<(&str, f64)>,
) -> BTreeMap<&'a str, f64> {
    allowed
        .iter()
        .map(|(key, default)| {
            let value = match (range, given.get(*key)) {
                (Some((range_key, value)), _) if range_key == *key => value,
                (_, Some(Value::One(value))) => *value,
                _ => *default,
            };
            (*key, value)
        })
        .collect()
}

fn evaluate(name: &str, inputs: &BTreeMap<&str, f64>) -> Result<String, String> {
    let sediment = sediment_of(inputs)?;
    let given = |key: &str| inputs.get(key).copied().filter(|value| !value.is_nan());
    let critical = given("theta_cr").unwrap_or_else(|| threshold::critical_shields(&sediment));
    let settling = given("w_s").unwrap_or_else(|| threshold::settling_velocity_soulsby(&sediment));
    let results = match name {
        "critical_shields" => vec![
            ("d_star", sediment.dimensionless_diameter()),
            ("theta_cr", threshold::critical_shields(&sediment)),
        ],
        "settling_velocity" => vec![
            (
                "w_s_soulsby",
                threshold::settling_velocity_soulsby(&sediment),
            ),
            (
                "w_s_ferguson_church",
                threshold::settling_velocity_ferguson_church(&sediment),
            ),
        ],
        "meyer_peter_muller" | "wong_parker" | "wilson" | "ribberink" => {
            steady_results(name, inputs["theta"], critical, sediment.transport_scale())
        }
        "swart" => vec![(
            "f_w",
            oscillatory::swart_friction_factor(inputs["ks"], inputs["a"]),
        )],
        "ribberink_wave" | "madsen_grant" | "bailard" | "dibajnia_watanabe" | "phase_lag" => {
            wave_results(name, &sediment, inputs, (critical, settling))
        }
        _ => unreachable!("names come from FORMULAE"),
    };
    let line: Vec<String> = inputs
        .iter()
        .filter(|(_, value)| !value.is_nan())
        .map(|(key, value)| format!("{key}={value}"))
        .chain(
            results
                .iter()
                .map(|(key, value)| format!("{key}={value:.6e}")),
        )
        .collect();
    Ok(line.join(" "))
}

/// The sediment of the inputs (d90 = 1.5 d50 unless given), after the checks that the
/// lengths, densities and viscosity are positive and the grains sink.
fn sediment_of(inputs: &BTreeMap<&str, f64>) -> Result<Sediment, String> {
    for (key, value) in inputs {
        let positive = !matches!(
            *key,
            "theta" | "u0" | "u1" | "u2" | "theta_cr" | "w_s" | "d90"
        );
        if positive && *value <= 0.0 {
            return Err(format!("--{key} = {value}: must be positive"));
        }
    }
    let d50 = inputs["d50"];
    let sediment = Sediment {
        d50,
        d90: if inputs["d90"].is_nan() {
            1.5 * d50
        } else {
            inputs["d90"]
        },
        grain_density: inputs["rho_s"],
        fluid_density: inputs["rho"],
        kinematic_viscosity: inputs["nu"],
        gravity: inputs["g"],
    };
    if sediment.grain_density <= sediment.fluid_density {
        return Err("--rho_s must exceed --rho: the grains must sink".into());
    }
    Ok(sediment)
}

/// A steady transport formula at Shields number `theta`: (theta_cr for Ribberink), Phi and
/// q_s = Phi `scale` (m^2/s).
fn steady_results(name: &str, theta: f64, critical: f64, scale: f64) -> Vec<(&'static str, f64)> {
    let mut results = Vec::new();
    let phi = match name {
        "meyer_peter_muller" => steady::meyer_peter_muller(theta),
        "wong_parker" => steady::wong_parker(theta),
        "wilson" => steady::wilson(theta),
        _ => {
            results.push(("theta_cr", critical));
            steady::ribberink_steady(theta, critical)
        }
    };
    results.extend([("phi", phi), ("q_s", phi * scale)]);
    results
}

/// A wave formula over the second-order Stokes cycle of the inputs: the friction factor and
/// roughness, then (with theta_cr or w_s as the formula uses them) Phi and q_s, or for the
/// phase lag its parameter p and factor r.
fn wave_results(
    name: &str,
    sediment: &Sediment,
    inputs: &BTreeMap<&str, f64>,
    (critical, settling): (f64, f64),
) -> Vec<(&'static str, f64)> {
    let period = inputs["period"];
    let cycle = WaveCycle::stokes2(inputs["u0"], inputs["u1"], inputs["u2"], period, 2000);
    let (friction_factor, roughness) = oscillatory::friction(sediment, &cycle);
    let mut results = vec![("f_w", friction_factor), ("k_s", roughness)];
    let q_s = match name {
        "ribberink_wave" => {
            results.push(("theta_cr", critical));
            oscillatory::ribberink_wave(sediment, &cycle, critical) * sediment.transport_scale()
        }
        "madsen_grant" => {
            results.push(("w_s", settling));
            oscillatory::madsen_grant(sediment, &cycle, friction_factor, settling)
        }
        "bailard" => {
            results.push(("w_s", settling));
            oscillatory::bailard(sediment, &cycle, friction_factor, settling)
        }
        "dibajnia_watanabe" => {
            results.push(("w_s", settling));
            oscillatory::dibajnia_watanabe(sediment, &cycle, settling)
        }
        _ => {
            let amplitude = cycle.amplitude();
            let p = oscillatory::phase_lag_parameter(
                sediment,
                friction_factor,
                amplitude,
                period,
                settling,
            );
            let r = oscillatory::phase_lag_factor(inputs["u0"], amplitude, p);
            results.extend([("p", p), ("r", r)]);
            return results;
        }
    };
    results.extend([("phi", q_s / sediment.transport_scale()), ("q_s", q_s)]);
    results
}
