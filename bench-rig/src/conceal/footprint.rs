//! How large a hidden effect is where it is recorded: its footprint, the RMS difference between
//! the case's recording and the same case with nothing hidden (same drift, same seeds, so the
//! same noise and jitter), per channel, in units of the channel's noise sigma (the model
//! file's: probes `noise_sigma_cm`, potentiometer `noise_sigma_mm`). Closed loop: the PI
//! reacts to the effect, so this is what the effect leaves on the record, not its open-loop
//! size. For the Saint-Venant nuisance "nothing hidden" is the two-volume plant; for the
//! compliant coupling the rigid one.

use super::cases::{role_name, Case, Hidden, Role};
use super::{generate, Bench, ConcealError, Recording};

/// The recorded channels the footprint is measured on, in column order.
pub const CHANNELS: [&str; 3] = ["probe_inlet", "weir_pot", "probe_sea"];

/// One case's footprint.
#[derive(Clone, Debug, PartialEq)]
pub struct Footprint {
    /// Case name.
    pub case: String,
    /// What the case is for.
    pub role: Role,
    /// RMS difference / noise sigma on (inlet probe, potentiometer, sea probe).
    pub noise_units: [f64; 3],
}

impl Footprint {
    /// Index into [`CHANNELS`] of the most affected channel.
    pub fn most_affected(&self) -> usize {
        (0..3)
            .max_by(|&a, &b| self.noise_units[a].total_cmp(&self.noise_units[b]))
            .unwrap_or(0)
    }
}

fn rms_difference(a: &[f64], b: &[f64]) -> Result<f64, ConcealError> {
    if a.is_empty() || a.len() != b.len() {
        return Err(ConcealError::Setup(format!(
            "footprint: recordings of {} and {} rows",
            a.len(),
            b.len()
        )));
    }
    let s: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    Ok((s / a.len() as f64).sqrt())
}

/// The footprint of `case` against `plain` (its recording with nothing hidden).
pub fn against(b: &Bench, with: &Recording, plain: &Recording) -> Result<[f64; 3], ConcealError> {
    let k = b.constants();
    Ok([
        rms_difference(&with.probe_inlet_cm, &plain.probe_inlet_cm)? / k.probe_inlet.sigma,
        rms_difference(&with.weir_pot_mm, &plain.weir_pot_mm)? / k.weir_pot.sigma,
        rms_difference(&with.probe_sea_cm, &plain.probe_sea_cm)? / k.probe_sea.sigma,
    ])
}

/// The footprint of one case (two recordings).
pub fn footprint(b: &Bench, case: &Case) -> Result<Footprint, ConcealError> {
    let with = generate(b, case)?;
    if case.hidden == Hidden::None {
        // the same case: zero by definition (determinism is tested on its own)
        return Ok(Footprint {
            case: case.name.clone(),
            role: case.role,
            noise_units: [0.0; 3],
        });
    }
    let mut plain = case.clone();
    plain.hidden = Hidden::None;
    let without = generate(b, &plain)?;
    Ok(Footprint {
        case: case.name.clone(),
        role: case.role,
        noise_units: against(b, &with, &without)?,
    })
}

/// The footprints of `cases` (their order kept), computed on `threads` threads.
pub fn footprint_table(
    b: &Bench,
    cases: &[Case],
    threads: usize,
) -> Result<Vec<Footprint>, ConcealError> {
    let threads = threads.clamp(1, cases.len().max(1));
    let mut out: Vec<Option<Result<Footprint, ConcealError>>> = Vec::new();
    out.resize_with(cases.len(), || None);
    std::thread::scope(|s| {
        let chunks: Vec<_> = out
            .chunks_mut(cases.len().div_ceil(threads).max(1))
            .zip(cases.chunks(cases.len().div_ceil(threads).max(1)))
            .collect();
        for (slots, cs) in chunks {
            s.spawn(move || {
                for (slot, c) in slots.iter_mut().zip(cs) {
                    *slot = Some(footprint(b, c));
                }
            });
        }
    });
    out.into_iter()
        .map(|r| r.unwrap_or_else(|| Err(ConcealError::Setup("footprint not computed".into()))))
        .collect()
}

/// The table in markdown: case, role, the three footprints, the most affected channel.
pub fn markdown(rows: &[Footprint]) -> String {
    let mut s = String::from(
        "| case | role | probe_inlet | weir_pot | probe_sea | most affected |\n|---|---|---:|---:|---:|---|\n",
    );
    for r in rows {
        let u = r.noise_units;
        let most = if u.iter().all(|v| *v == 0.0) {
            "-"
        } else {
            CHANNELS[r.most_affected()]
        };
        s.push_str(&format!(
            "| {} | {} | {:.2} | {:.2} | {:.2} | {most} |\n",
            r.case,
            role_name(r.role),
            u[0],
            u[1],
            u[2],
        ));
    }
    s
}
