//! The free-run levels of the flume's hydraulics over one experiment, for up to
//! [`MAX_LANES`] parameter vectors at once (a Jacobian's columns), and how far a run must go.
//!
//! Each lane's numbers are those of a lone run ([`step_lanes`] keeps each lane's arithmetic that
//! of [`step`]); running lanes together only lets the processor overlap their dependency
//! chains. A run to [`Horizon::Train`] stops after the experiment's last training sample: the
//! hydraulics are causal (a level depends on earlier crests and levels only), so every sample up
//! to there is the same to the bit as in a run over the whole record, and the samples after it
//! are NaN.

use plant_emulator::hydraulics::orifice_flow_m3_s;

use super::hydraulics::{
    inlet_q, step, step_lanes, weir_q, FlumeConsts, FlumeEffects, FlumeState, Lane, MAX_LANES,
};
use crate::error::SimError;
use crate::model::{Experiment, Horizon};

/// Simulated levels \[cm\] of one experiment and the flows that force the seiche modes.
#[derive(Clone)]
pub(super) struct Levels {
    pub lagoon_cm: Vec<f64>,
    pub sea_cm: Vec<f64>,
    pub weir_q: Vec<f64>,
    pub inlet_q: Vec<f64>,
}

/// One lane's inputs: constants, effects, the initial sea and lagoon levels \[m\] of the first
/// experiment's first segment, and the crest trajectory \[mm\].
pub(super) struct LaneIn<'a> {
    pub consts: &'a FlumeConsts,
    pub effects: &'a FlumeEffects,
    pub initial_m: (f64, f64),
    pub crest_mm: &'a [f64],
}

/// The longest gap, in sample periods (the period before it), that the hydraulics run through
/// instead of restarting from the measured levels (chosen: a few damaged rows, not a pause).
/// The last step before the gap spans it (the crest moves from the last command before it to
/// the first after it); a restart would instead take the lagoon's slow level from one noisy
/// reading and carry that error for minutes.
pub const MAX_BRIDGED_GAP_PERIODS: f64 = 10.0;

/// Whether the gap before sample `k` (a segment start) is bridged.
fn bridges(ex: &Experiment, k: usize) -> bool {
    k >= 2 && {
        let (gap, period) = (ex.t_s[k] - ex.t_s[k - 1], ex.t_s[k - 1] - ex.t_s[k - 2]);
        period > 0.0 && gap <= MAX_BRIDGED_GAP_PERIODS * period
    }
}

/// Where the run of experiment `ex` ends.
fn end_of(ex: &Experiment, horizon: Horizon) -> usize {
    match horizon {
        Horizon::All => ex.len(),
        Horizon::Train => ex.train_end(),
    }
}

/// The settings of a run that every lane shares.
pub(super) struct Run<'a> {
    pub ex: &'a Experiment,
    /// Whether this is the first experiment (its first segment starts from the lanes'
    /// `initial_m`; every other segment from the measured levels or the bridged state).
    pub first: bool,
    /// Index of the sea probe among `ex.y`, if mapped.
    pub sea_index: Option<usize>,
    pub substeps: usize,
    pub horizon: Horizon,
}

