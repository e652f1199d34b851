//! The recording both concealed suites write: one row per control period (command, inlet
//! probe, weir potentiometer, sea probe) and its CSV form, the columns `tidebench diagnose` maps.

/// The column mapping of this CSV for `tidebench diagnose --columns` (every port mapped).
pub const COLUMNS: &str = "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]";

/// A recording: one row per control period, at the nominal sample times.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Nominal sample time t_k \[s\].
    pub t_s: Vec<f64>,
    /// Command the controller sent \[steps\].
    pub u_steps: Vec<f64>,
    /// Inlet probe \[cm\].
    pub probe_inlet_cm: Vec<f64>,
    /// Weir potentiometer \[mm\].
    pub weir_pot_mm: Vec<f64>,
    /// Sea probe \[cm\].
    pub probe_sea_cm: Vec<f64>,
}

impl Recording {
    /// CSV text with header `t_s,u_steps,probe_inlet_cm,weir_pot_mm,probe_sea_cm`, floats in
    /// their shortest round-trip form.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t_s,u_steps,probe_inlet_cm,weir_pot_mm,probe_sea_cm\n");
        for k in 0..self.t_s.len() {
            s.push_str(&format!(
                "{},{},{},{},{}\n",
                self.t_s[k],
                self.u_steps[k],
                self.probe_inlet_cm[k],
                self.weir_pot_mm[k],
                self.probe_sea_cm[k]
            ));
        }
        s
    }
}
