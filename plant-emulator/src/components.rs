//! The flow laws and the components' physics: the flume's orifice exchange (eq 4) and weir
//! (eq 5), and what a rig other than the flume needs (issue 15): a volume whose plan area varies
//! with level, the Torricelli orifice's optional terms (a laminar part, a discharge coefficient
//! varying with head), undershot and overshot gates, a pump driven by a voltage through a flow
//! curve, a linear leak, and the overflow over a volume's rim. Each function states its
//! equation, units, validity and source; the network (src/hydraulics.rs) calls them and
//! re-exports the flume's laws.

/// Standard gravity, m/s^2.
pub const G_M_S2: f64 = 9.80665;

/// Signed exchange flow through an orifice, m^3/s, positive from the `from` to the `to` volume.
///
/// Equation: Rampazzo et al. 2019 eq (4), `Qf = Af sqrt(2 g |dh|) sign(dh)`, `dh = h_from - h_to`
/// (m), `Af` the effective area (m^2). Regularised as a Simscape-style laminar/turbulent
/// transition: for `|dh| < laminar_head_m` the flow is linear in `dh`,
/// `Qf = Af sqrt(2 g) dh / sqrt(laminar_head_m)`, which equals the turbulent law at
/// `|dh| = laminar_head_m` (continuous), so the slope at `dh = 0` is finite and RK4 does not
/// chatter around level equality. Valid for `laminar_head_m > 0`; a non-positive transition head
/// falls back to the pure square root.
#[inline]
pub fn orifice_flow_m3_s(area_m2: f64, head_m: f64, laminar_head_m: f64) -> f64 {
    let k = area_m2 * (2.0 * G_M_S2).sqrt();
    let a = head_m.abs();
    if a < laminar_head_m {
        k * head_m / laminar_head_m.sqrt()
    } else {
        k * a.sqrt() * head_m.signum()
    }
}

/// Overflow of a sharp-crested weir, m^3/s.
///
/// Equation: Rampazzo et al. 2019 eq (5), the Poleni form `Qsf = Cq B sqrt(2 g) (h - hp)^(3/2)`
/// for `h > hp`, zero otherwise; `h` the upstream level (m), `hp` the crest height (m), `B` the
/// crest width (m), `Cq` the dimensionless discharge coefficient (0.42 is the textbook
/// Poleni/Rehbock value for a sharp crest with small head over a tall weir). Valid for free
/// (unsubmerged) overflow with head small against the weir height; monotone non-decreasing in
/// `h`, with a continuous first derivative at `h = hp`.
#[inline]
pub fn weir_flow_m3_s(discharge_coefficient: f64, width_m: f64, level_m: f64, crest_m: f64) -> f64 {
    let head_m = level_m - crest_m;
    if head_m > 0.0 {
        discharge_coefficient * width_m * (2.0 * G_M_S2).sqrt() * head_m * head_m.sqrt()
    } else {
        0.0
    }
}

/// Crest height that lets a weir pass `flow_m3_s` with the upstream level at `level_m`: eq (5)
/// inverted, `hp = h - (Q / (Cq B sqrt(2 g)))^(2/3)`.
pub fn weir_crest_for_flow_m(
    discharge_coefficient: f64,
    width_m: f64,
    level_m: f64,
    flow_m3_s: f64,
) -> f64 {
    let k = discharge_coefficient * width_m * (2.0 * G_M_S2).sqrt();
    level_m - (flow_m3_s / k).powf(2.0 / 3.0)
}

/// Plan area against level: points `(level_m, area_m2)` joined linearly, the last area held
/// above the last point. `volume_m3[i]` is the storage up to `level_m[i]`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct AreaTable {
    pub level_m: Vec<f64>,
    pub area_m2: Vec<f64>,
    volume_m3: Vec<f64>,
}

