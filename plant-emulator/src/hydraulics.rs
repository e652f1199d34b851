//! Hydraulic network: control volumes, boundary reservoirs and drains, and the flow elements that
//! connect them (orifice/exchange, sharp-crested weir with a moving crest, gates, constant-flow
//! and voltage-driven pumps, the input's inflow, leaks; their laws in src/components.rs),
//! integrated with fixed-step RK4 and a positivity-preserving flux limiter.
//!
//! Source: Rampazzo et al. 2019, CEP 83:165-175, eqs (2)-(5). Eqs (2) and (3) are the mass balance
//! of each volume, `A dh/dt = sum(Q_in) - sum(Q_out)`; the network generalises them to any number
//! of volumes and elements. The reservoir (the return tank) is an explicit node, so the water the
//! pump draws and the weir spills is accounted for and the total volume is conserved.

use crate::components::{
    gate_flow_m3_s, leak_flow_m3_s, AreaTable, FlowCurve, GateKind, OrificeTerms, RimOverflow,
};
pub use crate::components::{orifice_flow_m3_s, weir_crest_for_flow_m, weir_flow_m3_s, G_M_S2};

/// A control volume (level in m above its floor, the floor `floor_m` above the common datum of
/// drains and reservoirs): prismatic (`area_m2`) or with a plan area that varies with level
/// (`table`, src/components.rs).
#[derive(Clone, Debug)]
pub(crate) struct VolumeP {
    pub name: String,
    /// Elevation of the floor above the datum, m (0: the flume's volumes, on one floor).
    pub floor_m: f64,
    /// Plan area (m^2); with a table, the area at level 0.
    pub area_m2: f64,
    pub max_level_m: f64,
    pub initial_level_m: f64,
    /// Plan area against level, when it varies.
    pub table: Option<AreaTable>,
    /// Overflow over the rim, when the model has one.
    pub overflow: Option<RimOverflow>,
}

impl VolumeP {
    /// Stored volume at level `h_m` (m^3): `A h` prismatic, the table's integral otherwise.
    #[inline]
    pub fn storage_m3(&self, h_m: f64) -> f64 {
        match &self.table {
            None => self.area_m2 * h_m,
            Some(t) => t.volume_m3(h_m),
        }
    }
    /// The level after `dv_m3` of net inflow from level `h_m`: `h + dv / A` prismatic (the
    /// mass balance of eqs 2-3), `V^-1(V(h) + dv)` with a table (exact for its areas).
    #[inline]
    pub fn advance(&self, h_m: f64, dv_m3: f64) -> f64 {
        match &self.table {
            None => h_m + dv_m3 / self.area_m2,
            Some(t) => t.level_m(t.volume_m3(h_m) + dv_m3),
        }
    }
}

/// A boundary tank with a stored volume but no level dynamics of interest.
#[derive(Clone, Debug)]
pub(crate) struct ReservoirP {
    pub name: String,
    pub volume_m3: f64,
}

/// What an element is. Node indices: `0..n_volumes` are volumes, then reservoirs, then drains.
#[derive(Clone, Debug)]
pub(crate) enum ElementKind {
    Orifice {
        area_m2: f64,
        laminar_head_m: f64,
        terms: OrificeTerms,
    },
    /// The flume's weir, its crest moved by the drive.
    Weir {
        width_m: f64,
        discharge_coefficient: f64,
        crest_at_zero_m: f64,
    },
    /// A gate of fixed height (src/components.rs).
    Gate {
        kind: GateKind,
        width_m: f64,
        discharge_coefficient: f64,
        height_m: f64,
    },
    /// A constant-flow pump.
    Pump { flow_m3_s: f64 },
    /// A pump whose flow follows the rig's input voltage.
    VoltPump { curve: FlowCurve },
    /// The rig's input is this element's flow (m^3/s).
    Inflow,
    /// A linear leak.
    Leak { conductance_m2_s: f64 },
}

impl ElementKind {
    /// Whether the element is a pump (the pump-trip fault scales it).
    pub fn is_pump(&self) -> bool {
        matches!(
            self,
            ElementKind::Pump { .. } | ElementKind::VoltPump { .. }
        )
    }
}

#[derive(Clone, Debug)]
pub(crate) struct Element {
    pub name: String,
    pub src: usize,
    pub dst: usize,
    pub kind: ElementKind,
}

#[derive(Clone, Debug)]
pub(crate) struct Network {
    pub volumes: Vec<VolumeP>,
    pub reservoirs: Vec<ReservoirP>,
    pub elements: Vec<Element>,
}

