//! The flume's two control volumes (Rampazzo et al. 2019, CEP 83:165-175, eqs 2-5), written
//! afresh for the independent concealed suite, with the hidden hydraulic effects as extra terms
//! of the same mass balances, integrated with Heun's method (explicit trapezoid, 2nd order).
//!
//! What differs from the equations the diagnosis fits (`diagnosis::flume`), on purpose:
//! - the orifice law's regularisation at zero head ([`inlet_flow_m3_s`]: smooth, from a
//!   loss head `q sqrt(q^2 + q_l^2) / (2 g Af^2)`, instead of linear below the transition head);
//! - the integrator and step (Heun at [`HEUN_STEP_S`], against RK4 at 50 ms);
//! - each hidden effect's form: spill over an uneven rim (`(h - hs)^2.5`), Torricelli leaks
//!   (`sqrt(h)`), a centrifugal pump's square-root curve, Rehbock's head dependence of the weir
//!   coefficient, the inertance of the inlet's water column, basin modes in state-space form
//!   that also feed back on the weir and the inlet (see each function).
//!
//! Units: levels in m above the flume floor (the datum of every volume), flows in m^3/s.

use super::seiche::BasinMode;

pub use plant_emulator::hydraulics::G_M_S2;

/// The largest Heun step \[s\]; a hydraulic step of the closed loop is cut into equal steps no
/// longer than this.
pub const HEUN_STEP_S: f64 = 0.002;

/// The nominal constants of the two volumes (read from the model file, drift applied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlumeConstants {
    /// Sea control volume plan area Ac \[m^2\].
    pub sea_area_m2: f64,
    /// Lagoon plan area At \[m^2\].
    pub lagoon_area_m2: f64,
    /// Effective inlet area Af \[m^2\].
    pub inlet_area_m2: f64,
    /// Head \[m\] below which the inlet flow is no longer turbulent (sets the regularisation).
    pub laminar_head_m: f64,
    /// Weir crest width B \[m\].
    pub weir_width_m: f64,
    /// Poleni discharge coefficient Cq \[-\].
    pub discharge_coefficient: f64,
    /// Crest height at zero travel \[m\].
    pub crest_at_zero_m: f64,
    /// Rated pump flow Q0 \[m^3/s\].
    pub pump_flow_m3_s: f64,
}

/// A basin margin that is not level: its top rises linearly from `rim_m` at its low point with
/// `slope_m_per_m` along its length. Water above the low point spills over the wetted part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnevenRim {
    /// Height of the rim's low point above the floor \[m\].
    pub rim_m: f64,
    /// Rise of the rim per metre along it \[m/m\].
    pub slope_m_per_m: f64,
}

/// The hidden hydraulic effects (each at its null value by default: `None` or 0).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HydraulicEffects {
    /// Spill over the sea basin's margin.
    pub sea_spill: Option<UnevenRim>,
    /// Spill over the lagoon's margin.
    pub lagoon_spill: Option<UnevenRim>,
    /// Effective area of a leak in the sea basin's floor \[m^2\] (0 = none).
    pub sea_leak_m2: f64,
    /// Effective area of a leak in the lagoon's floor \[m^2\] (0 = none).
    pub lagoon_leak_m2: f64,
    /// Head margin of the pump at its rating point \[m\] (None = a constant-flow pump).
    pub pump_head_margin_m: Option<f64>,
    /// Rehbock's coefficient of the weir's head dependence \[-\] (0 = a constant Cq).
    pub rehbock: f64,
    /// Length of the inlet's accelerated water column \[m\] (0 = no inertia).
    pub inlet_column_m: f64,
    /// Seiche mode of the sea basin (forced by the weir discharge).
    pub sea_mode: Option<BasinMode>,
    /// Seiche mode of the lagoon (forced by the inlet exchange).
    pub lagoon_mode: Option<BasinMode>,
}

