//! Transport formulae for steady flow, as Einstein numbers `Phi(theta)` (thesis A.1.1;
//! docs/theory.md §5). The sign follows the flow (theta < 0: transport against x); below the
//! threshold there is none.

use super::excess_shields_power;

/// Meyer-Peter & Müller (1948): `Phi = 8 (theta - 0.047)^1.5`; bed load of sand and gravel in
/// rivers, theta up to about 0.25 in its data.
pub fn meyer_peter_muller(theta: f64) -> f64 {
    excess_shields_power(theta, 0.047, 8.0, 1.5)
}

/// Wong & Parker (2006), J. Hydraul. Eng. 132(11), 1159: MPM's own data re-analysed,
/// `Phi = 3.97 (theta - 0.0495)^1.5`.
pub fn wong_parker(theta: f64) -> f64 {
    excess_shields_power(theta, 0.0495, 3.97, 1.5)
}

/// Wilson (1987), J. Waterway 113(1), 13: sheet flow at high Shields numbers,
/// `q_s = 11.8 / (g (s - 1)) (tau / rho)^1.5`, i.e. `Phi = 11.8 theta^1.5`, no threshold (theta > 0.8).
pub fn wilson(theta: f64) -> f64 {
    excess_shields_power(theta, 0.0, 11.8, 1.5)
}

/// Ribberink (1998), Coastal Eng. 34, 59, steady flow: `Phi = 10.4 (theta' - theta_cr)^1.67`
/// with theta' the skin-friction Shields number of a plane bed; fitted to sheet flow and bed
/// load data up to theta' of about 5.
pub fn ribberink_steady(theta: f64, critical: f64) -> f64 {
    excess_shields_power(theta, critical, 10.4, 1.67)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_values() {
        // MPM at theta = 1: 8 * 0.953^1.5 = 7.4427
        assert!((meyer_peter_muller(1.0) - 8.0 * 0.953f64.powf(1.5)).abs() < 1e-12);
        assert!((meyer_peter_muller(1.0) - 7.4427).abs() < 1e-4);
        // Wong & Parker at theta = 0.5: 3.97 * 0.4505^1.5 = 1.2004
        assert!((wong_parker(0.5) - 1.2004).abs() < 1e-4);
        // Wilson at theta = 1: 11.8
        assert!((wilson(1.0) - 11.8).abs() < 1e-12);
        // Ribberink steady at theta = 1, theta_cr = 0.05: 10.4 * 0.95^1.67 = 9.5462
        assert!((ribberink_steady(1.0, 0.05) - 9.5462).abs() < 1e-4);
    }

    #[test]
    fn below_the_threshold_nothing_moves_and_the_sign_follows_the_flow() {
        assert_eq!(meyer_peter_muller(0.04), 0.0);
        assert_eq!(wong_parker(-0.049), 0.0);
        assert_eq!(ribberink_steady(0.05, 0.05), 0.0);
        for theta in [0.3, 1.0, 2.0] {
            assert_eq!(meyer_peter_muller(-theta), -meyer_peter_muller(theta));
            assert_eq!(wilson(-theta), -wilson(theta));
            assert_eq!(
                ribberink_steady(-theta, 0.05),
                -ribberink_steady(theta, 0.05)
            );
        }
    }
}
