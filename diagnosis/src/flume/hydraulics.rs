//! The flume's two-volume hydraulics with the state-side effects of the library: Rampazzo et
//! al. (2019) eqs (2)-(5), reimplemented for fitting speed (one RK4 step per half sample instead
//! of plant-emulator's network at 10 ms; bench-rig's test `diagnosis_flume` pins the two
//! together).
//!
//! Equations (SI): `Ac dhc/dt = Qin - Qf - Qw - Qs,c`, `At dhm/dt = Qf - Ql,m - Qs,m`,
//! `Qf = Af sqrt(2 g |hc - hm|) sign(hc - hm)` (laminar below `laminar_head_m`, as the
//! emulator), `Qw = Cq B sqrt(2 g) (hc - hp)^1.5`, `hp = crest_at_zero + travel`. Effects: pump
//! curve `Qin = Q0 (1 - beta (hc - 0.335 m))`; head-dependent `Cq (1 + gamma (H - 0.035 m) /
//! 0.035 m)`; spill of either volume over a margin `Qs = 0.42 w sqrt(2 g) (h - hs)^1.5` above
//! `hs` (Poleni, a broad sharp margin); leakage of the lagoon `Ql = k h` (laminar seepage
//! through the floor or a seal, Darcy; a sea-basin leak is the pump curve's term); inlet water
//! inertia, the exchange flow a state of the rigid-column momentum equation
//! `(L / (g Af)) dQf/dt = (hc - hm) - loss(Qf)` with `loss` the inverse of the orifice law
//! (Streeter & Wylie (1998), "Fluid mechanics", 12.1).
//! Valid while the crest is below the sea level's range and levels stay inside the basins.

use plant_emulator::hydraulics::{orifice_flow_m3_s, weir_flow_m3_s, G_M_S2};

/// Nominal hydraulic constants (read from a plant-emulator model file).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlumeConsts {
    /// Sea control volume area Ac [m^2].
    pub sea_area_m2: f64,
    /// Lagoon area At [m^2].
    pub lagoon_area_m2: f64,
    /// Effective inlet area Af [m^2].
    pub inlet_area_m2: f64,
    /// Laminar transition head \[m\].
    pub laminar_head_m: f64,
    /// Weir width B \[m\].
    pub weir_width_m: f64,
    /// Discharge coefficient Cq [-].
    pub discharge_coefficient: f64,
    /// Crest height at zero travel \[m\].
    pub crest_at_zero_m: f64,
    /// Pump flow Q0 [m^3/s].
    pub pump_flow_m3_s: f64,
}

/// A spill over a margin: level \[m\] above the volume's floor and width \[m\] (width 0 = none).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spill {
    /// Margin level hs \[m\].
    pub level_m: f64,
    /// Spill width w \[m\] (0 = none).
    pub width_m: f64,
}

impl Spill {
    /// Spill flow [m^3/s] at level `h_m`: `0.42 w sqrt(2 g) (h - hs)^1.5` above the margin.
    #[inline]
    pub fn flow_m3_s(&self, h_m: f64) -> f64 {
        if self.width_m > 0.0 && h_m > self.level_m {
            let d = h_m - self.level_m;
            0.42 * self.width_m * (2.0 * G_M_S2).sqrt() * d * d.sqrt()
        } else {
            0.0
        }
    }
}

