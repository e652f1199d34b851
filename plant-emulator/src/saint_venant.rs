//! A second opinion on the hydraulics: a one-dimensional shallow-water (Saint-Venant) model of
//! the flume along its axis, from the weir wall through the sea basin and the inlet to the back
//! wall of the lagoon, as a higher-fidelity alternative to the two control volumes of eqs (2)-(5).
//! Optional: the default plant (two volumes) is untouched by this module. Offline it runs forced
//! by a crest trajectory ([`crate::sea_response::crest_forced_run`]); in the closed loop a model file selects it with
//! `[sea] model = "saint-venant"` and `Plant::step` integrates it through
//! [`SaintVenantBasin::step_coupled`] (the plant's `sea` module).
//!
//! Geometry (Rampazzo et al. 2019, section 2): sea basin 1.6 m x 4.0 m, lagoon 5.3 m x 4.0 m, both
//! 4.0 m wide, so the flume is taken as a 4.0 m wide channel with a flat bed. Along it:
//! `[0, L1)` the part of the sea basin between the weir and the deflector panels (Vc1 of eq 2,
//! `L1 = Ac / W`), the panels at `x = L1` (the exchange orifice of eq 4, a lumped head loss), the
//! rest of the sea basin `[L1, Ls)` with `Ls` = 1.6 m, the inlet at `x = Ls` (open, no loss, as
//! in the two-volume model where the lagoon and the rest of the sea basin share one level), and
//! the lagoon up to `Ls + Ll` with `Ll = At / W - (Ls - L1)` (5.3 m nominal). The lengths are
//! derived from the plant's `Ac` and `At`, so the channel stores exactly the two volumes' water:
//! in the slow limit (uniform level on each side of the panels) the model *is* the two-volume
//! model, which is what the slow-limit test checks.
//!
//! Equations (per unit width, `h` depth in m, `q` discharge per unit width in m^2/s, flat bed):
//! - continuity `dh/dt + dq/dx = s`, `s` the pump inflow and weir outflow of eqs (2) and (5) in the
//!   first cell, spread over its plan area;
//! - momentum in the local-inertia form `dq/dt + g h dh/dx + g n^2 |q| q / h^(7/3) = 0`: the
//!   advective term `d(q^2/h)/dx` is dropped, valid for Froude numbers `|u| / sqrt(g h) << 1`
//!   (here `u` is a few mm/s against `sqrt(g h)` ~ 1.8 m/s, Fr ~ 1e-3); Manning friction with
//!   coefficient `n` (s m^-1/3).
//!
//! Scheme: Bates, Horritt and Fewtrell, "A simple inertial formulation of the shallow water
//! equations...", J. Hydrology 387 (2010) 33-45: staggered grid (levels at cell centres, `q` at
//! faces), forward-backward in time, friction semi-implicit:
//! `q' = (q - g h_f dt (h_R - h_L)/dx_c) / (1 + g dt n^2 |q| / h_f^(7/3))`, `h_f = max(h_L, h_R)`,
//! then `h' = h + dt (q'_in - q'_out) / dx + dt s`. Stability (linear analysis, their eq 12): the
//! gravity-wave CFL `dt <= cfl * dx_min / sqrt(g h_max)` with `cfl` <= 0.7; the sub-step is the
//! smaller of that and the plant's hydraulic `max_substep_s`. The panel orifice (eq 4, with the
//! plant's laminar regularisation) is stiff on short cells, so its face flow is taken implicitly
//! (backward Euler on the two adjacent cells, solved by bisection): unconditionally stable. The
//! weir term is explicit (its time constant, cell area over `dQsf/dh`, is seconds).
//!
//! Validity: subcritical, gradually varied flow; no wetting/drying (levels stay far above the
//! bed); the lagoon is 1-D (its 5.3 m x 4.0 m plan is treated as a channel of the full width, no
//! transverse modes); the inlet has no loss of its own (the two-volume model's assumption).
//! Nothing here allocates after construction.

use crate::hydraulics::{orifice_flow_m3_s, weir_flow_m3_s, ElementKind, Network, G_M_S2};

