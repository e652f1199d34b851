//! `tidebench design`: identify the scenario's plant with a step test and print the PI (SIMC,
//! AMIGO) and i-PI (the documented rule) parameters it gives.

use crate::error::{CliError, Status};
use crate::load;
use bench_rig::scenario::Scenario;
use bench_rig::summary::{self, BenchError};
use std::path::PathBuf;

/// `tidebench design`.
#[derive(clap::Args)]
pub struct DesignArgs {
    /// Scenario file (default: the embedded paper sinusoid).
    scenario: Option<PathBuf>,
}

/// Prints the step test and the parameters.
pub fn run(a: &DesignArgs) -> Result<Status, CliError> {
    let sc = load::scenario(a.scenario.as_deref())?;
    print!("{}", design_report(&sc)?);
    Ok(Status::Done)
}

fn design_report(sc: &Scenario) -> Result<String, BenchError> {
    let plant = summary::plant_for(sc, None)?;
    let id = summary::identify_plant(sc, &plant)?;
    let h = *sc.file.scenario.control_period_s.get_ref();
    let limits = bench_rig::run::limits_for(sc, &plant);
    let d = bench_rig::design::ipi_rule(&id, h, limits.max_rate_steps_per_s)
        .map_err(BenchError::Model)?;
    let f = id.fopdt();
    let simc = controller::tuning::simc_pi(&f, f.tau_s.max(10.0 * f.delay_s) / 4.0);
    let amigo = controller::tuning::amigo_pi(&f);
    Ok(format!(
        "step test on {} at {} cm (+{} steps at t = 0, h = {h} s):\n  \
         K = {:.4e} cm/step, tau = {:.2} s, theta = {:.2} s, b = K/tau = {:.4e} cm/(s step), noise sigma = {:.4} cm, fit rms = {:.4} cm\n\
         PI, SIMC (tau_c = tau/4): kp_steps_per_cm = {:.0}, ti_s = {:.1}\n\
         PI, AMIGO: kp_steps_per_cm = {:.0}, ti_s = {:.1}\n\
         i-PI, rule (omega_n = {:.4} rad/s, limited by {}):\n  \
         alpha_cm_per_s_step = {:.4e}\n  kp_steps_per_cm = {:.1}\n  ti_s = {:.2}\n  derivative = {{ kind = \"levant\", l_cm_per_s2 = {:.4e} }}\n",
        plant.name(), sc.operating_level_cm(), id.step_steps,
        id.gain_cm_per_step, id.tau_s, id.delay_s, id.input_gain_cm_per_s_step, id.noise_sigma_cm, id.fit_rms_cm,
        simc.kp_steps_per_cm, simc.ti_s, amigo.kp_steps_per_cm, amigo.ti_s,
        d.omega_n_rad_s, d.limited_by, d.alpha_cm_per_s_step, d.kp_steps_per_cm, d.ti_s, d.levant_l_cm_per_s2
    ))
}