/// Effect parameters in physical units; every field at its null value by default.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FlumeEffects {
    /// Backlash between lead screw and weir \[mm\].
    pub backlash_mm: f64,
    /// Transport delay between command and drive \[s\].
    pub delay_s: f64,
    /// Inlet probe offset \[cm\].
    pub probe_offset_cm: f64,
    /// Inlet probe lag \[s\].
    pub probe_lag_s: f64,
    /// Inlet probe saturation \[cm\] (0 = none).
    pub probe_max_cm: f64,
    /// Sea probe offset \[cm\].
    pub sea_probe_offset_cm: f64,
    /// Sea probe lag \[s\].
    pub sea_probe_lag_s: f64,
    /// Sea probe saturation \[cm\] (0 = none).
    pub sea_probe_max_cm: f64,
    /// Weir potentiometer offset \[mm\].
    pub pot_offset_mm: f64,
    /// Spill level of the sea basin \[m\] and spill width \[m\] (width 0 = none).
    pub spill: (f64, f64),
    /// Spill of the lagoon over its margins.
    pub lagoon_spill: Spill,
    /// Lagoon leakage coefficient [m^2/s].
    pub leak_m2_per_s: f64,
    /// Pump curve slope [1/m].
    pub pump_beta_per_m: f64,
    /// Relative discharge-coefficient slope with head [-].
    pub cd_gamma: f64,
    /// Length of the inlet's accelerated water column \[m\] (0 = no inertia).
    pub inlet_column_m: f64,
    /// Dead zone of the drive \[mm\]: the weir stays put until the screw is this far from where it
    /// last stopped (0 = none).
    pub dead_zone_mm: f64,
    /// In-position window of the drive's positioner \[mm\] (0 = none): a command closer than
    /// this to the target held is not taken (`drive::positioner_targets`).
    pub positioner_band_mm: f64,
    /// Crest speed above which the stepper loses steps [mm/s] (0 = none): the motion above the
    /// rate is lost for good.
    pub missed_above_mm_s: f64,
    /// Seiche mode of the sea basin at the sea probe (kappa 0 = none), forced by the weir
    /// discharge.
    pub seiche: Seiche,
    /// Seiche mode of the lagoon at the inlet probe (kappa 0 = none), forced by the exchange
    /// flow through the inlet.
    pub lagoon_seiche: Seiche,
}

/// Hydraulic state: sea level, lagoon level \[m\], inlet flow [m^3/s] (used with inertia).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlumeState {
    /// hc \[m\].
    pub sea_m: f64,
    /// hm \[m\].
    pub lagoon_m: f64,
    /// Qf [m^3/s].
    pub inlet_m3_s: f64,
}

/// Weir discharge [m^3/s] at sea level `sea_m` over a crest at `crest_m` (eq. 4 of the paper
/// with the head-dependent coefficient of [`FlumeEffects::cd_gamma`]).
#[inline]
pub fn weir_q(c: &FlumeConsts, e: &FlumeEffects, sea_m: f64, crest_m: f64) -> f64 {
    let head = sea_m - crest_m;
    // without the effect the coefficient is the constant (the same number, a division saved)
    let cq = if e.cd_gamma == 0.0 {
        c.discharge_coefficient.max(0.0)
    } else {
        (c.discharge_coefficient * (1.0 + e.cd_gamma * (head - 0.035) / 0.035)).max(0.0)
    };
    weir_flow_m3_s(cq, c.weir_width_m, sea_m, crest_m)
}

/// A seiche mode of a basin seen by a probe: the surface displacement `z` \[m\] at the probe
/// obeys `z'' + 2 zeta w z' + w^2 z = kappa dQ/dt` (w = 2 pi / period), a damped oscillator
/// forced by changes of a flow `Q` [m^3/s] drawn at one end of the basin (the weir discharge
/// for the sea basin, the exchange flow for the lagoon). Lumped single-mode model; the
/// fundamental period of a closed rectangular basin is Merian's `T = 2 L / sqrt(g h)` (4.4 s
/// across the 4.0 m sea basin, 7.6 s along the 6.9 m lagoon, at 0.335 m). Valid for small
/// displacements (linear waves). `kappa` [1/m^2] null 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Seiche {
    /// Forcing gain kappa [1/m^2] (0 = none).
    pub kappa_per_m2: f64,
    /// Period \[s\].
    pub period_s: f64,
    /// Damping ratio [-].
    pub zeta: f64,
    /// Displacement \[m\] and its rate [m/s].
    pub z_m: f64,
    /// dz/dt [m/s].
    pub dz_m_s: f64,
}

impl Seiche {
    /// Advance by `dt_s` with forcing `dq_dt` [m^3/s^2] (semi-implicit Euler; stable for
    /// `dt_s` well below `period_s / (2 pi)`; callers sub-step to 10 ms).
    pub fn step(&mut self, dq_dt: f64, dt_s: f64) {
        if self.kappa_per_m2 == 0.0 || self.period_s <= 0.0 {
            return;
        }
        self.step_at(self.omega(), dq_dt, dt_s);
    }