/// Plan geometry of the flume that the two-volume model does not carry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlumeGeometry {
    /// Width of sea basin and lagoon, m (paper section 2: 4.0 m).
    pub width_m: f64,
    /// Length of the sea basin from the weir to the inlet, m (paper section 2: 1.6 m).
    pub sea_length_m: f64,
}

impl FlumeGeometry {
    /// The paper's flume (section 2): 4.0 m wide, sea basin 1.6 m long.
    pub const PADOVA: FlumeGeometry = FlumeGeometry {
        width_m: 4.0,
        sea_length_m: 1.6,
    };
}

/// How the channel is discretised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SaintVenantConfig {
    /// Geometry.
    pub geometry: FlumeGeometry,
    /// Cells between the weir and the deflector panels (Vc1).
    pub cells_weir_side: usize,
    /// Cells between the panels and the inlet.
    pub cells_sea: usize,
    /// Cells in the lagoon.
    pub cells_lagoon: usize,
    /// Manning coefficient, s m^-1/3. Chosen here: 0.012, smooth concrete/painted wood (Chow 1959,
    /// table 5-6); the paper does not state the bed roughness.
    pub manning_n_s_m13: f64,
    /// Courant number of the sub-step (Bates et al. 2010 recommend 0.7 at most).
    pub cfl: f64,
}

impl Default for SaintVenantConfig {
    /// 2 + 4 + 10 cells (0.25 m, 0.275 m, 0.53 m long), n = 0.012, CFL 0.5.
    fn default() -> Self {
        SaintVenantConfig {
            geometry: FlumeGeometry::PADOVA,
            cells_weir_side: 2,
            cells_sea: 4,
            cells_lagoon: 10,
            manning_n_s_m13: 0.012,
            cfl: 0.5,
        }
    }
}

