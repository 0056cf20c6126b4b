//! The run's line plots: the mixing indices against time with their onset fits (Figs. 44-46
//! of the source) and the shear rate against time (Fig. 42), drawn by the project's one SVG
//! writer ([`fitting::plot`]); the concentration profiles against the models (Fig. 43) are
//! [`fitting::plot::write_plots_named`]'s.

pub use fitting::plot::{LinePlot as Plot, Series, palette as colour};