    /// Angular frequency `2 pi / period` \[rad/s\].
    fn omega(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.period_s
    }

    /// [`Seiche::step`] at angular frequency `w` (the mode's own, computed once by a caller that
    /// steps many times).
    #[inline]
    fn step_at(&mut self, w: f64, dq_dt: f64, dt_s: f64) {
        let acc = self.kappa_per_m2 * dq_dt - 2.0 * self.zeta * w * self.dz_m_s - w * w * self.z_m;
        self.dz_m_s += acc * dt_s;
        self.z_m += self.dz_m_s * dt_s;
    }

    /// Add the mode's displacement \[cm\] to `y_cm`, forced by the flow series `q_m3_s` sampled
    /// at `dt_s` (10 sub-steps per sample).
    pub fn add_to(&self, y_cm: &mut [f64], q_m3_s: &[f64], dt_s: f64) {
        if self.kappa_per_m2 == 0.0 || q_m3_s.is_empty() {
            return;
        }
        let mut m = *self;
        let mut q_prev = q_m3_s[0];
        let h = dt_s / 10.0;
        let on = m.period_s > 0.0;
        let w = m.omega();
        for (y, &q) in y_cm.iter_mut().zip(q_m3_s) {
            let f = (q - q_prev) / dt_s.max(1e-9);
            q_prev = q;
            if on {
                for _ in 0..10 {
                    m.step_at(w, f, h);
                }
            }
            *y += m.z_m * 100.0;
        }
    }
}

/// Head \[m\] the orifice law needs to pass `q_m3_s` through the inlet: the inverse of
/// `plant_emulator::hydraulics::orifice_flow_m3_s` (turbulent `(Q / k)^2 sign(Q)`, `k = Af
/// sqrt(2 g)`; linear `Q sqrt(h_lam) / k` below the laminar transition). Units: m^3/s in, m out.
/// Valid for `laminar_head_m >= 0`.
#[inline]
pub fn inlet_loss_head_m(c: &FlumeConsts, q_m3_s: f64) -> f64 {
    let k = c.inlet_area_m2 * (2.0 * G_M_S2).sqrt();
    let lam = c.laminar_head_m.max(0.0).sqrt();
    if q_m3_s.abs() < k * lam {
        q_m3_s * lam / k
    } else {
        (q_m3_s / k).powi(2) * q_m3_s.signum()
    }
}

#[inline(always)]
fn deriv(c: &FlumeConsts, e: &FlumeEffects, s: &FlumeState, crest_m: f64) -> [f64; 3] {
    let qin = c.pump_flow_m3_s * (1.0 - e.pump_beta_per_m * (s.sea_m - 0.335));
    let inertial = e.inlet_column_m > 0.0;
    let qf = inlet_q(c, e, s);
    let qw = weir_q(c, e, s.sea_m, crest_m);
    let qs = Spill {
        level_m: e.spill.0,
        width_m: e.spill.1,
    }
    .flow_m3_s(s.sea_m);
    let qs_m = e.lagoon_spill.flow_m3_s(s.lagoon_m);
    let ql = e.leak_m2_per_s * s.lagoon_m.max(0.0);
    // rigid-column momentum of the inlet's water: (L / (g Af)) dQ/dt = dh - loss(Q)
    let dq = if inertial {
        G_M_S2 * c.inlet_area_m2 / e.inlet_column_m
            * (s.sea_m - s.lagoon_m - inlet_loss_head_m(c, s.inlet_m3_s))
    } else {
        0.0
    };
    [
        (qin - qf - qw - qs) / c.sea_area_m2,
        (qf - ql - qs_m) / c.lagoon_area_m2,
        dq,
    ]
}

/// The exchange flow through the inlet [m^3/s] in state `s` (the inertial flow when the
/// inertia effect is on, else the static orifice law).
pub fn inlet_q(c: &FlumeConsts, e: &FlumeEffects, s: &FlumeState) -> f64 {
    if e.inlet_column_m > 0.0 {
        s.inlet_m3_s
    } else {
        orifice_flow_m3_s(c.inlet_area_m2, s.sea_m - s.lagoon_m, c.laminar_head_m)
    }
}

