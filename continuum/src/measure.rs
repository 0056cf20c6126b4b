//! Segregation measures of a depth profile (section 2.3 of the source).

/// A scalar measure of how segregated a profile of bin averages is (0 when well mixed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegregationMeasure {
    /// Danckwerts' intensity of segregation `IS = sigma / sqrt(cbar (1 - cbar))`, with `sigma`
    /// the standard deviation of the bin averages about their mean `cbar` (section 2.3.1):
    /// 0 well mixed, 1 fully segregated.
    #[default]
    Intensity,
    /// Relative standard deviation `RSD = sigma / cbar` (section 2.3.4).
    RelativeStdDev,
}

impl SegregationMeasure {
    /// The measure of the bin averages `c` (equal bins).
    pub fn of(&self, c: &[f64]) -> f64 {
        let n = c.len().max(1) as f64;
        let mean = c.iter().sum::<f64>() / n;
        let var = c.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        match self {
            SegregationMeasure::Intensity => {
                let denom = mean * (1.0 - mean);
                if denom > 0.0 {
                    (var / denom).sqrt()
                } else {
                    0.0
                }
            }
            SegregationMeasure::RelativeStdDev => {
                if mean != 0.0 {
                    var.sqrt() / mean.abs()
                } else {
                    0.0
                }
            }
        }
    }

    /// The name used in files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            SegregationMeasure::Intensity => "intensity",
            SegregationMeasure::RelativeStdDev => "relative_std_dev",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intensity_is_zero_mixed_and_one_segregated() {
        assert!(SegregationMeasure::Intensity.of(&[0.4; 10]) < 1e-14);
        let seg: Vec<f64> = (0..10).map(|i| if i < 4 { 1.0 } else { 0.0 }).collect();
        assert!((SegregationMeasure::Intensity.of(&seg) - 1.0).abs() < 1e-14);
        let rsd = SegregationMeasure::RelativeStdDev.of(&[1.0, 3.0]);
        assert!((rsd - 0.5).abs() < 1e-15);
    }
}