/// The operating point the effects are referred to (the pump's rating point, Rehbock's
/// normalisation): the run's initial level and the weir head and crest that pass `Q0` there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Sea level at the rating point \[m\].
    pub level_m: f64,
    /// Weir head there \[m\].
    pub head_m: f64,
    /// Crest height there \[m\].
    pub crest_m: f64,
}

impl Reference {
    /// The rating point at `level_m`: eq (5) inverted for the rated pump flow.
    pub fn at(c: &FlumeConstants, level_m: f64) -> Reference {
        let k = c.discharge_coefficient * c.weir_width_m * (2.0 * G_M_S2).sqrt();
        let head_m = (c.pump_flow_m3_s / k).powf(2.0 / 3.0);
        Reference {
            level_m,
            head_m,
            crest_m: level_m - head_m,
        }
    }
}

/// Hydraulic state: mean levels, the inlet flow (a state only with inertia) and the two
/// modes' `(a, v)` (see [`BasinMode`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Water {
    /// Mean sea level hc \[m\].
    pub sea_m: f64,
    /// Mean lagoon level hm \[m\].
    pub lagoon_m: f64,
    /// Inlet flow, sea to lagoon \[m^3/s\].
    pub inlet_m3_s: f64,
    /// Sea mode state `(a [m], v [m/s])`.
    pub sea_mode: [f64; 2],
    /// Lagoon mode state.
    pub lagoon_mode: [f64; 2],
}

impl Water {
    fn plus(&self, k: &Water, f: f64) -> Water {
        Water {
            sea_m: self.sea_m + f * k.sea_m,
            lagoon_m: self.lagoon_m + f * k.lagoon_m,
            inlet_m3_s: self.inlet_m3_s + f * k.inlet_m3_s,
            sea_mode: [
                self.sea_mode[0] + f * k.sea_mode[0],
                self.sea_mode[1] + f * k.sea_mode[1],
            ],
            lagoon_mode: [
                self.lagoon_mode[0] + f * k.lagoon_mode[0],
                self.lagoon_mode[1] + f * k.lagoon_mode[1],
            ],
        }
    }

    /// Whether every quantity is finite and both levels are positive.
    pub fn is_sane(&self) -> bool {
        let all = [
            self.sea_m,
            self.lagoon_m,
            self.inlet_m3_s,
            self.sea_mode[0],
            self.sea_mode[1],
            self.lagoon_mode[0],
            self.lagoon_mode[1],
        ];
        all.iter().all(|v| v.is_finite()) && self.sea_m > 0.0 && self.lagoon_m > 0.0
    }
}

/// Free overflow of a sharp-crested weir \[m^3/s\]: Poleni's form of eq (5),
/// `Q = Cq B sqrt(2 g) H^1.5` for a head `H = level - crest > 0` \[m\], 0 otherwise.
/// Valid for a free (aerated, unsubmerged) nappe with the head small against the weir height.
/// Source: Rampazzo et al. 2019 eq (5).
pub fn weir_flow_m3_s(cq: f64, width_m: f64, head_m: f64) -> f64 {
    if head_m > 0.0 {
        cq * width_m * (2.0 * G_M_S2).sqrt() * head_m.powf(1.5)
    } else {
        0.0
    }
}

/// Rehbock's head dependence of a sharp-crested weir's coefficient, normalised to 1 at the
/// rating point: `(1 + r H / P) / (1 + r H_ref / P_ref)`, with `H` the head and `P` the weir
/// height above the floor (the crest height, m). Rehbock (1929) gives
/// `Cd = 0.611 + 0.08 H / P`, i.e. `r = 0.08 / 0.611 = 0.13`; `r` is the hidden size here.
/// Valid for `H / P` below about 1 (fully contracted nappe, ventilated).
/// Source: Rehbock (1929), as quoted in Bos (1976) "Discharge measurement structures", 5.1.
pub fn rehbock_factor(r: f64, head_m: f64, crest_m: f64, at: &Reference) -> f64 {
    if r == 0.0 || crest_m <= 0.0 {
        return 1.0;
    }
    (1.0 + r * head_m.max(0.0) / crest_m) / (1.0 + r * at.head_m / at.crest_m)
}

