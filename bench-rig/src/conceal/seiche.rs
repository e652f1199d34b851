//! A basin's fundamental seiche mode, forced by the water drawn (or delivered) at one end.
//!
//! Linear long waves in a closed rectangular basin of length `L`, depth `d`, plan area `A`,
//! with a flow `Q(t)` drawn at the end `x = 0`: the surface is the mean level plus
//! `a_n(t) cos(n pi x / L)`, and projecting the continuity equation on the first mode gives
//! `a'' + 2 zeta w a' + w^2 a = -(2 / A) Q'`, `w = 2 pi / T`, Merian's period
//! `T = 2 L / sqrt(g d)`. It is integrated without differentiating `Q`, in the state
//! `(a, v = a' + kappa Q)`, `kappa = 2 / A`:
//! `a' = v - kappa Q`, `v' = -2 zeta w (v - kappa Q) - w^2 a`.
//! The mode moves no volume (the mean level carries the mass balance); the level at the forcing
//! end is `mean + a` (which the weir or the inlet sees), at a probe `mean + phi a` with
//! `phi = cos(pi x_p / L)` for a probe at `x_p`. Damping `zeta` lumps bottom and wall friction.
//! Valid for small amplitudes against the depth (linear waves) and `L` long against `d`.
//! Source: Merian (1828); the modal projection is e.g. Rabinovich (2009), "Seiches and
//! harbor oscillations", in Kim (ed.), Handbook of Coastal and Ocean Engineering, ch. 9.

use plant_emulator::hydraulics::G_M_S2;

/// One mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BasinMode {
    /// Period T \[s\].
    pub period_s: f64,
    /// Damping ratio zeta \[-\].
    pub zeta: f64,
    /// Forcing gain kappa = 2 / A \[1/m^2\].
    pub kappa_per_m2: f64,
    /// The mode's shape at the probe, phi = cos(pi x_p / L) \[-\].
    pub probe_factor: f64,
}

impl BasinMode {
    /// The mode of a basin `length_m` long at depth `depth_m` \[m\] with plan area `area_m2`,
    /// Merian's period; the probe at `probe_x_m` from the forcing end.
    pub fn merian(
        length_m: f64,
        depth_m: f64,
        area_m2: f64,
        zeta: f64,
        probe_x_m: f64,
    ) -> BasinMode {
        BasinMode {
            period_s: 2.0 * length_m / (G_M_S2 * depth_m).sqrt(),
            zeta,
            kappa_per_m2: 2.0 / area_m2,
            probe_factor: (std::f64::consts::PI * probe_x_m / length_m).cos(),
        }
    }

    /// `(a', v')` in the state `(a, v)` for the flow `q_m3_s` drawn at the forcing end.
    pub fn rates(&self, s: [f64; 2], q_m3_s: f64) -> [f64; 2] {
        let w = 2.0 * std::f64::consts::PI / self.period_s;
        let da = s[1] - self.kappa_per_m2 * q_m3_s;
        [da, -2.0 * self.zeta * w * da - w * w * s[0]]
    }

    /// The state at rest under a steady flow `q_m3_s`: `a = 0`, `v = kappa Q`.
    pub fn at_rest(&self, q_m3_s: f64) -> [f64; 2] {
        [0.0, self.kappa_per_m2 * q_m3_s]
    }
}
