//! Drivers: code that changes the simulation while it runs (bond failure, re-formation,
//! hardening, rescans), called at defined phases of each step.
//!
//! [`Simulation::run_driven`] runs the phases of one step in this order:
//!
//! 1. queued formations and compaction from the last step are applied (bond indices
//!    change only here), and the critical time step is recomputed if stiffness or
//!    topology changed;
//! 2. forces: bonds, contacts, pair forces, many-body terms;
//! 3. [`Driver::after_forces`] with `&mut Simulation`: the bonds' new forces are
//!    there to test against their strengths; breaks and re-formations take effect at
//!    once (a bond broken here loads nobody in this step), formations are queued;
//! 4. the element pass: gather, damping, velocity, grips, positions;
//! 5. every [`Driver::period`] steps [`Driver::periodic`] with `&mut Simulation`
//!    (between steps: rescans, re-formation, any edit), and every
//!    [`super::sim::SimParams::compact_every`] steps the dead bonds are compacted away.
//!
//! Drivers run on one thread between the parallel passes, so a run in which bonds
//! break and form gives the same bits for any number of threads as long as the
//! driver's decisions depend only on the simulation's state.

use super::sim::Simulation;
use crate::error::Result;

/// A driver of a run.
pub trait Driver {
    /// Steps between two [`Driver::periodic`] calls (0: never).
    fn period(&self) -> u64 {
        0
    }

    /// Phase 3 of every step, after the forces.
    fn after_forces(&mut self, _sim: &mut Simulation) -> Result<()> {
        Ok(())
    }

    /// Phase 5, every [`Driver::period`] steps, between steps.
    fn periodic(&mut self, _sim: &mut Simulation) -> Result<()> {
        Ok(())
    }
}

/// The driver of [`Simulation::run_with`]: a read-only callback every `every` steps.
pub(crate) struct Every<F> {
    pub every: u64,
    pub f: F,
}

impl<F: FnMut(&Simulation) -> Result<()>> Driver for Every<F> {
    fn period(&self) -> u64 {
        self.every
    }

    fn periodic(&mut self, sim: &mut Simulation) -> Result<()> {
        (self.f)(sim)
    }
}