/// Pre-allocated work space of one RK4 step.
#[derive(Clone, Debug)]
pub(crate) struct Scratch {
    k: [Vec<f64>; 4],
    stage_level_m: Vec<f64>,
    net_m3_s: Vec<f64>,
    /// Factor on every pump's rated flow (1 nominal, 0 tripped), set through
    /// `PlantState::set_pump_flow_factor`.
    pub pump_flow_factor: f64,
    /// The rig's input held over the step, in its own unit (V for a voltage, m^3/s for a
    /// flow; 0 for a rig whose input is the drive or that has none).
    pub input: f64,
}

impl Scratch {
    pub fn new(net: &Network) -> Self {
        let ne = net.elements.len();
        let nn = net.volumes.len() + net.reservoirs.len();
        Scratch {
            k: [vec![0.0; ne], vec![0.0; ne], vec![0.0; ne], vec![0.0; ne]],
            stage_level_m: vec![0.0; net.volumes.len()],
            net_m3_s: vec![0.0; nn],
            pump_flow_factor: 1.0,
            input: 0.0,
        }
    }
}

/// Zero a node-sized slice: a loop for the few nodes a rig has (a `memset` call costs more).
#[inline(always)]
fn zero(x: &mut [f64]) {
    if x.len() <= 4 {
        for i in 0..x.len().min(4) {
            if let Some(v) = x.get_mut(i) {
                *v = 0.0;
            }
        }
    } else {
        x.fill(0.0);
    }
}

/// Level of node `n` (reservoirs and drains have none: 0).
#[inline]
fn level_of(levels_m: &[f64], n: usize) -> f64 {
    levels_m.get(n).map_or(0.0, |h| h.max(0.0))
}

impl Network {
    /// Flow of every element (m^3/s, positive src -> dst) at the given levels, crest travel
    /// and input. Crest height of a weir = `crest_at_zero_m + travel_m`. Levels are read clamped
    /// at 0; a pump does not draw from an empty volume.
    pub fn flows(&self, levels_m: &[f64], travel_m: f64, input: f64, out: &mut [f64]) {
        for (e, q) in self.elements.iter().zip(out.iter_mut()) {
            *q = self.flow(e, levels_m, travel_m, input);
        }
    }

    /// Elevation of node `n`'s floor above the datum (0 for reservoirs, drains, the outside).
    #[inline]
    fn floor_of(&self, n: usize) -> f64 {
        self.volumes.get(n).map_or(0.0, |v| v.floor_m)
    }

    /// The head across an element that sits at the floor of its `from` volume, m: the upstream
    /// surface less the downstream surface or the element's own elevation, whichever is
    /// higher, `(z_s + h_s) - max(z_d + h_d, z_s)`: a free discharge (`h_s`) when the
    /// downstream water is below the outlet (a tank above another, the Cascaded Tanks' upper
    /// outlet), the submerged head `h_s - h_d` on one floor (eq 4). Negative: flow back.
    #[inline]
    fn head_m(&self, e: &Element, levels_m: &[f64]) -> f64 {
        let (hs, hd) = (level_of(levels_m, e.src), level_of(levels_m, e.dst));
        let (zs, zd) = (self.floor_of(e.src), self.floor_of(e.dst));
        if zs == 0.0 && zd == 0.0 {
            return hs - hd;
        }
        (zs + hs) - (zd + hd).max(zs)
    }

    /// Flow of one element, see [`Network::flows`]. Inlined into the stage loops, so the
    /// square roots of one stage's elements overlap.
    #[inline(always)]
    pub fn flow(&self, e: &Element, levels_m: &[f64], travel_m: f64, input: f64) -> f64 {
        match &e.kind {
            ElementKind::Orifice {
                area_m2,
                laminar_head_m,
                terms,
            } => {
                let dh = self.head_m(e, levels_m);
                let q = orifice_flow_m3_s(*area_m2, dh, *laminar_head_m);
                if terms.is_plain() {
                    q
                } else {
                    terms.apply(q, dh, *laminar_head_m)
                }
            }
            ElementKind::Weir {
                width_m,
                discharge_coefficient,
                crest_at_zero_m,
            } => weir_flow_m3_s(
                *discharge_coefficient,
                *width_m,
                level_of(levels_m, e.src),
                crest_at_zero_m + travel_m,
            ),
            ElementKind::Gate {
                kind,
                width_m,
                discharge_coefficient,
                height_m,
            } => {
                let hs = level_of(levels_m, e.src);
                gate_flow_m3_s(
                    *kind,
                    *width_m,
                    *discharge_coefficient,
                    *height_m,
                    hs,
                    hs - self.head_m(e, levels_m),
                )
            }
            ElementKind::Pump { flow_m3_s } => match levels_m.get(e.src) {
                Some(h) if *h <= 0.0 => 0.0,
                _ => *flow_m3_s,
            },
            ElementKind::VoltPump { curve } => match levels_m.get(e.src) {
                Some(h) if *h <= 0.0 => 0.0,
                _ => curve.flow_m3_s(input),
            },
            ElementKind::Inflow => match levels_m.get(e.src) {
                Some(h) if *h <= 0.0 => 0.0,
                _ => input.max(0.0),
            },
            ElementKind::Leak { conductance_m2_s } => {
                leak_flow_m3_s(*conductance_m2_s, self.head_m(e, levels_m))
            }
        }
    }

