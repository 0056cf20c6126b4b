//! DEM profiles written as a dataset (`dataset.toml` + `profiles.csv`), the format that
//! `segflow fit` reads, so a DEM run or an imported dump is directly a dataset.