/// Free-run the hydraulics of `run` for each of `lanes` (at most [`MAX_LANES`]).
pub(super) fn levels_lanes(run: &Run, lanes: &[&LaneIn]) -> Vec<Result<Levels, SimError>> {
    let ex = run.ex;
    let (n, m) = (ex.len(), lanes.len().min(MAX_LANES));
    let end = end_of(ex, run.horizon);
    let mut lv: Vec<Levels> = (0..m).map(|l| empty(n, lanes[l].effects)).collect();
    let mut failed: [Option<usize>; MAX_LANES] = [None; MAX_LANES];
    let hl: Vec<Lane> = lanes[..m]
        .iter()
        .map(|l| Lane {
            c: l.consts,
            e: l.effects,
        })
        .collect();
    let mut head_m: [f64; MAX_LANES] = [0.0; MAX_LANES];
    for l in 0..m {
        head_m[l] = lanes[l].initial_m.0 - lanes[l].initial_m.1;
    }
    let mut before: Option<[FlumeState; MAX_LANES]> = None;
    for s in 0..ex.segment_starts.len() {
        let r = ex.segment(s);
        if r.start >= end {
            break;
        }
        let mut st = match before.filter(|_| bridges(ex, r.start)) {
            Some(st) => st,
            None => std::array::from_fn(|l| {
                lanes
                    .get(l)
                    .map(|ln| segment_start(run, ln, s, r.start, head_m[l]))
                    .unwrap_or(FlumeState {
                        sea_m: 0.0,
                        lagoon_m: 0.0,
                        inlet_m3_s: 0.0,
                    })
            }),
        };
        let mut prev: [f64; MAX_LANES] =
            std::array::from_fn(|l| lanes.get(l).map(|ln| ln.crest_mm[r.start]).unwrap_or(0.0));
        for k in r.start..r.end.min(end) {
            for l in 0..m {
                record(&mut lv[l], &hl[l], &st[l], prev[l], k);
            }
            let next: [f64; MAX_LANES] = std::array::from_fn(|l| {
                lanes
                    .get(l)
                    .map(|ln| ln.crest_mm[(k + 1).min(n - 1)])
                    .unwrap_or(0.0)
            });
            let h = ex.dt_s(k) / run.substeps as f64;
            for j in 0..run.substeps {
                let a = crest_at(lanes, &prev, &next, j, run.substeps);
                let b = crest_at(lanes, &prev, &next, j + 1, run.substeps);
                if m == 1 {
                    step(hl[0].c, hl[0].e, &mut st[0], a[0], b[0], h);
                } else {
                    step_lanes(&hl, &mut st[..m], &a[..m], &b[..m], h);
                }
            }
            prev = next;
            for l in 0..m {
                let ok =
                    st[l].sea_m.is_finite() && st[l].lagoon_m.is_finite() && st[l].sea_m >= 0.0;
                if !ok && failed[l].is_none() {
                    failed[l] = Some(k);
                }
            }
            if failed[..m].iter().all(Option::is_some) {
                break;
            }
        }
        for l in 0..m {
            head_m[l] = st[l].sea_m - st[l].lagoon_m;
        }
        before = Some(st);
        if failed[..m].iter().all(Option::is_some) {
            break;
        }
    }
    lv.into_iter()
        .zip(failed)
        .map(|(v, f)| match f {
            Some(sample) => Err(SimError::NonFinite {
                quantity: "flume level",
                sample,
            }),
            None => Ok(v),
        })
        .collect()
}

/// Each lane's crest height \[m\] at sub-step `j` of `substeps` between the crests `prev` and
/// `next` \[mm\] (linear in time; the arithmetic of the lone run, to the bit).
fn crest_at(
    lanes: &[&LaneIn],
    prev: &[f64; MAX_LANES],
    next: &[f64; MAX_LANES],
    j: usize,
    substeps: usize,
) -> [f64; MAX_LANES] {
    std::array::from_fn(|l| {
        lanes.get(l).map_or(0.0, |ln| {
            let mm = prev[l] + (next[l] - prev[l]) * j as f64 / substeps as f64;
            ln.consts.crest_at_zero_m + mm * 1e-3
        })
    })
}

/// Levels of `n` samples, NaN until written (the seiche's flows only where a mode is on).
fn empty(n: usize, e: &FlumeEffects) -> Levels {
    let on = |k: f64| {
        if k != 0.0 {
            vec![f64::NAN; n]
        } else {
            Vec::new()
        }
    };
    Levels {
        lagoon_cm: vec![f64::NAN; n],
        sea_cm: vec![f64::NAN; n],
        weir_q: on(e.seiche.kappa_per_m2),
        inlet_q: on(e.lagoon_seiche.kappa_per_m2),
    }
}

/// Write sample `k` of the levels (and the seiches' forcing flows) from state `st` with the
/// crest at `crest_mm`.
fn record(lv: &mut Levels, ln: &Lane, st: &FlumeState, crest_mm: f64, k: usize) {
    lv.lagoon_cm[k] = st.lagoon_m * 100.0;
    lv.sea_cm[k] = st.sea_m * 100.0;
    if !lv.weir_q.is_empty() {
        lv.weir_q[k] = weir_q(ln.c, ln.e, st.sea_m, ln.c.crest_at_zero_m + crest_mm * 1e-3);
    }
    if !lv.inlet_q.is_empty() {
        lv.inlet_q[k] = inlet_q(ln.c, ln.e, st);
    }
}

/// The state a segment starts from when it is not bridged: the lane's initial levels for the
/// first experiment's first segment, else the measured levels (the sea from the lagoon and the
/// last head when no sea probe is mapped), with the orifice's static flow.
fn segment_start(run: &Run, ln: &LaneIn, s: usize, k: usize, head_m: f64) -> FlumeState {
    let (sea, lag) = if run.first && s == 0 {
        ln.initial_m
    } else {
        let lag = run.ex.y[0][k] * 0.01;
        let sea = run
            .sea_index
            .map(|i| run.ex.y[i][k] * 0.01)
            .unwrap_or(lag + head_m);
        (sea, lag)
    };
    let c = ln.consts;
    FlumeState {
        sea_m: sea,
        lagoon_m: lag,
        inlet_m3_s: orifice_flow_m3_s(c.inlet_area_m2, sea - lag, c.laminar_head_m),
    }
}