/// Inlet exchange flow \[m^3/s\], sea to lagoon, for a level difference `dh_m` (sea minus lagoon):
/// the flow at which the orifice's loss head `q sqrt(q^2 + q_l^2) / (2 g Af^2)` equals `dh`,
/// `q_l = Af sqrt(2 g h_l)` the flow at the laminar transition head `h_l`. Solved in closed form:
/// `q^2 = (sqrt(q_l^4 + 4 D^2) - q_l^2) / 2`, `D = 2 g Af^2 dh`. Turbulent limit: eq (4),
/// `Af sqrt(2 g |dh|) sign(dh)`; at `|dh| << h_l` linear with the slope `Af sqrt(2 g / h_l)`.
/// Valid for any `dh`, `h_l > 0`. Source: Rampazzo et al. 2019 eq (4); the smooth quadratic
/// loss is a standard resistance law (Idelchik, "Handbook of hydraulic resistance", ch. 1).
pub fn inlet_flow_m3_s(c: &FlumeConstants, dh_m: f64) -> f64 {
    let ql = transition_flow_m3_s(c);
    let d = 2.0 * G_M_S2 * c.inlet_area_m2 * c.inlet_area_m2 * dh_m;
    let q2 = 0.5 * ((ql.powi(4) + 4.0 * d * d).sqrt() - ql * ql);
    q2.max(0.0).sqrt() * dh_m.signum()
}

fn transition_flow_m3_s(c: &FlumeConstants) -> f64 {
    c.inlet_area_m2 * (2.0 * G_M_S2 * c.laminar_head_m.max(0.0)).sqrt()
}

/// The inlet's loss head \[m\] at flow `q` \[m^3/s\]: the inverse of [`inlet_flow_m3_s`].
pub fn inlet_loss_head_m(c: &FlumeConstants, q_m3_s: f64) -> f64 {
    let ql = transition_flow_m3_s(c);
    q_m3_s * (q_m3_s * q_m3_s + ql * ql).sqrt() / (2.0 * G_M_S2 * c.inlet_area_m2 * c.inlet_area_m2)
}

/// Spill over an uneven rim \[m^3/s\] at level `level_m`: the rim's wetted part, where its top
/// `z(x) = rim + s x` is below the level, passes a critical-flow overflow per metre,
/// `q(x) = C sqrt(2 g) (h - z(x))^1.5`; integrated over `x`,
/// `Q = (2/5) C sqrt(2 g) (h - rim)^2.5 / s`. `C = 0.385` is the ideal broad-crested value
/// `(2/3)^1.5 / sqrt 2` (critical depth on a wall top). Valid while the wetted length
/// `(h - rim) / s` is shorter than the margin. Source: Henderson (1966) "Open channel flow",
/// 6.2 (broad-crested weir); the integration over a sloping crest is this module's.
pub fn rim_spill_m3_s(rim: &UnevenRim, level_m: f64) -> f64 {
    const C: f64 = 0.385;
    let over = level_m - rim.rim_m;
    if over > 0.0 && rim.slope_m_per_m > 0.0 {
        0.4 * C * (2.0 * G_M_S2).sqrt() * over.powf(2.5) / rim.slope_m_per_m
    } else {
        0.0
    }
}

/// A leak through the floor \[m^3/s\]: Torricelli's law `Q = a sqrt(2 g h)` with `a` the
/// effective area (contraction included, m^2) and `h` the level above the floor \[m\].
/// Valid for a small hole draining to free air (the return tank below the flume).
/// Source: Torricelli (1643); any hydraulics text.
pub fn floor_leak_m3_s(area_m2: f64, level_m: f64) -> f64 {
    area_m2 * (2.0 * G_M_S2 * level_m.max(0.0)).sqrt()
}