impl AreaTable {
    /// A table from points whose levels start at 0 and increase strictly, with positive areas
    /// (checked by the model loader, src/build.rs).
    pub(crate) fn new(points: &[[f64; 2]]) -> AreaTable {
        let level_m: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let area_m2: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let mut volume_m3 = vec![0.0; points.len()];
        for i in 1..points.len() {
            let dh = level_m[i] - level_m[i - 1];
            volume_m3[i] = volume_m3[i - 1] + 0.5 * dh * (area_m2[i] + area_m2[i - 1]);
        }
        AreaTable {
            level_m,
            area_m2,
            volume_m3,
        }
    }

    /// The same table with every area times `factor`.
    pub(crate) fn scaled(&self, factor: f64) -> AreaTable {
        let pts: Vec<[f64; 2]> = self
            .level_m
            .iter()
            .zip(&self.area_m2)
            .map(|(h, a)| [*h, a * factor])
            .collect();
        AreaTable::new(&pts)
    }

    /// Stored volume up to level `h_m` (m^3): `V(h) = integral_0^h A(z) dz`, exact for the
    /// piecewise-linear area (trapezoids); `h <= 0` stores nothing.
    pub(crate) fn volume_m3(&self, h_m: f64) -> f64 {
        if h_m <= 0.0 {
            return 0.0;
        }
        let i = self.segment_of_level(h_m);
        let dh = h_m - self.level_m[i];
        self.volume_m3[i] + dh * (self.area_m2[i] + 0.5 * self.slope(i) * dh)
    }

    /// The level that stores `v_m3` (inverse of [`AreaTable::volume_m3`]); 0 for `v <= 0`.
    /// Within a segment `A(z) = a + s (z - z_i)`, so `dv = a dh + s dh^2 / 2`, solved in the
    /// cancellation-free form `dh = 2 dv / (a + sqrt(a^2 + 2 s dv))`.
    pub(crate) fn level_m(&self, v_m3: f64) -> f64 {
        if v_m3 <= 0.0 {
            return 0.0;
        }
        let i = self.volume_m3.iter().rposition(|&v| v <= v_m3).unwrap_or(0);
        let dv = v_m3 - self.volume_m3[i];
        let (a, s) = (self.area_m2[i], self.slope(i));
        let disc = (a * a + 2.0 * s * dv).max(0.0);
        self.level_m[i] + 2.0 * dv / (a + disc.sqrt())
    }

    fn segment_of_level(&self, h_m: f64) -> usize {
        self.level_m.iter().rposition(|&z| z <= h_m).unwrap_or(0)
    }

    /// dA/dh of the segment starting at point `i` (0 above the last point).
    fn slope(&self, i: usize) -> f64 {
        match (self.level_m.get(i + 1), self.area_m2.get(i + 1)) {
            (Some(z1), Some(a1)) => (a1 - self.area_m2[i]) / (z1 - self.level_m[i]),
            _ => 0.0,
        }
    }
}

/// The Torricelli orifice's optional terms, at their null values by default (the flume's
/// exchange orifice, eq 4, uses none of them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct OrificeTerms {
    /// Cd, dimensionless: the effective area is `Cd area_m2` (default 1: `area_m2` is already
    /// the effective area, as in eq 4).
    pub discharge_coefficient: f64,
    /// k_lin, m^2/s: a laminar part `k_lin dh` added to the turbulent flow (default 0).
    pub laminar_m2_s: f64,
    /// beta, dimensionless: Cd varies with head as `(|dh| / h_ref)^beta` (default 0).
    pub head_exponent: f64,
    /// h_ref, m: the head at which Cd has its nominal value (default 0.1 m).
    pub reference_head_m: f64,
}

impl Default for OrificeTerms {
    fn default() -> Self {
        OrificeTerms {
            discharge_coefficient: 1.0,
            laminar_m2_s: 0.0,
            head_exponent: 0.0,
            reference_head_m: 0.1,
        }
    }
}