    /// [`Network::flows`] into `q`, each pump's times `factor`, and the net inflow of every node
    /// into `net`: the arithmetic of `flows`, `scale_pumps` and `net_inflow` in one pass over
    /// the elements (the same operations in the same order, so the same bits).
    #[inline]
    fn flows_and_net(
        &self,
        levels_m: &[f64],
        travel_m: f64,
        input: f64,
        factor: f64,
        q: &mut [f64],
        net: &mut [f64],
    ) {
        zero(net);
        for (e, qe) in self.elements.iter().zip(q.iter_mut()) {
            let mut v = self.flow(e, levels_m, travel_m, input);
            if factor != 1.0 && e.kind.is_pump() {
                v *= factor;
            }
            *qe = v;
            if let Some(s) = net.get_mut(e.src) {
                *s -= v;
            }
            if let Some(d) = net.get_mut(e.dst) {
                *d += v;
            }
        }
    }

    /// Multiplies every pump's flow in `q` by `factor` (a pump trip: 0; nominal: 1, a no-op).
    #[inline]
    fn scale_pumps(&self, q: &mut [f64], factor: f64) {
        if factor == 1.0 {
            return;
        }
        for (e, qe) in self.elements.iter().zip(q.iter_mut()) {
            if e.kind.is_pump() {
                *qe *= factor;
            }
        }
    }

    /// Net inflow of every node (m^3/s) for element flows `q`.
    fn net_inflow(&self, q: &[f64], net: &mut [f64]) {
        zero(net);
        for (e, &qe) in self.elements.iter().zip(q) {
            if let Some(s) = net.get_mut(e.src) {
                *s -= qe;
            }
            if let Some(d) = net.get_mut(e.dst) {
                *d += qe;
            }
        }
    }

    /// Stage levels `base + a * net / A`.
    fn stage(&self, base: &[f64], a_s: f64, net: &[f64], out: &mut [f64]) {
        for (((o, b), v), n) in out.iter_mut().zip(base).zip(&self.volumes).zip(net) {
            *o = v.advance(*b, a_s * n);
        }
    }

    /// One classical RK4 step of length `h_s` with the crest travel moving linearly from
    /// `travel0_m` to `travel1_m` over the step (the drive is advanced first, see `plant`).
    ///
    /// The update is written on element fluxes (`qbar = (k1 + 2 k2 + 2 k3 + k4) / 6`), which is
    /// exactly RK4 for the levels and lets the step be limited per element: if a node would go
    /// below zero storage, its outgoing fluxes are scaled so it empties exactly (repeated over the
    /// nodes until none is negative). Volume moves only along elements, so the total (volumes +
    /// reservoirs) is conserved to rounding, and no level ever goes negative.
    #[allow(clippy::too_many_arguments)]
    pub fn rk4_step(
        &self,
        levels_m: &mut [f64],
        reservoirs_m3: &mut [f64],
        cumulative_m3: &mut [f64],
        flows_m3_s: &mut [f64],
        s: &mut Scratch,
        travel0_m: f64,
        travel1_m: f64,
        h_s: f64,
    ) {
        let mid = 0.5 * (travel0_m + travel1_m);
        let pf = s.pump_flow_factor;
        let u = s.input;
        let [k1, k2, k3, k4] = &mut s.k;
        let net = &mut s.net_m3_s;
        self.flows_and_net(levels_m, travel0_m, u, pf, k1, net);
        self.stage(levels_m, 0.5 * h_s, net, &mut s.stage_level_m);
        self.flows_and_net(&s.stage_level_m, mid, u, pf, k2, net);
        self.stage(levels_m, 0.5 * h_s, net, &mut s.stage_level_m);
        self.flows_and_net(&s.stage_level_m, mid, u, pf, k3, net);
        self.stage(levels_m, h_s, net, &mut s.stage_level_m);
        self.flows(&s.stage_level_m, travel1_m, u, k4);
        self.scale_pumps(k4, pf);
        for ((((q, a), b), c), d) in flows_m3_s
            .iter_mut()
            .zip(&*k1)
            .zip(&*k2)
            .zip(&*k3)
            .zip(&*k4)
        {
            *q = (a + 2.0 * b + 2.0 * c + d) / 6.0;
        }
        if !self.limit(levels_m, reservoirs_m3, flows_m3_s, &mut s.net_m3_s, h_s) {
            self.net_inflow(flows_m3_s, &mut s.net_m3_s);
        }
        let nv = self.volumes.len();
        for ((h, v), n) in levels_m.iter_mut().zip(&self.volumes).zip(&s.net_m3_s) {
            *h = v.advance(*h, h_s * n).max(0.0);
        }
        for (r, n) in reservoirs_m3.iter_mut().zip(s.net_m3_s.iter().skip(nv)) {
            *r = (*r + h_s * n).max(0.0);
        }
        for (c, q) in cumulative_m3.iter_mut().zip(flows_m3_s.iter()) {
            *c += h_s * q;
        }
        self.spill(levels_m, reservoirs_m3);
    }