/// Pump delivery \[m^3/s\] against the sea level: a centrifugal pump `H_p = H_0 - r Q^2` lifting
/// from the return tank to the sea basin through a pipe with loss `k Q^2` delivers
/// `Q = Q0 sqrt(1 - (h - h_ref) / M)`, where `M` \[m\] is the head the pump has left at its
/// rating point (`H_0` minus the static lift at `h_ref`). `None`: a constant-flow pump (the
/// model file's). Valid for `h - h_ref < M`; flow 0 beyond (shut-off head reached).
/// Source: the affinity of a centrifugal pump's quadratic head curve, e.g. Karassik et al.
/// (2008) "Pump handbook", 2.3.
pub fn pump_flow_m3_s(q0: f64, margin_m: Option<f64>, level_m: f64, at: &Reference) -> f64 {
    match margin_m {
        Some(m) if m > 0.0 => q0 * (1.0 - (level_m - at.level_m) / m).max(0.0).sqrt(),
        _ => q0,
    }
}

/// The hydraulic network: constants, effects and the operating point they refer to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flume {
    /// Constants (drifted).
    pub c: FlumeConstants,
    /// Hidden effects.
    pub e: HydraulicEffects,
    /// Rating point.
    pub at: Reference,
}

impl Flume {
    fn weir_q(&self, w: &Water, crest_m: f64) -> f64 {
        let local = w.sea_m + self.e.sea_mode.map_or(0.0, |_| w.sea_mode[0]);
        let head = local - crest_m;
        let cq =
            self.c.discharge_coefficient * rehbock_factor(self.e.rehbock, head, crest_m, &self.at);
        weir_flow_m3_s(cq, self.c.weir_width_m, head)
    }

    /// The lagoon level at the inlet: the mean plus the lagoon mode's displacement there.
    fn lagoon_at_inlet_m(&self, w: &Water) -> f64 {
        w.lagoon_m + self.e.lagoon_mode.map_or(0.0, |_| w.lagoon_mode[0])
    }

    fn static_inlet_q(&self, w: &Water) -> f64 {
        inlet_flow_m3_s(&self.c, w.sea_m - self.lagoon_at_inlet_m(w))
    }

    /// Mass balances (eqs 2, 3) with every effect; the inlet flow is a state when the water
    /// column has inertia: `(L / (g Af)) dQ/dt = dh - loss(Q)` (momentum of a column of length
    /// L and area Af; Streeter & Wylie (1998) "Fluid mechanics", 12.1, rigid-column theory).
    fn rates(&self, w: &Water, crest_m: f64) -> Water {
        let (c, e) = (&self.c, &self.e);
        let qw = self.weir_q(w, crest_m);
        let (qf, dqf) = if e.inlet_column_m > 0.0 {
            let dh = w.sea_m - self.lagoon_at_inlet_m(w);
            let k = G_M_S2 * c.inlet_area_m2 / e.inlet_column_m;
            (w.inlet_m3_s, k * (dh - inlet_loss_head_m(c, w.inlet_m3_s)))
        } else {
            (self.static_inlet_q(w), 0.0)
        };
        let qin = pump_flow_m3_s(c.pump_flow_m3_s, e.pump_head_margin_m, w.sea_m, &self.at);
        let sea_out = qw
            + qf
            + e.sea_spill.map_or(0.0, |r| rim_spill_m3_s(&r, w.sea_m))
            + floor_leak_m3_s(e.sea_leak_m2, w.sea_m);
        let lagoon_out = e
            .lagoon_spill
            .map_or(0.0, |r| rim_spill_m3_s(&r, w.lagoon_m))
            + floor_leak_m3_s(e.lagoon_leak_m2, w.lagoon_m);
        Water {
            sea_m: (qin - sea_out) / c.sea_area_m2,
            lagoon_m: (qf - lagoon_out) / c.lagoon_area_m2,
            inlet_m3_s: dqf,
            sea_mode: e.sea_mode.map_or([0.0; 2], |m| m.rates(w.sea_mode, qw)),
            lagoon_mode: e
                .lagoon_mode
                .map_or([0.0; 2], |m| m.rates(w.lagoon_mode, qf)),
        }
    }