impl OrificeTerms {
    /// The orifice's flow (m^3/s, positive from `from` to `to`) given the regularised turbulent
    /// flow `q_turb` of eq 4 at head `dh_m` (its laminar transition head `hl_m`):
    /// `Q = Cd q_turb (max(|dh|, hl) / h_ref)^beta + k_lin dh`.
    ///
    /// Equation: Torricelli's law with a discharge coefficient (`Q = Cd a sqrt(2 g dh)`, the
    /// textbook orifice equation), a Cd that follows a power of
    /// the head (an empirical fit, valid over the range of heads it was fitted on), and a
    /// laminar (Hagen-Poiseuille-like, linear in head) part for small openings and low heads.
    /// Units: heads m, k_lin m^2/s, flows m^3/s. Valid for heads of a few mm and more; at null
    /// values it returns `q_turb` unchanged (to the bit).
    #[inline]
    pub(crate) fn apply(&self, q_turb: f64, dh_m: f64, hl_m: f64) -> f64 {
        let mut q = q_turb;
        if self.discharge_coefficient != 1.0 {
            q *= self.discharge_coefficient;
        }
        if self.head_exponent != 0.0 {
            q *= (dh_m.abs().max(hl_m) / self.reference_head_m).powf(self.head_exponent);
        }
        if self.laminar_m2_s != 0.0 {
            q += self.laminar_m2_s * dh_m;
        }
        q
    }

    /// Whether every term is at its null value (the orifice is eq 4 exactly).
    pub(crate) fn is_plain(&self) -> bool {
        *self == OrificeTerms::default()
    }
}

/// Which gate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum GateKind {
    /// Water flows under the gate's lip (a sluice gate); its height is the opening.
    Undershot,
    /// Water flows over the gate's top (a sharp-crested weir of fixed crest); its height is the
    /// crest above the upstream volume's floor.
    Overshot,
}

/// Flow through a gate, m^3/s, from the upstream volume (level `h_up_m`) to the downstream node
/// (level `h_down_m`, 0 for a drain or reservoir).
///
/// Undershot (sluice gate, opening `a = height_m`): `Q = Cd b min(a, h_up) sqrt(2 g (h_up -
/// h_tail))`, `h_tail = max(h_down, 0)`, 0 when `h_up <= h_tail`: the standard sluice-gate
/// equation with the free-flow head `h_up` (tail below the contracted jet) and the submerged
/// head `h_up - h_down` (e.g. Henderson 1966, Open Channel Flow; Chow 1959, Open-Channel
/// Hydraulics). `min(a, h_up)` keeps the flow continuous when the water falls below the lip,
/// where the gate stops acting (a crude free-surface limit: valid for `h_up > a`).
/// Overshot (crest `p = height_m`): the Poleni form of eq 5, `Q = Cd b sqrt(2 g) (h_up -
/// p)^(3/2)`, free overflow (valid while `h_down < p`). Units: m, m^3/s; Cd dimensionless,
/// typically 0.6 (undershot) and 0.42 (overshot).
#[inline]
pub(crate) fn gate_flow_m3_s(
    kind: GateKind,
    width_m: f64,
    discharge_coefficient: f64,
    height_m: f64,
    h_up_m: f64,
    h_down_m: f64,
) -> f64 {
    match kind {
        GateKind::Undershot => {
            let head = h_up_m - h_down_m.max(0.0);
            if head <= 0.0 {
                return 0.0;
            }
            let a = height_m.min(h_up_m.max(0.0));
            discharge_coefficient * width_m * a * (2.0 * G_M_S2 * head).sqrt()
        }
        GateKind::Overshot => {
            crate::hydraulics::weir_flow_m3_s(discharge_coefficient, width_m, h_up_m, height_m)
        }
    }
}

/// How a voltage-driven pump's flow follows its input.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum FlowCurve {
    /// `Q = k max(u, 0)`, k in m^3/s per V.
    Linear { m3_s_per_v: f64 },
    /// Points `(u_v, q_m3_s)` joined linearly, held beyond the ends (a measured pump curve).
    Table { u_v: Vec<f64>, q_m3_s: Vec<f64> },
}

