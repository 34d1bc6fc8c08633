//! `[stability]`: the bounds of the instability detectors (docs/theory.md (15.4)–(15.9)). Each
//! is a finite number in its documented range; a bound of zero, a negative or a NaN one would
//! either stop every run or none, so it is refused naming the field and the range.

use super::Checker;
use crate::error::Result;
use crate::scene::schema::StabilityFile;
use crate::scene::Stability;

impl Checker<'_> {
    pub(super) fn stability(&self, s: &StabilityFile) -> Result<Stability> {
        let in_unit = |field: &str, v: f64| self.interval(field, v, v > 0.0 && v <= 1.0, "(0, 1]");
        Ok(Stability {
            energy_balance: in_unit("stability.energy_balance", s.energy_balance)?,
            negative_energy: in_unit("stability.negative_energy", s.negative_energy)?,
            speed_factor: self.positive("stability.speed_factor", s.speed_factor)?,
            min_density_ratio: self.interval(
                "stability.min_density_ratio",
                s.min_density_ratio,
                s.min_density_ratio > 0.0 && s.min_density_ratio < 1.0,
                "(0, 1)",
            )?,
            max_density_ratio: self.interval("stability.max_density_ratio", s.max_density_ratio, s.max_density_ratio > 1.0, "(1, inf)")?,
            clump_distance: in_unit("stability.clump_distance", s.clump_distance)?,
            clump_fraction: in_unit("stability.clump_fraction", s.clump_fraction)?,
        })
    }
}