    /// One Heun step of `h_s` with the crest moving linearly from `crest0_m` to `crest1_m`:
    /// `k1 = f(x, c0)`, `k2 = f(x + h k1, c1)`, `x += h (k1 + k2) / 2`.
    pub fn heun_step(&self, w: &mut Water, crest0_m: f64, crest1_m: f64, h_s: f64) {
        let k1 = self.rates(w, crest0_m);
        let k2 = self.rates(&w.plus(&k1, h_s), crest1_m);
        *w = w.plus(&k1, 0.5 * h_s).plus(&k2, 0.5 * h_s);
    }

    /// Advance by `dt_s` in equal Heun steps no longer than [`HEUN_STEP_S`], the crest
    /// interpolated linearly from `crest0_m` to `crest1_m` across the interval; `each` sees the
    /// state after every step with the step's length.
    pub fn advance(
        &self,
        w: &mut Water,
        crest0_m: f64,
        crest1_m: f64,
        dt_s: f64,
        mut each: impl FnMut(&Water, f64),
    ) {
        let n = (dt_s / HEUN_STEP_S).ceil().max(1.0);
        let h = dt_s / n;
        let m = n as usize;
        for j in 0..m {
            let a = crest0_m + (crest1_m - crest0_m) * j as f64 / n;
            let b = crest0_m + (crest1_m - crest0_m) * (j + 1) as f64 / n;
            self.heun_step(w, a, b, h);
            each(w, h);
        }
    }

    /// The level each probe sees \[m\]: (inlet probe, sea probe), modes included with their
    /// probe factors.
    pub fn probe_levels_m(&self, w: &Water) -> (f64, f64) {
        let inlet = w.lagoon_m
            + self
                .e
                .lagoon_mode
                .map_or(0.0, |m| m.probe_factor * w.lagoon_mode[0]);
        let sea = w.sea_m
            + self
                .e
                .sea_mode
                .map_or(0.0, |m| m.probe_factor * w.sea_mode[0]);
        (inlet, sea)
    }

    /// The state at rest with the crest at `crest_m`: the lagoon's losses fed through the inlet,
    /// the sea balancing pump, weir, inlet and its own losses (bisection on the lagoon level),
    /// both modes at rest.
    pub fn at_rest(&self, crest_m: f64) -> Water {
        let sea_of = |lagoon: f64| {
            let losses = self
                .e
                .lagoon_spill
                .map_or(0.0, |r| rim_spill_m3_s(&r, lagoon))
                + floor_leak_m3_s(self.e.lagoon_leak_m2, lagoon);
            (lagoon + inlet_loss_head_m(&self.c, losses), losses)
        };
        let state = |lagoon: f64| {
            let (sea, qf) = sea_of(lagoon);
            Water {
                sea_m: sea,
                lagoon_m: lagoon,
                inlet_m3_s: qf,
                sea_mode: [0.0; 2],
                lagoon_mode: [0.0; 2],
            }
        };
        let (mut lo, mut hi) = (crest_m.max(1e-3), crest_m.max(1e-3) + 0.3);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.rates(&state(mid), crest_m).sea_m > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let mut w = state(0.5 * (lo + hi));
        let qw = self.weir_q(&w, crest_m);
        if let Some(m) = self.e.sea_mode {
            w.sea_mode = m.at_rest(qw);
        }
        if let Some(m) = self.e.lagoon_mode {
            w.lagoon_mode = m.at_rest(w.inlet_m3_s);
        }
        w
    }
}
