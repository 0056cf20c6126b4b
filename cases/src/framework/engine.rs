//! The engine a system runs on: what the run loop ([`super::run`]) and the checkpoint file
//! ([`super::checkpoint`]) need of it, and nothing more. Implemented for the DEM engine
//! ([`dem::System`]) and the DPD engine ([`dem::dpd::DpdSystem`]).

use std::path::Path;

/// An engine stepped by the run loop and stored in the checkpoint.
pub trait Engine: Sized + 'static {
    /// The engine's name in run errors (`DEM engine at t = ...`).
    const LABEL: &'static str;
    /// The unit of [`Engine::time`] in messages (`s` for DEM; DPD time units otherwise).
    const TIME_UNIT: &'static str;
    /// The tag of the engine's checkpoint format in the layout fingerprint.
    const CHECKPOINT_TAG: &'static str;
    /// The engine's own checkpoint format version (part of the layout fingerprint).
    const CHECKPOINT_VERSION: u32;
    /// The engine's errors.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Advances `steps` steps.
    fn advance(&mut self, steps: u64) -> Result<(), Self::Error>;
    /// Simulated time.
    fn time(&self) -> f64;
    /// Steps done since the engine was built.
    fn step_count(&self) -> u64;
    /// The full state as bytes (restored bitwise by [`Engine::from_checkpoint_bytes`]).
    fn checkpoint_bytes(&self) -> Vec<u8>;
    /// The state written by [`Engine::checkpoint_bytes`]; `path` names the file in errors.
    fn from_checkpoint_bytes(data: &[u8], path: &Path) -> Result<Self, Self::Error>;
}

impl Engine for dem::System {
    const LABEL: &'static str = "DEM";
    const TIME_UNIT: &'static str = "s";
    const CHECKPOINT_TAG: &'static str = "dem";
    const CHECKPOINT_VERSION: u32 = dem::checkpoint::CHECKPOINT_VERSION;
    type Error = dem::DemError;

    fn advance(&mut self, steps: u64) -> Result<(), dem::DemError> {
        self.run(steps, &mut [])
    }
    fn time(&self) -> f64 {
        dem::System::time(self)
    }
    fn step_count(&self) -> u64 {
        dem::System::step_count(self)
    }
    fn checkpoint_bytes(&self) -> Vec<u8> {
        dem::System::checkpoint_bytes(self)
    }
    fn from_checkpoint_bytes(data: &[u8], path: &Path) -> Result<Self, dem::DemError> {
        dem::System::from_checkpoint_bytes(data, path)
    }
}

impl Engine for dem::dpd::DpdSystem {
    const LABEL: &'static str = "DPD";
    const TIME_UNIT: &'static str = "(DPD time)";
    const CHECKPOINT_TAG: &'static str = "dpd";
    const CHECKPOINT_VERSION: u32 = dem::dpd::checkpoint::CHECKPOINT_VERSION;
    type Error = dem::dpd::DpdError;

    fn advance(&mut self, steps: u64) -> Result<(), dem::dpd::DpdError> {
        self.run(steps)
    }
    fn time(&self) -> f64 {
        dem::dpd::DpdSystem::time(self)
    }
    fn step_count(&self) -> u64 {
        self.steps()
    }
    fn checkpoint_bytes(&self) -> Vec<u8> {
        dem::dpd::DpdSystem::checkpoint_bytes(self)
    }
    fn from_checkpoint_bytes(data: &[u8], path: &Path) -> Result<Self, dem::dpd::DpdError> {
        dem::dpd::DpdSystem::from_checkpoint_bytes(data, path)
    }
}
