//! The seed's systems on the case framework ([`crate::framework`]), one folder each whose
//! files name the pipeline stages. `segflow run CASE` dispatches on the case file's
//! `system` key ([`SYSTEMS`]).

pub mod chute;
pub mod finite_chute;

/// The `system` values a case file may name, with one line on each.
pub const SYSTEMS: &[(&str, &str)] = &[
    (
        "periodic_chute",
        "periodic chute, segregation of a bidisperse mixture (section 4.4.2.4)",
    ),
    (
        "finite_chute",
        "finite chute with hopper, gate and bins, deposit and critical chute length (sections 4.3-4.4)",
    ),
    (
        "pegs",
        "peg separator, single particles through a lattice of pegs (section 5.1.2.2)",
    ),
];
pub mod pegs;