/// One RK4 step of length `h_s` with the crest moving linearly from `crest0_m` to `crest1_m`.
/// (Written out rather than as [`step_lanes`] with one lane, which is a tenth slower alone; the
/// test `step_lanes_is_step_to_the_bit` keeps the two the same arithmetic.)
pub fn step(
    c: &FlumeConsts,
    e: &FlumeEffects,
    s: &mut FlumeState,
    crest0_m: f64,
    crest1_m: f64,
    h_s: f64,
) {
    let mid = 0.5 * (crest0_m + crest1_m);
    let add = |s: &FlumeState, k: &[f64; 3], f: f64| FlumeState {
        sea_m: s.sea_m + f * k[0],
        lagoon_m: s.lagoon_m + f * k[1],
        inlet_m3_s: s.inlet_m3_s + f * k[2],
    };
    let k1 = deriv(c, e, s, crest0_m);
    let k2 = deriv(c, e, &add(s, &k1, 0.5 * h_s), mid);
    let k3 = deriv(c, e, &add(s, &k2, 0.5 * h_s), mid);
    let k4 = deriv(c, e, &add(s, &k3, h_s), crest1_m);
    let w = |i: usize| (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) * h_s / 6.0;
    s.sea_m += w(0);
    s.lagoon_m += w(1);
    s.inlet_m3_s += w(2);
}

/// Most simulations [`step_lanes`] advances together.
pub const MAX_LANES: usize = 4;

/// The constants and effects of one of several simulations stepped together.
#[derive(Clone, Copy, Debug)]
pub struct Lane<'a> {
    /// Hydraulic constants.
    pub c: &'a FlumeConsts,
    /// Effects.
    pub e: &'a FlumeEffects,
}

/// [`step`] for up to [`MAX_LANES`] independent simulations at once (lane `l`: constants and
/// effects `lanes[l]`, state `s[l]`, crest from `crest0_m[l]` to `crest1_m[l]`), stage by stage
/// across the lanes, so that the processor overlaps their dependency chains (one simulation's
/// RK4 stages wait on each other's square roots and divisions). Each lane's arithmetic is that
/// of a lone [`step`], so the results are the same to the bit.
/// Lanes beyond [`MAX_LANES`] or beyond the shortest slice are not stepped.
pub fn step_lanes(
    lanes: &[Lane],
    s: &mut [FlumeState],
    crest0_m: &[f64],
    crest1_m: &[f64],
    h_s: f64,
) {
    let m = lanes
        .len()
        .min(s.len())
        .min(crest0_m.len())
        .min(crest1_m.len())
        .min(MAX_LANES);
    let mut mid = [0.0; MAX_LANES];
    let mut k1 = [[0.0; 3]; MAX_LANES];
    for l in 0..m {
        mid[l] = 0.5 * (crest0_m[l] + crest1_m[l]);
        k1[l] = deriv(lanes[l].c, lanes[l].e, &s[l], crest0_m[l]);
    }
    let k2 = stage(&lanes[..m], s, &k1, 0.5 * h_s, &mid);
    let k3 = stage(&lanes[..m], s, &k2, 0.5 * h_s, &mid);
    let k4 = stage(&lanes[..m], s, &k3, h_s, crest1_m);
    for l in 0..m {
        let w = |i: usize| (k1[l][i] + 2.0 * k2[l][i] + 2.0 * k3[l][i] + k4[l][i]) * h_s / 6.0;
        s[l].sea_m += w(0);
        s[l].lagoon_m += w(1);
        s[l].inlet_m3_s += w(2);
    }
}

/// One RK4 stage of [`step_lanes`] for each lane: the derivative at `s + f k` (`f` = a
/// fraction of the step times the step) with the crest at `crest_m`.
fn stage(
    lanes: &[Lane],
    s: &[FlumeState],
    k: &[[f64; 3]; MAX_LANES],
    f: f64,
    crest_m: &[f64],
) -> [[f64; 3]; MAX_LANES] {
    let mut out = [[0.0; 3]; MAX_LANES];
    for (l, ln) in lanes.iter().enumerate() {
        let at = FlumeState {
            sea_m: s[l].sea_m + f * k[l][0],
            lagoon_m: s[l].lagoon_m + f * k[l][1],
            inlet_m3_s: s[l].inlet_m3_s + f * k[l][2],
        };
        out[l] = deriv(ln.c, ln.e, &at, crest_m[l]);
    }
    out
}

