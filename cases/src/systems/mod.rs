//! The seed's systems on the case framework ([`crate::framework`]), one folder each whose
//! files name the pipeline stages. `segflow run CASE` dispatches on the case file's
//! `system` key ([`SYSTEMS`], [`dispatch`]).

pub mod chute;
pub mod droplet;
pub mod drum;
pub mod finite_chute;

/// The `system` values a case file may name, with one line on each.
pub const SYSTEMS: &[(&str, &str)] = &[
    (
        "periodic_chute",
        "periodic chute, segregation of a bidisperse mixture (section 4.4.2.4)",
    ),
    (
        "drum",
        "rotating drum with baffles, layer passes and mixing against revolutions (chapter 3)",
    ),
    (
        "finite_chute",
        "finite chute with hopper, gate and bins, deposit and critical chute length (sections 4.3-4.4)",
    ),
    (
        "pegs",
        "peg separator, single particles through a lattice of pegs (section 5.1.2.2)",
    ),
    (
        "ratchet",
        "vibrated sawtooth ratchet, horizontal separation of a binary mixture (section 5.2)",
    ),
    (
        "droplet",
        "DPD droplet with charged stabilisers at the corners of a cube, its shape against time (appendix A)",
    ),
];
pub mod pegs;
pub mod ratchet;

use crate::framework::System;

/// The embedded case files, by the name `segflow run NAME` takes instead of a path.
pub const EMBEDDED: &[(&str, &str)] = &[
    ("periodic_chute", chute::PERIODIC_CHUTE_TOML),
    ("demo", chute::DEMO_TOML),
    ("pegs", pegs::PEGS_TOML),
    ("drum", drum::DRUM_TOML),
    ("finite_chute", finite_chute::FINITE_CHUTE_TOML),
    ("ratchet", ratchet::RATCHET_TOML),
    ("droplet", droplet::DROPLET_TOML),
    ("droplet_reduced", droplet::DROPLET_REDUCED_TOML),
];

/// Something done with one system type, chosen at run time by its name ([`dispatch`]): the
/// one place that maps `system` names to types, for `segflow run`, `segflow sweep` and
/// whatever else takes a case file.
pub trait Visit {
    /// What the visit gives.
    type Output;
    /// Does it for system `S`.
    fn visit<S: System>(self) -> Self::Output;
}

/// Calls `v` with the system named `name`; `None` when no system has that name.
pub fn dispatch<V: Visit>(name: &str, v: V) -> Option<V::Output> {
    Some(match name {
        chute::PeriodicChute::NAME => v.visit::<chute::PeriodicChute>(),
        pegs::PegSeparator::NAME => v.visit::<pegs::PegSeparator>(),
        ratchet::Ratchet::NAME => v.visit::<ratchet::Ratchet>(),
        drum::Drum::NAME => v.visit::<drum::Drum>(),
        finite_chute::NAME => v.visit::<finite_chute::FiniteChute>(),
        droplet::Droplet::NAME => v.visit::<droplet::Droplet>(),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Name;
    impl Visit for Name {
        type Output = &'static str;
        fn visit<S: System>(self) -> &'static str {
            S::NAME
        }
    }

    #[test]
    fn every_listed_system_dispatches_to_itself() {
        for (name, _) in SYSTEMS {
            assert_eq!(dispatch(name, Name), Some(*name), "system {name}");
        }
        assert_eq!(dispatch("no_such_system", Name), None);
    }
}
