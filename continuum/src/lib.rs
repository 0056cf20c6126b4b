//! # segflow-continuum: the segregation model
//!
//! Finite-volume solvers for the convective-diffusion segregation equation and the seed's
//! closed-form theory (t_S, f_crit, L_crit, tumbler relations).