impl FlowCurve {
    /// Pump flow at input voltage `u_v` (m^3/s, >= 0).
    ///
    /// Equation: a static pump characteristic at the rig's operating head: flow against drive
    /// voltage, linear (`Q = k u`, the Cascaded Tanks benchmark's pump, Schoukens et al. 2016)
    /// or tabulated from a calibration. Valid while the head the pump works against changes
    /// little (no head dependence; the diagnosis's pump-curve effect adds one).
    #[inline]
    pub(crate) fn flow_m3_s(&self, u_v: f64) -> f64 {
        match self {
            FlowCurve::Linear { m3_s_per_v } => m3_s_per_v * u_v.max(0.0),
            FlowCurve::Table {
                u_v: xs,
                q_m3_s: ys,
            } => interpolate(xs, ys, u_v).max(0.0),
        }
    }
}

/// Piecewise-linear interpolation of `(xs, ys)` at `x`, held beyond the ends (`xs` increasing).
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let (Some(&x0), Some(&xn)) = (xs.first(), xs.last()) else {
        return 0.0;
    };
    if x <= x0 {
        return ys[0];
    }
    if x >= xn {
        return ys[ys.len() - 1];
    }
    let i = xs.iter().rposition(|&v| v <= x).unwrap_or(0);
    let f = (x - xs[i]) / (xs[i + 1] - xs[i]);
    ys[i] + f * (ys[i + 1] - ys[i])
}

/// Linear leak between two nodes, m^3/s: `Q = k (h_from - h_to)`, k in m^2/s (a seep through a
/// seal or a porous wall, laminar: Darcy's law lumped into one conductance). Valid for small
/// flows; negative heads flow back.
#[inline]
pub(crate) fn leak_flow_m3_s(conductance_m2_s: f64, dh_m: f64) -> f64 {
    conductance_m2_s * dh_m
}

/// The overflow over a volume's rim: above `level_m` the excess leaves the volume at once,
/// `fraction` of it into node `to` (`None`: all of it lost to the floor), the rest to the
/// floor. An instantaneous spill, applied after each hydraulic sub-step (valid when the rim
/// passes far more than the inflow: a hard level cap, as the Cascaded Tanks' upper tank,
/// Schoukens et al. 2016).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RimOverflow {
    /// Rim level, m above the volume's floor.
    pub level_m: f64,
    /// Node the caught share goes to.
    pub to: Option<usize>,
    /// Share caught by `to`, in [0, 1].
    pub fraction: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_area_table_inverts_its_own_storage_on_every_segment() {
        let t = AreaTable::new(&[[0.0, 1.0], [0.2, 2.0], [0.5, 2.0]]);
        for h in [0.0, 0.05, 0.2, 0.31, 0.5, 0.9] {
            let back = t.level_m(t.volume_m3(h));
            assert!((back - h).abs() < 1e-12, "{h} -> {back}");
        }
        // trapezoid: up to 0.2 m the area grows 1 -> 2 m^2, 0.3 m^3
        assert!((t.volume_m3(0.2) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn orifice_terms_at_null_values_leave_the_flow_bit_for_bit() {
        let q = 0.0123456789;
        assert_eq!(
            OrificeTerms::default().apply(q, 0.3, 1e-5).to_bits(),
            q.to_bits()
        );
    }

    #[test]
    fn an_undershot_gate_passes_nothing_against_a_higher_tail() {
        let g = |up, down| gate_flow_m3_s(GateKind::Undershot, 0.5, 0.6, 0.05, up, down);
        assert_eq!(g(0.2, 0.3), 0.0);
        assert!(g(0.3, 0.0) > g(0.3, 0.2));
        let want = 0.6 * 0.5 * 0.05 * (2.0 * G_M_S2 * 0.3f64).sqrt();
        assert!((g(0.3, 0.0) - want).abs() < 1e-15);
    }

    #[test]
    fn a_flow_curve_holds_its_ends_and_never_runs_backwards() {
        let c = FlowCurve::Table {
            u_v: vec![1.0, 5.0],
            q_m3_s: vec![0.0, 4e-5],
        };
        assert_eq!(c.flow_m3_s(0.0), 0.0);
        assert!((c.flow_m3_s(3.0) - 2e-5).abs() < 1e-18);
        assert_eq!(c.flow_m3_s(9.0), 4e-5);
        assert_eq!(FlowCurve::Linear { m3_s_per_v: 1e-5 }.flow_m3_s(-2.0), 0.0);
    }
}