/// Why a Saint-Venant basin cannot be built from a plant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeaModelError {
    /// The plant's network is not the two-volume flume (sea, lagoon, one orifice, one weir, pumps).
    #[error("the plant is not a two-volume flume: {0}")]
    NotTwoVolume(&'static str),
    /// The geometry does not fit the plant's areas.
    #[error("geometry does not fit the model: {0}")]
    Geometry(String),
    /// A discretisation parameter is out of range.
    #[error("bad discretisation: {0}")]
    Config(&'static str),
}

/// Most cells a model file may ask for (`[sea] cells`): beyond it the CFL sub-step (about
/// `0.5 dx / 1.8 m/s`) makes a control period cost thousands of sub-steps.
pub const MAX_CELLS: usize = 1000;

/// Section lengths (weir to panels `Ac / W`, panels to inlet `Ls - Ac / W`, lagoon
/// `At / W - (Ls - Ac / W)`), m, of `geometry` laid over the plant's two volume areas.
fn section_lengths_m(net: &Network, g: FlumeGeometry) -> Result<[f64; 3], SeaModelError> {
    if net.volumes.len() != 2 {
        return Err(SeaModelError::NotTwoVolume("it needs exactly two volumes"));
    }
    let w = g.width_m;
    let l1 = net.volumes[0].area_m2 / w;
    let l2 = g.sea_length_m - l1;
    let l3 = net.volumes[1].area_m2 / w - l2;
    if !(w > 0.0 && l1 > 0.0 && l2 > 0.0 && l3 > 0.0) {
        return Err(SeaModelError::Geometry(format!(
            "width {w} m, sea basin {} m: sections {l1} / {l2} / {l3} m (Ac / W, Ls - Ac / W, \
             At / W - (Ls - Ac / W)) must all be positive",
            g.sea_length_m
        )));
    }
    Ok([l1, l2, l3])
}

/// Split `total` cells over sections of `lengths_m` in proportion to their lengths (so the cells
/// are as near one length as whole counts allow), at least one per section: each section gets
/// the floor of its share, then the cells left go one by one to the largest remainders (ties to
/// the section nearer the weir). Deterministic.
pub fn split_cells(total: usize, lengths_m: [f64; 3]) -> Result<[usize; 3], SeaModelError> {
    if !(3..=MAX_CELLS).contains(&total) {
        return Err(SeaModelError::Config("cells must be in 3..=1000"));
    }
    let sum: f64 = lengths_m.iter().sum();
    let share = lengths_m.map(|l| total as f64 * l / sum);
    let mut n = share.map(|s| (s.floor() as usize).max(1));
    while n.iter().sum::<usize>() < total {
        let k = (0..3)
            .max_by(|&a, &b| {
                (share[a] - n[a] as f64)
                    .total_cmp(&(share[b] - n[b] as f64))
                    .then(b.cmp(&a))
            })
            .unwrap_or(2);
        n[k] += 1;
    }
    while n.iter().sum::<usize>() > total {
        // Only when the minimum of one cell pushed a section above its share.
        let k = (0..3)
            .filter(|&k| n[k] > 1)
            .max_by(|&a, &b| (n[a] as f64 - share[a]).total_cmp(&(n[b] as f64 - share[b])))
            .ok_or(SeaModelError::Config("cells must be in 3..=1000"))?;
        n[k] -= 1;
    }
    Ok(n)
}

impl SaintVenantConfig {
    /// `base` with `total` cells split over the three sections of `net` by [`split_cells`] (what
    /// a model file's `[sea] cells = N` means); `Plant`'s wrapper is
    /// `SaintVenantConfig::with_total_cells`.
    pub(crate) fn with_total_cells_on(
        net: &Network,
        total: usize,
        base: SaintVenantConfig,
    ) -> Result<SaintVenantConfig, SeaModelError> {
        let [a, b, c] = split_cells(total, section_lengths_m(net, base.geometry)?)?;
        Ok(SaintVenantConfig {
            cells_weir_side: a,
            cells_sea: b,
            cells_lagoon: c,
            ..base
        })
    }
}

/// Water moved across the channel's boundaries and its panels during one
/// [`SaintVenantBasin::step_coupled`], m^3.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoundaryVolumes {
    /// Into the first cell from the pumps.
    pub pump_m3: f64,
    /// Through the panel orifice, positive away from the weir.
    pub orifice_m3: f64,
    /// Over the weir, out of the first cell.
    pub weir_m3: f64,
    /// Orifice flow of the last sub-step, m^3/s.
    pub last_orifice_m3_s: f64,
    /// Weir flow of the last sub-step, m^3/s.
    pub last_weir_m3_s: f64,
}

/// Why a coupled step stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BasinFault {
    /// `dt_s`, the crest travel or the pump factor is not a finite number >= 0.
    BadInput,
    /// A cell level became NaN or infinite.
    NonFinite,
    /// A cell level became negative (m): the channel ran dry, outside the model's validity.
    Negative(f64),
    /// The CFL would need more than [`MAX_SUBSTEPS_PER_STEP`] sub-steps (the count): levels
    /// far beyond the flume's, a state no step should grind through.
    TooManySubsteps(f64),
}

/// Most sub-steps one [`SaintVenantBasin::step_coupled`] takes (the nominal channel needs one per
/// 0.01 s hydraulic sub-step, 1000 cells about 6).
pub const MAX_SUBSTEPS_PER_STEP: f64 = 100_000.0;

/// The channel model, built from a plant (its weir, pump, orifice and areas) and a config.
#[derive(Clone, Debug)]
pub struct SaintVenantBasin {
    width_m: f64,
    /// Cell lengths, m.
    dx_m: Vec<f64>,
    /// Centre-to-centre distance across each interior face, m.
    dxc_m: Vec<f64>,
    /// Face (between cell `k` and `k + 1`) that carries the panel orifice.
    panel_face: usize,
    /// Cell in front of the inlet (the controlled output's probe).
    inlet_cell: usize,
    /// Cells between the weir and the panels (they store the first volume's water).
    cells_weir_side: usize,
    orifice_area_m2: f64,
    laminar_head_m: f64,
    weir_width_m: f64,
    weir_cq: f64,
    crest_at_zero_m: f64,
    pump_m3_s: f64,
    manning_n: f64,
    cfl: f64,
    max_substep_s: f64,
    lengths_m: [f64; 3],
}

