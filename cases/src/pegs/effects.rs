//! Effects that can be switched on in the random walk, and the readings of the seed's text.
//!
//! The seed's walk (eqs. 5.1-5.2) restarts the particle from rest after each collision,
//! accelerates it at the rolling-sphere rate `(5/7) g sin(theta)` and re-places it uniformly
//! in the gap beside the struck peg. Each [`WalkEffect`] relaxes one of these assumptions;
//! all are off by default and combine in any subset. The [`Reading`] holds the choices made
//! where the seed's text allows more than one interpretation.

use super::error::{PegsError, check_closed};
use serde::Serialize;

/// One named effect of the walk model, with its parameter bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum WalkEffect {
    /// `speed_carryover` `e` (dimensionless, [-1, 1]): after striking a peg the particle keeps
    /// the fraction `e` of its streamwise speed, `v+ = e v-`, instead of restarting from rest
    /// (`e = 0`, the seed). `e = 1` means the pegs only deflect and never slow the particle;
    /// `e < 0` is a rebound up the incline (the particle climbs back, stops and rolls down
    /// again, `t = (sqrt(v0^2 + 2 a l) - v0) / a` holds for `v0 < 0`; the upstream row is not
    /// tested during the excursion).
    SpeedCarryover,
    /// `rolling_acceleration` `k` (dimensionless, [0.05, 1]): the streamwise acceleration is
    /// `a = k g sin(theta)` instead of the rolling-sphere `k = 5/7` (the seed). `k = 1` is
    /// frictionless sliding; `k < 5/7` stands for rolling resistance and base roughness.
    RollingAcceleration,
    /// `lateral_spread` `gamma` (dimensionless, [0.1, 10]): after a collision the offset
    /// across the gap is `w U^gamma` with `U` uniform on [0, 1) and `w` the gap width, instead
    /// of `w U` (`gamma = 1`, the seed's eq. 5.2). `gamma > 1` keeps the particle close to the
    /// struck peg (small deflections), `gamma < 1` throws it towards the far peg.
    LateralSpread,
    /// `transverse_jitter` `sigma` (dimensionless, [0, 2]): while rolling between rows the
    /// particle is displaced across the incline by a Gaussian step of standard deviation
    /// `sigma 2S sqrt(dx / H_p)` over a streamwise distance `dx` (lateral diffusion from the
    /// bumpy base, seed section 5.1.1, and from the spin a collision leaves), instead of
    /// moving on a straight line (`sigma = 0`, the seed). It closes the straight free lanes
    /// of the seed's walk.
    TransverseJitter,
}

impl WalkEffect {
    /// All effects, in a fixed order.
    pub const ALL: [WalkEffect; 4] = [
        WalkEffect::SpeedCarryover,
        WalkEffect::RollingAcceleration,
        WalkEffect::LateralSpread,
        WalkEffect::TransverseJitter,
    ];

    /// The effect's name as used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            WalkEffect::SpeedCarryover => "speed_carryover",
            WalkEffect::RollingAcceleration => "rolling_acceleration",
            WalkEffect::LateralSpread => "lateral_spread",
            WalkEffect::TransverseJitter => "transverse_jitter",
        }
    }

    /// Inclusive bounds `(min, max)` of the effect's parameter.
    pub fn bounds(self) -> (f64, f64) {
        match self {
            WalkEffect::SpeedCarryover => (-1.0, 1.0),
            WalkEffect::RollingAcceleration => (0.05, 1.0),
            WalkEffect::LateralSpread => (0.1, 10.0),
            WalkEffect::TransverseJitter => (0.0, 2.0),
        }
    }

    /// The parameter value at which the effect reproduces the seed's walk.
    pub fn neutral(self) -> f64 {
        match self {
            WalkEffect::SpeedCarryover => 0.0,
            WalkEffect::RollingAcceleration => super::geometry::ROLLING_FACTOR,
            WalkEffect::LateralSpread => 1.0,
            WalkEffect::TransverseJitter => 0.0,
        }
    }
}

/// The effects switched on, each with its parameter (`None`: off, the seed's assumption).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct WalkEffects {
    /// See [`WalkEffect::SpeedCarryover`]; `None` is `e = 0`.
    pub speed_carryover: Option<f64>,
    /// See [`WalkEffect::RollingAcceleration`]; `None` is `k = 5/7`.
    pub rolling_acceleration: Option<f64>,
    /// See [`WalkEffect::LateralSpread`]; `None` is `gamma = 1`.
    pub lateral_spread: Option<f64>,
    /// See [`WalkEffect::TransverseJitter`]; `None` is `sigma = 0`.
    pub transverse_jitter: Option<f64>,
}

impl WalkEffects {
    /// No effect: the seed's walk.
    pub fn none() -> Self {
        Self::default()
    }

    /// The parameter of `effect`, if it is on.
    pub fn get(&self, effect: WalkEffect) -> Option<f64> {
        match effect {
            WalkEffect::SpeedCarryover => self.speed_carryover,
            WalkEffect::RollingAcceleration => self.rolling_acceleration,
            WalkEffect::LateralSpread => self.lateral_spread,
            WalkEffect::TransverseJitter => self.transverse_jitter,
        }
    }

