//! Peg-array static separator (seed section 5.1): the random-walk model and the DEM case.
