//! The sea-basin choice of a model file (`[sea]`) and the coupling of the Saint-Venant channel
//! ([`crate::saint_venant`]) into `Plant::step`.
//!
//! `[sea] model = "two-volume"` (or no `[sea]` table) keeps the two control volumes of eqs
//! (2)-(5) and their RK4 step. `[sea] model = "saint-venant"` replaces them, inside the closed
//! loop, by the 1-D channel: the same weir (eq 5) and pumps act on its first cell, the same panel
//! orifice (eq 4) sits at `x = Ac / W`, the drive and sensors are unchanged, and a probe reads the
//! cell at its place ([`SaintVenantBasin::cell_of_volume`]: the sea probe the cell next to the
//! weir, the inlet probe the cell in front of the inlet). Optional keys: `cells` (total cell
//! count, split over the three sections by [`crate::saint_venant::split_cells`], default 16),
//! `manning_n_s_m13` (default 0.012) and `cfl` (default 0.5).
//!
//! Time stepping: `Plant::step` cuts `dt` into the plant's hydraulic sub-steps as for the two
//! volumes (the drive advances once per sub-step); each calls
//! [`SaintVenantBasin::step_coupled`], which sub-steps again as the gravity-wave CFL needs. The
//! pump flow is the rated flow times the state's pump factor, and zero while a source reservoir
//! is empty (the two-volume limiter's role; here applied per hydraulic sub-step). Nothing here
//! allocates after the state is built.

use crate::error::{ModelError, ModelErrorKind as K};
use crate::hydraulics::{ElementKind, Network};
use crate::saint_venant::{
    BasinFault, BoundaryVolumes, SaintVenantBasin, SaintVenantState, SeaModelError,
};

/// Default total cell count of `[sea] model = "saint-venant"`: the offline cross-check's 16
/// (docs/physics-cross-check.md).
pub(crate) const DEFAULT_CELLS: usize = 16;

/// What the model file asked for, kept to rebuild the channel when a parameter is scaled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SeaSpec {
    pub cells: usize,
    pub manning_n_s_m13: f64,
    pub cfl: f64,
}

/// The channel in use, with the spec it was built from (`Plant::sea_channel` builds it).
#[derive(Clone, Debug)]
pub(crate) struct Sea {
    pub spec: SeaSpec,
    pub basin: SaintVenantBasin,
}

/// The `ModelError` of a `[sea]` choice the plant cannot take.
pub(crate) fn not_buildable(
    origin: &str,
    line_col: Option<(usize, usize)>,
    e: &SeaModelError,
) -> ModelError {
    ModelError::new(
        K::InvalidValue,
        origin,
        line_col,
        "sea.model",
        "a plant the Saint-Venant channel fits (two volumes, one orifice from the weir's volume \
         to the other, one weir on it, pumps into it)",
        e.to_string(),
    )
}

/// One hydraulic sub-step of length `h_s` of the channel, the crest moving linearly from
/// `travel0_m` to `travel1_m`, with the plant's bookkeeping over its network `net`: levels per
/// volume (the probes' cells), reservoirs, element flows and transferred volumes. `Err` names
/// the fault.
#[allow(clippy::too_many_arguments)]
pub(crate) fn substep(
    net: &Network,
    basin: &SaintVenantBasin,
    cells: &mut SaintVenantState,
    level_m: &mut [f64],
    reservoir_m3: &mut [f64],
    transferred_m3: &mut [f64],
    flow_m3_s: &mut [f64],
    pump_flow_factor: f64,
    travel0_m: f64,
    travel1_m: f64,
    h_s: f64,
) -> Result<(), BasinFault> {
    let nv = net.volumes.len();
    let elements = &net.elements;
    // A pump does not draw from an empty reservoir.
    let dry = elements.iter().any(|e| {
        e.kind.is_pump()
            && reservoir_m3
                .get(e.src.wrapping_sub(nv))
                .is_some_and(|r| *r <= 0.0)
    });
    let pf = if dry { 0.0 } else { pump_flow_factor };
    // The crest moves from travel0_m to travel1_m over the sub-step, as for the two volumes.
    cells.travel_m = travel0_m;
    let v: BoundaryVolumes = basin.step_coupled(cells, travel1_m, h_s, pf)?;
    for (i, e) in elements.iter().enumerate() {
        let (q_m3_s, moved_m3) = match e.kind {
            ElementKind::Orifice { .. } => (v.last_orifice_m3_s, v.orifice_m3),
            ElementKind::Weir { .. } => (v.last_weir_m3_s, v.weir_m3),
            ElementKind::Pump { flow_m3_s } => (flow_m3_s * pf, flow_m3_s * pf * h_s),
            // from_network admits no other element into the channel
            _ => (0.0, 0.0),
        };
        if let Some(q) = flow_m3_s.get_mut(i) {
            *q = q_m3_s;
        }
        if let Some(c) = transferred_m3.get_mut(i) {
            *c += moved_m3;
        }
        if let Some(r) = reservoir_m3.get_mut(e.src.wrapping_sub(nv)) {
            *r = (*r - moved_m3).max(0.0);
        }
        if let Some(r) = reservoir_m3.get_mut(e.dst.wrapping_sub(nv)) {
            *r = (*r + moved_m3).max(0.0);
        }
    }
    for (v, h) in level_m.iter_mut().enumerate() {
        *h = cells.level_m[basin.cell_of_volume(v)];
    }
    Ok(())
}