/// Read the hydraulic constants from a plant-emulator model file's text.
pub fn consts_from_model(text: &str) -> Option<FlumeConsts> {
    let v: toml::Value = toml::from_str(text).ok()?;
    let f = |t: &toml::Value, k: &str| t.get(k).and_then(|x| x.as_float());
    let vol = |name: &str| {
        v.get("volume")?
            .as_array()?
            .iter()
            .find(|t| t.get("name").and_then(|n| n.as_str()) == Some(name))
            .cloned()
    };
    let first = |k: &str| v.get(k)?.as_array()?.first().cloned();
    let (sea, lag, ori, weir, pump) = (
        vol("sea")?,
        vol("lagoon")?,
        first("orifice")?,
        first("weir")?,
        first("pump")?,
    );
    Some(FlumeConsts {
        sea_area_m2: f(&sea, "area_m2")?,
        lagoon_area_m2: f(&lag, "area_m2")?,
        inlet_area_m2: f(&ori, "area_m2")?,
        laminar_head_m: f(&ori, "laminar_head_m")?,
        weir_width_m: f(&weir, "width_m")?,
        discharge_coefficient: f(&weir, "discharge_coefficient")?,
        crest_at_zero_m: f(&weir, "crest_at_zero_m")?,
        pump_flow_m3_s: f(&pump, "flow_m3_s")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn consts() -> FlumeConsts {
        FlumeConsts {
            sea_area_m2: 2.0,
            lagoon_area_m2: 25.6,
            inlet_area_m2: 0.05,
            laminar_head_m: 1e-5,
            weir_width_m: 0.3,
            discharge_coefficient: 0.42,
            crest_at_zero_m: 0.3,
            pump_flow_m3_s: 0.006,
        }
    }

    #[test]
    fn step_lanes_is_step_to_the_bit() {
        let c = [
            consts(),
            FlumeConsts {
                inlet_area_m2: 0.07,
                ..consts()
            },
        ];
        let e = [
            FlumeEffects {
                spill: (0.335, 0.4),
                cd_gamma: 0.1,
                ..Default::default()
            },
            FlumeEffects {
                inlet_column_m: 3.0,
                pump_beta_per_m: 1.0,
                ..Default::default()
            },
        ];
        let lanes: Vec<Lane> = (0..4)
            .map(|l| Lane {
                c: &c[l % 2],
                e: &e[l / 2],
            })
            .collect();
        let start = FlumeState {
            sea_m: 0.336,
            lagoon_m: 0.3347,
            inlet_m3_s: 0.001,
        };
        let mut one = [start; 4];
        let mut many = [start; 4];
        for k in 0..2000 {
            let a: Vec<f64> = (0..4)
                .map(|l| 0.3 + 1e-3 * ((k + l) as f64 * 0.01).sin())
                .collect();
            let b: Vec<f64> = (0..4)
                .map(|l| 0.3 + 1e-3 * ((k + l + 1) as f64 * 0.01).sin())
                .collect();
            for l in 0..4 {
                step(lanes[l].c, lanes[l].e, &mut one[l], a[l], b[l], 0.05);
            }
            step_lanes(&lanes, &mut many, &a, &b, 0.05);
        }
        // the instrument: the lanes really differ, so a mixed-up lane would show
        assert_ne!(one[0].sea_m.to_bits(), one[3].sea_m.to_bits());
        for l in 0..4 {
            assert_eq!(one[l].sea_m.to_bits(), many[l].sea_m.to_bits(), "lane {l}");
            assert_eq!(
                one[l].lagoon_m.to_bits(),
                many[l].lagoon_m.to_bits(),
                "lane {l}"
            );
            assert_eq!(
                one[l].inlet_m3_s.to_bits(),
                many[l].inlet_m3_s.to_bits(),
                "lane {l}"
            );
        }
    }
}