/// The evolving state of a [`SaintVenantBasin`].
#[derive(Clone, Debug, PartialEq)]
pub struct SaintVenantState {
    /// Depth of every cell, m (weir wall first).
    pub level_m: Vec<f64>,
    /// Discharge per unit width at every interior face, m^2/s, positive away from the weir.
    pub q_m2_s: Vec<f64>,
    /// Crest travel at the end of the last step, m.
    pub travel_m: f64,
    /// Simulated time, s.
    pub time_s: f64,
}

impl SaintVenantBasin {
    /// Build the channel for a plant's hydraulic network `net` (solver sub-step cap
    /// `max_substep_s`); `Plant`'s wrapper is `SaintVenantBasin::from_plant`. The network must be
    /// the two-volume flume: two volumes (sea first, the one with the weir), one orifice between
    /// them, one weir on the sea, pumps into the sea.
    pub(crate) fn from_network(
        net: &Network,
        max_substep_s: f64,
        cfg: SaintVenantConfig,
    ) -> Result<Self, SeaModelError> {
        if net.volumes.len() != 2 {
            return Err(SeaModelError::NotTwoVolume("it needs exactly two volumes"));
        }
        if net
            .volumes
            .iter()
            .any(|v| v.table.is_some() || v.overflow.is_some())
        {
            return Err(SeaModelError::NotTwoVolume(
                "its volumes must be prismatic, on the datum, without a rim overflow",
            ));
        }
        let (mut orifice, mut weir, mut pump) = (None, None, 0.0);
        for e in &net.elements {
            match e.kind {
                ElementKind::Orifice {
                    area_m2,
                    laminar_head_m,
                    terms,
                } if e.src == 0 && e.dst == 1 && orifice.is_none() && terms.is_plain() => {
                    orifice = Some((area_m2, laminar_head_m))
                }
                ElementKind::Weir {
                    width_m,
                    discharge_coefficient,
                    crest_at_zero_m,
                } if e.src == 0 && e.dst >= 2 && weir.is_none() => {
                    weir = Some((width_m, discharge_coefficient, crest_at_zero_m))
                }
                ElementKind::Pump { flow_m3_s } if e.dst == 0 && e.src >= 2 => pump += flow_m3_s,
                _ => {
                    return Err(SeaModelError::NotTwoVolume(
                        "an element other than sea->lagoon orifice, sea weir, pump into the sea",
                    ))
                }
            }
        }
        let (Some((af, hl)), Some((bw, cq, c0))) = (orifice, weir) else {
            return Err(SeaModelError::NotTwoVolume(
                "it needs one sea->lagoon orifice and one weir on the sea",
            ));
        };
        if cfg.cells_weir_side == 0 || cfg.cells_sea == 0 || cfg.cells_lagoon == 0 {
            return Err(SeaModelError::Config(
                "every section needs at least one cell",
            ));
        }
        if !(cfg.cfl > 0.0 && cfg.cfl <= 0.7) {
            return Err(SeaModelError::Config("cfl must be in (0, 0.7]"));
        }
        if !(cfg.manning_n_s_m13 >= 0.0 && cfg.manning_n_s_m13.is_finite()) {
            return Err(SeaModelError::Config("manning_n must be finite and >= 0"));
        }
        let w = cfg.geometry.width_m;
        let [l1, l2, l3] = section_lengths_m(net, cfg.geometry)?;
        let mut dx_m = Vec::new();
        for (len, n) in [
            (l1, cfg.cells_weir_side),
            (l2, cfg.cells_sea),
            (l3, cfg.cells_lagoon),
        ] {
            dx_m.extend((0..n).map(|_| len / n as f64));
        }
        let dxc_m = dx_m.windows(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        Ok(SaintVenantBasin {
            width_m: w,
            dx_m,
            dxc_m,
            panel_face: cfg.cells_weir_side - 1,
            inlet_cell: cfg.cells_weir_side + cfg.cells_sea - 1,
            cells_weir_side: cfg.cells_weir_side,
            orifice_area_m2: af,
            laminar_head_m: hl,
            weir_width_m: bw,
            weir_cq: cq,
            crest_at_zero_m: c0,
            pump_m3_s: pump,
            manning_n: cfg.manning_n_s_m13,
            cfl: cfg.cfl,
            max_substep_s,
            lengths_m: [l1, l2, l3],
        })
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.dx_m.len()
    }
    /// Section lengths (weir to panels, panels to inlet, lagoon), m.
    pub fn section_lengths_m(&self) -> [f64; 3] {
        self.lengths_m
    }
    /// Index of the cell next to the weir (its level is the "weir" level, eq 5's upstream head).
    pub fn weir_cell(&self) -> usize {
        0
    }
    /// Index of the cell in front of the inlet (the controlled output y).
    pub fn inlet_cell(&self) -> usize {
        self.inlet_cell
    }

    /// The cell a probe on volume `volume` of the two-volume model reads: the first volume (the
    /// weir side of the panels) is read at the cell next to the weir, the second (lagoon and the
    /// rest of the sea basin, whose level the paper measures in front of the inlet) at the
    /// inlet cell.
    pub fn cell_of_volume(&self, volume: usize) -> usize {
        if volume == 0 {
            self.weir_cell()
        } else {
            self.inlet_cell
        }
    }
    /// The two-volume volume whose water cell `cell` stores (0: weir side of the panels, 1: the
    /// rest).
    pub fn volume_of_cell(&self, cell: usize) -> usize {
        usize::from(cell >= self.cells_weir_side)
    }

    /// A state at rest: every cell at `level_m`, crest at `travel_m`.
    pub fn state_at_rest(&self, level_m: f64, travel_m: f64) -> SaintVenantState {
        self.state_at_rest_per_volume([level_m, level_m], travel_m)
    }

    /// A state at rest with the cells of each two-volume volume at that volume's level (m), crest
    /// at `travel_m`.
    pub fn state_at_rest_per_volume(&self, level_m: [f64; 2], travel_m: f64) -> SaintVenantState {
        SaintVenantState {
            level_m: (0..self.cells())
                .map(|i| level_m[self.volume_of_cell(i)])
                .collect(),
            q_m2_s: vec![0.0; self.cells() - 1],
            travel_m,
            time_s: 0.0,
        }
    }

    /// Flow through the panel orifice at the last sub-step, m^3/s, positive away from the weir.
    pub fn panel_flow_m3_s(&self, s: &SaintVenantState) -> f64 {
        s.q_m2_s.get(self.panel_face).copied().unwrap_or(0.0) * self.width_m
    }

    /// Stored water, m^3 (for conservation checks).
    pub fn volume_m3(&self, s: &SaintVenantState) -> f64 {
        s.level_m
            .iter()
            .zip(&self.dx_m)
            .map(|(h, dx)| h * dx * self.width_m)
            .sum()
    }

    /// Sub-step length for the current state, s.
    fn substep_s(&self, s: &SaintVenantState) -> f64 {
        let h_max = s.level_m.iter().fold(1e-3_f64, |a, &h| a.max(h));
        let dx_min = self.dx_m.iter().fold(f64::INFINITY, |a, &d| a.min(d));
        (self.cfl * dx_min / (G_M_S2 * h_max).sqrt()).min(self.max_substep_s)
    }

    /// Advance by `dt_s` with the crest travel moving linearly from its last value to
    /// `travel_m`. Returns false (state untouched beyond the failing sub-step) if a level became
    /// non-finite or negative.
    pub fn step(&self, s: &mut SaintVenantState, travel_m: f64, dt_s: f64) -> bool {
        self.step_coupled(s, travel_m, dt_s, 1.0).is_ok()
    }

    /// [`SaintVenantBasin::step`] with the pumps at `pump_factor` times their rated flow (the
    /// plant's pump-trip hook), reporting the water moved across the boundaries: what
    /// `Plant::step` calls once per hydraulic sub-step. Sub-steps internally as the CFL needs
    /// (`n = ceil(dt_s / substep)`, the crest interpolated at each sub-step's midpoint). Does
    /// not allocate. On `Err` the state is untouched (bad input) or holds the failing sub-step.
    pub fn step_coupled(
        &self,
        s: &mut SaintVenantState,
        travel_m: f64,
        dt_s: f64,
        pump_factor: f64,
    ) -> Result<BoundaryVolumes, BasinFault> {
        if !(dt_s.is_finite()
            && dt_s >= 0.0
            && travel_m.is_finite()
            && pump_factor.is_finite()
            && pump_factor >= 0.0)
        {
            return Err(BasinFault::BadInput);
        }
        let mut v = BoundaryVolumes::default();
        if dt_s == 0.0 {
            s.travel_m = travel_m;
            return Ok(v);
        }
        let pump_m3_s = self.pump_m3_s * pump_factor;
        let n = (dt_s / self.substep_s(s)).ceil().max(1.0);
        if n.is_nan() || n > MAX_SUBSTEPS_PER_STEP {
            return Err(BasinFault::TooManySubsteps(n));
        }
        let h = dt_s / n;
        let x0 = s.travel_m;
        for k in 0..(n as u64) {
            let frac = (k as f64 + 0.5) / n;
            let x = x0 + frac * (travel_m - x0);
            let (q_orifice, q_weir) = self.substep(s, x, h, pump_m3_s);
            v.pump_m3 += h * pump_m3_s;
            v.orifice_m3 += h * q_orifice;
            v.weir_m3 += h * q_weir;
            v.last_orifice_m3_s = q_orifice;
            v.last_weir_m3_s = q_weir;
            for &level in &s.level_m {
                if !level.is_finite() {
                    return Err(BasinFault::NonFinite);
                }
                if level < 0.0 {
                    return Err(BasinFault::Negative(level));
                }
            }
        }
        s.travel_m = travel_m;
        s.time_s += dt_s;
        Ok(v)
    }

    /// One sub-step; returns the panel orifice flow and the weir flow it used, m^3/s.
    fn substep(
        &self,
        s: &mut SaintVenantState,
        travel_m: f64,
        dt: f64,
        pump_m3_s: f64,
    ) -> (f64, f64) {
        let w = self.width_m;
        let nf = s.q_m2_s.len();
        for k in 0..nf {
            let (hl, hr) = (s.level_m[k], s.level_m[k + 1]);
            if k == self.panel_face {
                // Backward Euler on the two cells: Q = f(dh0 - c Q), f the orifice law.
                let c = dt * (1.0 / (w * self.dx_m[k]) + 1.0 / (w * self.dx_m[k + 1]));
                let dh0 = hl - hr;
                let f =
                    |head: f64| orifice_flow_m3_s(self.orifice_area_m2, head, self.laminar_head_m);
                let q_explicit = f(dh0);
                let (mut a, mut b) = if q_explicit >= 0.0 {
                    (0.0, q_explicit)
                } else {
                    (q_explicit, 0.0)
                };
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if m - f(dh0 - c * m) > 0.0 {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                s.q_m2_s[k] = 0.5 * (a + b) / w;
            } else {
                let hf = hl.max(hr).max(1e-6);
                let q = s.q_m2_s[k];
                let slope = (hr - hl) / self.dxc_m[k];
                let fric =
                    G_M_S2 * dt * self.manning_n * self.manning_n * q.abs() / hf.powf(7.0 / 3.0);
                s.q_m2_s[k] = (q - G_M_S2 * hf * dt * slope) / (1.0 + fric);
            }
        }
        let qsf = weir_flow_m3_s(
            self.weir_cq,
            self.weir_width_m,
            s.level_m[0],
            self.crest_at_zero_m + travel_m,
        );
        for i in 0..s.level_m.len() {
            let q_in = if i == 0 { 0.0 } else { s.q_m2_s[i - 1] };
            let q_out = if i == nf { 0.0 } else { s.q_m2_s[i] };
            let mut dh = dt * (q_in - q_out) / self.dx_m[i];
            if i == 0 {
                dh += dt * (pump_m3_s - qsf) / (w * self.dx_m[0]);
            }
            s.level_m[i] += dh;
        }
        (self.panel_flow_m3_s(s), qsf)
    }
}
