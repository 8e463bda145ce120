#![forbid(unsafe_code)]
//! The residual of a control medium, shared by decomposition tracking and residual ratio
//! tracking: `μr = μt − μc` under its own majorant `μ̄r = max(μ̄ − μc, 0)` (docs/theory.md §3.5).

use super::setup::Setup;
use crate::media::majorant::PiecewiseConstant;

/// The residual majorant, with the control on each of its cells.
#[derive(Clone, Debug)]
pub struct Residual {
    /// `μ̄r = max(μ̄ − μc, 0)`, on the union of the majorant's and the control's cells.
    pub majorant: PiecewiseConstant,
    /// `μc` on each cell of `majorant`.
    pub control: Vec<f64>,
    /// `exp(−∫_0^L μc)`, the control's transmittance, where residual ratio tracking starts.
    pub control_transmittance: f64,
}

impl Residual {
    /// The residual of `setup`'s control under its majorant.
    pub fn new(setup: &Setup) -> Self {
        let majorant = setup.majorant.clamped_difference(&setup.control);
        let control = setup.control.on_edges(majorant.edges());
        Self {
            majorant,
            control,
            control_transmittance: (-setup.control_depth).exp(),
        }
    }

    /// A warning where the control exceeds the majorant, so that `μ̄r` was clamped to 0.
    pub fn clamped_warning(&self, setup: &Setup) -> Option<String> {
        let clamped = self
            .majorant
            .values()
            .iter()
            .zip(setup.majorant.on_edges(self.majorant.edges()))
            .zip(&self.control)
            .any(|((&residual, majorant), &control)| residual == 0.0 && majorant < control);
        clamped.then(|| {
            "the control exceeds the majorant in some cells: the residual majorant is clamped to \
             0 there"
                .to_owned()
        })
    }
}