    /// Switches `effect` on with parameter `value` (or off with `None`); returns the result.
    pub fn with(mut self, effect: WalkEffect, value: Option<f64>) -> Self {
        match effect {
            WalkEffect::SpeedCarryover => self.speed_carryover = value,
            WalkEffect::RollingAcceleration => self.rolling_acceleration = value,
            WalkEffect::LateralSpread => self.lateral_spread = value,
            WalkEffect::TransverseJitter => self.transverse_jitter = value,
        }
        self
    }

    /// The effects that are on, in [`WalkEffect::ALL`] order.
    pub fn active(&self) -> Vec<(WalkEffect, f64)> {
        WalkEffect::ALL
            .iter()
            .filter_map(|&e| self.get(e).map(|v| (e, v)))
            .collect()
    }

    /// The parameter of `effect`, or its neutral value when it is off.
    pub fn value_or_neutral(&self, effect: WalkEffect) -> f64 {
        self.get(effect).unwrap_or_else(|| effect.neutral())
    }

    /// Checks every active parameter against [`WalkEffect::bounds`].
    pub fn validate(&self) -> Result<(), PegsError> {
        for (effect, value) in self.active() {
            let (lo, hi) = effect.bounds();
            check_closed(effect.name(), value, lo, hi, "")?;
        }
        Ok(())
    }
}

/// Which lateral distance decides a collision with the next peg in the path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CollisionTest {
    /// The particle strikes the peg when its centre passes within `R_p + R_peg` of the peg's
    /// centre (the particle has a size; the reading used by default).
    #[default]
    ParticleAndPeg,
    /// Only the particle's centre line is tested: a collision when it passes within `R_peg`.
    CentreLine,
}

/// The interval across which the particle is re-placed after a collision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReplacementGap {
    /// Seed eq. 5.2 literally: `z_p = z_peg + A (R_peg + R_p) + A (2S - 2 R_peg - 2 R_p) U`,
    /// every centre position at which the particle touches neither the struck peg nor its
    /// neighbour in the row.
    #[default]
    Eq52,
    /// The whole edge-to-edge gap: `z_p = z_peg + A R_peg + A (2S - 2 R_peg) U`.
    EdgeToEdge,
}

/// Where the particle starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Release {
    /// At rest, one row spacing `H_p` above the first row (the seed: "above a height equal to
    /// the vertical peg spacing"). The unhindered path is then `L + H_p` long.
    #[default]
    AboveFirstRow,
    /// At rest on the line of the first row; the unhindered path is `L` long.
    AtFirstRow,
}

/// The choices made where the seed's description of the walk is ambiguous.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Reading {
    /// Collision test.
    pub collision_test: CollisionTest,
    /// Re-placement interval.
    pub gap: ReplacementGap,
    /// Release point.
    pub release: Release,
}

impl Reading {
    /// Every combination of the three choices, the default reading first.
    pub fn all() -> Vec<Reading> {
        let mut out = Vec::with_capacity(8);
        for collision_test in [CollisionTest::ParticleAndPeg, CollisionTest::CentreLine] {
            for gap in [ReplacementGap::Eq52, ReplacementGap::EdgeToEdge] {
                for release in [Release::AboveFirstRow, Release::AtFirstRow] {
                    out.push(Reading {
                        collision_test,
                        gap,
                        release,
                    });
                }
            }
        }
        out
    }

    /// A short label such as `particle+peg / eq5.2 / above`.
    pub fn label(&self) -> String {
        let c = match self.collision_test {
            CollisionTest::ParticleAndPeg => "particle+peg",
            CollisionTest::CentreLine => "centre-line",
        };
        let g = match self.gap {
            ReplacementGap::Eq52 => "eq5.2",
            ReplacementGap::EdgeToEdge => "edge-to-edge",
        };
        let r = match self.release {
            Release::AboveFirstRow => "above",
            Release::AtFirstRow => "at-row",
        };
        format!("{c} / {g} / {r}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effects_validate_their_bounds() {
        assert!(WalkEffects::none().validate().is_ok());
        let ok = WalkEffects::none()
            .with(WalkEffect::SpeedCarryover, Some(0.5))
            .with(WalkEffect::LateralSpread, Some(2.0));
        assert!(ok.validate().is_ok());
        assert_eq!(ok.active().len(), 2);
        let bad = WalkEffects::none().with(WalkEffect::RollingAcceleration, Some(1.5));
        let e = bad.validate().unwrap_err().to_string();
        assert!(
            e.contains("rolling_acceleration") && e.contains("[0.05, 1]"),
            "{e}"
        );
        let nan = WalkEffects::none().with(WalkEffect::SpeedCarryover, Some(f64::NAN));
        assert!(nan.validate().is_err());
    }

    #[test]
    fn neutral_values_lie_within_bounds() {
        for e in WalkEffect::ALL {
            let (lo, hi) = e.bounds();
            assert!(lo <= e.neutral() && e.neutral() <= hi, "{}", e.name());
        }
        assert_eq!(Reading::all().len(), 8);
        assert_eq!(Reading::all()[0], Reading::default());
    }
}