    /// Every volume above its rim spills the excess at once (src/components.rs,
    /// [`RimOverflow`]); a volume that catches a share may spill in turn (volumes in model
    /// order, each once per sub-step).
    fn spill(&self, levels_m: &mut [f64], reservoirs_m3: &mut [f64]) {
        let nv = self.volumes.len();
        for i in 0..nv {
            let Some(o) = self.volumes[i].overflow else {
                continue;
            };
            let h = levels_m[i];
            if h <= o.level_m {
                continue;
            }
            let v = &self.volumes[i];
            let excess_m3 = v.storage_m3(h) - v.storage_m3(o.level_m);
            levels_m[i] = o.level_m;
            let caught_m3 = o.fraction * excess_m3;
            match o.to {
                Some(j) if j < nv => levels_m[j] = self.volumes[j].advance(levels_m[j], caught_m3),
                Some(j) => {
                    if let Some(r) = reservoirs_m3.get_mut(j - nv) {
                        *r += caught_m3;
                    }
                }
                None => {}
            }
        }
    }

    fn storage_m3(&self, levels_m: &[f64], reservoirs_m3: &[f64], n: usize) -> f64 {
        match (self.volumes.get(n), levels_m.get(n)) {
            (Some(v), Some(h)) => v.storage_m3(*h),
            _ => reservoirs_m3
                .get(n.wrapping_sub(self.volumes.len()))
                .copied()
                .unwrap_or(0.0),
        }
    }

    /// Scales the outgoing fluxes `q` of every node that would go below zero storage (module
    /// doc), pass after pass until none would. Returns whether `net` holds the net inflow of
    /// the final `q` (it does when a pass changed nothing; the caller recomputes it otherwise).
    fn limit(
        &self,
        levels_m: &[f64],
        reservoirs_m3: &[f64],
        q: &mut [f64],
        net: &mut [f64],
        h_s: f64,
    ) -> bool {
        let nn = self.volumes.len() + self.reservoirs.len();
        if nn == 0 {
            return false;
        }
        for _pass in 0..nn {
            self.net_inflow(q, net);
            let mut any = false;
            for n in 0..nn {
                let stored = self.storage_m3(levels_m, reservoirs_m3, n);
                let change = h_s * net.get(n).copied().unwrap_or(0.0);
                if stored + change >= 0.0 {
                    continue;
                }
                any = true;
                let mut out = 0.0;
                for (e, &qe) in self.elements.iter().zip(q.iter()) {
                    if (e.src == n && qe > 0.0) || (e.dst == n && qe < 0.0) {
                        out += h_s * qe.abs();
                    }
                }
                if out <= 0.0 {
                    continue;
                }
                let inflow = change + out;
                let factor = ((stored + inflow) / out).clamp(0.0, 1.0);
                for (e, qe) in self.elements.iter().zip(q.iter_mut()) {
                    if (e.src == n && *qe > 0.0) || (e.dst == n && *qe < 0.0) {
                        *qe *= factor;
                    }
                }
            }
            if !any {
                return true;
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orifice_is_continuous_at_the_laminar_transition() {
        let hl = 1e-5;
        let below = orifice_flow_m3_s(0.05, hl * (1.0 - 1e-12), hl);
        let above = orifice_flow_m3_s(0.05, hl * (1.0 + 1e-12), hl);
        assert!((below - above).abs() < 1e-12 * above.abs().max(1e-12) * 10.0);
        assert_eq!(orifice_flow_m3_s(0.05, 0.0, hl), 0.0);
        assert!(orifice_flow_m3_s(0.05, -0.01, hl) < 0.0);
    }

    #[test]
    fn weir_inversion_round_trips() {
        let hp = weir_crest_for_flow_m(0.42, 0.5, 0.335, 0.006);
        let q = weir_flow_m3_s(0.42, 0.5, 0.335, hp);
        assert!((q - 0.006).abs() < 1e-15);
        assert!((0.335 - hp - 0.0347).abs() < 5e-4, "head {}", 0.335 - hp);
    }
}
