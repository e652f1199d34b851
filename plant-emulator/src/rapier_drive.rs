//! Offline cross-check of the lumped weir drive with a rigid-multibody model in rapier3d (f64),
//! behind the `rapier` feature. Never in the real-time loop: it allocates, and one 1 ms tick
//! is one rapier step.
//!
//! The lumped drive ([`crate::Fidelity::Reduced`]: crest = pulse count / step-per-mm;
//! [`crate::Fidelity::Full`]: eq (1) through a rigid worm and screw) has no backlash and no
//! compliance between rotor and weir. This model puts the chain in one coordinate, the crest
//! travel `x` (m), and builds it from bodies and joints:
//!
//! - a **rotor body** on a prismatic multibody joint to the ground: the rotor inertia reflected
//!   through worm and screw as an equivalent mass `m_r = J G^2`, `G = 2 pi ratio / lead`
//!   (rad/m; 39 270 rad/m nominal, so `m_r` = 2.2e-4 x 1.54e9 = 3.4e5 kg). Its joint motor is
//!   force-based: `F = k (x* - x) - c v`, capped at the pull-out force `F_max = T_n G`, with
//!   `x*` the commanded microstep position of the pulse generator (the lumped drive's own
//!   generator, tick by tick), `k = T_n Nr G^2` the small-angle stiffness of the hybrid
//!   stepper's torque curve `T = -T_n sin(Nr dth)` (eq 1 at standstill), and
//!   `c = (B + Km^2 / Rm) G^2` its viscous and iron-loss damping (eq 1);
//!   The same joint carries the end stops as limits (on the rotor, as in the lumped model) and
//!   the dry (Coulomb) friction of the lumped model's `friction_torque_n_m`, reflected,
//!   `F_f = Tc G`, as rapier's per-degree-of-freedom joint friction (a velocity constraint whose
//!   force is bounded by `F_f`);
//! - a **carriage body** (weir plate and carriage, `moving_mass_kg`) on a prismatic multibody
//!   joint to the rotor with limits `[-b/2, b/2]`: the slot that is the backlash `b` of worm and
//!   nut (rapier's 3-D build has no pin-slot joint; a prismatic joint with limits is the slot);
//! - the weir weight as the lumped model reflects it, a constant `m g / (eta_worm eta_screw)`
//!   opposing raising, applied to the carriage (world gravity is off).
//!
//! Consequence: nothing but the weight acts on the carriage across the slot, so the weight
//! keeps it on the low end of the slot: the multibody crest is the lumped crest minus `b/2`,
//! in both directions (no lost motion on reversals). Lost motion would need a friction on the
//! carriage itself larger than its weight (e.g. weir seals), which the model file does not
//! have. (An impulse joint from the multibody carriage to the ground, tried for such a guide
//! friction and for end stops on the carriage, did not hold against the multibody in rapier
//! 0.36, so both live on the multibody's own degrees of freedom.)
//!
//! Reflection of torque `T` at the motor to force at the carriage: `F = T G` (the lumped model
//! puts the gear losses in the load term only, and so does this one). Source of the drive
//! equations: Rampazzo et al. 2019 eq (1) and section 2; the backlash is not in the paper
//! (chosen here, see [`RapierDriveParams::from_plant`]).
//!
//! Validity: rigid links except the stepper's torque stiffness; small rotor-angle error (no
//! lost steps: past the pull-out force the motor saturates and keeps pulling); the time step is
//! the pulse generator's tick (1 ms nominal), against the 150 Hz rotor resonance (6.7 ms), which
//! rapier's implicit (soft-constraint) motor integrates stably but damps numerically.

use rapier3d_f64::prelude::*;

use crate::drive::{self, Drive, Pulses};
use crate::hydraulics::G_M_S2;
use crate::{Plant, Steps};

/// Parameters of the multibody drive, all in the crest coordinate (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RapierDriveParams {
    /// Rotor inertia reflected through worm and screw, kg.
    pub rotor_mass_kg: f64,
    /// Weir plate and carriage, kg.
    pub carriage_mass_kg: f64,
    /// Stepper stiffness reflected, N/m.
    pub stiffness_n_per_m: f64,
    /// Stepper damping reflected, N s/m.
    pub damping_n_s_per_m: f64,
    /// Pull-out force (motor force cap), N.
    pub pull_out_force_n: f64,
    /// Dry friction force, N.
    pub friction_force_n: f64,
    /// Constant load opposing raising (weight through the gear losses), N.
    pub load_force_n: f64,
    /// Backlash (slot length), m.
    pub backlash_m: f64,
    /// End stops, m of crest travel.
    pub travel_limits_m: [f64; 2],
    /// Time step = pulse-generator tick, s.
    pub dt_s: f64,
}

impl RapierDriveParams {
    /// The plant's drive reflected to the crest, with a backlash `backlash_mm` (not in the
    /// paper or the model file; 0.05 mm is chosen here as typical of a trapezoidal nut with a
    /// worm stage, and is the parameter this cross-check brings). A plant without a weir drive
    /// (a rig whose input is not in steps) is [`RapierDriveError::NoDrive`].
    pub fn from_plant(
        plant: &Plant,
        backlash_mm: f64,
    ) -> Result<RapierDriveParams, RapierDriveError> {
        let d = plant.drive.as_ref().ok_or(RapierDriveError::NoDrive)?;
        let s = &d.spec;
        let m = &d.motor;
        let g_rad_per_m = 2.0 * core::f64::consts::PI * s.worm_ratio / (s.lead_mm * 1e-3);
        let g2 = g_rad_per_m * g_rad_per_m;
        let km = m.torque_constant_n_m_per_a;
        Ok(RapierDriveParams {
            rotor_mass_kg: s.inertia_kg_m2 * g2,
            carriage_mass_kg: s.moving_mass_kg,
            stiffness_n_per_m: s.nominal_torque_n_m * m.rotor_teeth * g2,
            damping_n_s_per_m: (s.viscous_damping_n_m_s_per_rad
                + km * km / s.iron_loss_resistance_ohm)
                * g2,
            pull_out_force_n: s.nominal_torque_n_m * g_rad_per_m,
            friction_force_n: s.friction_torque_n_m * g_rad_per_m,
            load_force_n: s.moving_mass_kg * G_M_S2 / (s.worm_efficiency * s.screw_efficiency),
            backlash_m: backlash_mm * 1e-3,
            travel_limits_m: [s.min_travel_mm * 1e-3, s.max_travel_mm * 1e-3],
            dt_s: s.tick_s,
        })
    }
}

/// Why the multibody drive could not be built or run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RapierDriveError {
    /// The plant has no weir drive to cross-check.
    #[error("the plant has no weir drive (its model file has no [drive])")]
    NoDrive,
    /// A parameter is non-finite or out of range.
    #[error("rapier drive parameter `{0}` must be finite and positive")]
    Parameter(&'static str),
    /// rapier refused the joint chain.
    #[error("rapier refused the multibody chain")]
    Chain,
    /// The control period is not a whole number of ticks.
    #[error("control period {control_s} s is not a whole number of {tick_s} s ticks")]
    Period {
        /// Control period, s.
        control_s: f64,
        /// Tick, s.
        tick_s: f64,
    },
}

/// The multibody drive and its pulse generator.
pub struct RapierDrive {
    drive: Drive,
    params: RapierDriveParams,
    world: PhysicsWorld,
    rotor: RigidBodyHandle,
    carriage: RigidBodyHandle,
    motor: MultibodyJointHandle,
    pulses: Pulses,
    /// Travel at which the motor joint's coordinate is zero, m.
    x0_m: f64,
}

const AXIS: Vector = Vector::Z;

impl RapierDrive {
    /// At rest at `steps` (rotor and carriage at the same travel, the carriage mid-slot).
    pub fn new(
        plant: &Plant,
        params: RapierDriveParams,
        steps: Steps,
    ) -> Result<RapierDrive, RapierDriveError> {
        let p = params;
        for (v, name) in [
            (p.rotor_mass_kg, "rotor_mass_kg"),
            (p.carriage_mass_kg, "carriage_mass_kg"),
            (p.stiffness_n_per_m, "stiffness_n_per_m"),
            (p.pull_out_force_n, "pull_out_force_n"),
            (p.dt_s, "dt_s"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(RapierDriveError::Parameter(name));
            }
        }
        for (v, name) in [
            (p.damping_n_s_per_m, "damping_n_s_per_m"),
            (p.friction_force_n, "friction_force_n"),
            (p.load_force_n, "load_force_n"),
            (p.backlash_m, "backlash_m"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RapierDriveError::Parameter(name));
            }
        }
        let [lo, hi] = p.travel_limits_m;
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(RapierDriveError::Parameter("travel_limits_m"));
        }
        let d = plant.drive.as_ref().ok_or(RapierDriveError::NoDrive)?;
        let steps = d.clamp_target(steps.0);
        let x0 = steps as f64 / d.steps_per_mm * 1e-3;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = p.dt_s;
        let ground = world.insert_body(RigidBodyBuilder::fixed());
        let body = |mass: f64| {
            RigidBodyBuilder::dynamic()
                .translation(AXIS * x0)
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    mass,
                    Vector::ONE * mass,
                ))
                .lock_rotations()
                .can_sleep(false)
        };
        let rotor = world.insert_body(body(p.rotor_mass_kg));
        let carriage = world.insert_body(body(p.carriage_mass_kg));
        // Joint coordinates start at zero, so the motor joint is anchored at the start travel
        // `x0` on the ground and its set point is `x* - x0`.
        let motor_joint = PrismaticJointBuilder::new(AXIS)
            .local_anchor1(AXIS * x0)
            .limits([lo - x0, hi - x0])
            .motor_model(MotorModel::ForceBased)
            .motor_position(0.0, p.stiffness_n_per_m, p.damping_n_s_per_m)
            .motor_max_force(p.pull_out_force_n);
        let motor = world
            .insert_multibody_joint(ground, rotor, motor_joint)
            .ok_or(RapierDriveError::Chain)?;
        let half = 0.5 * p.backlash_m;
        let slot = PrismaticJointBuilder::new(AXIS).limits([-half, half]);
        world
            .insert_multibody_joint(rotor, carriage, slot)
            .ok_or(RapierDriveError::Chain)?;
        // Dry friction on the rotor's degree of freedom (MuJoCo-style `frictionloss`, a force
        // bound of a velocity constraint): where the lumped model has it, at the motor.
        let (mb, link) = world
            .multibody_joints
            .get_mut(motor)
            .ok_or(RapierDriveError::Chain)?;
        let dof = mb
            .link(link)
            .map(|l| l.assembly_id())
            .ok_or(RapierDriveError::Chain)?;
        match mb.frictions_mut().get_mut(dof) {
            Some(f) => *f = p.friction_force_n,
            None => return Err(RapierDriveError::Chain),
        }
        if let Some(b) = world.bodies.get_mut(carriage) {
            b.add_force(-AXIS * p.load_force_n, true);
        }
        Ok(RapierDrive {
            drive: d.clone(),
            params: p,
            world,
            rotor,
            carriage,
            motor,
            pulses: Pulses::at_rest(steps, d.spec.tick_s),
            x0_m: x0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &RapierDriveParams {
        &self.params
    }

    /// Crest travel of the carriage, mm.
    pub fn crest_travel_mm(&self) -> f64 {
        self.world
            .bodies
            .get(self.carriage)
            .map_or(f64::NAN, |b| b.translation().dot(AXIS) * 1e3)
    }

    /// Rotor position in the crest coordinate, mm.
    pub fn rotor_travel_mm(&self) -> f64 {
        self.world
            .bodies
            .get(self.rotor)
            .map_or(f64::NAN, |b| b.translation().dot(AXIS) * 1e3)
    }

    /// Commanded microstep position of the pulse generator, steps.
    pub fn commanded_steps(&self) -> i64 {
        let tick = self.drive.spec.tick_s;
        self.pulses.at(self.pulses.elapsed_s, tick)
    }

    /// One tick toward `target` (clamped to the end stops): the lumped drive's pulse generator
    /// advances one tick, the motor's set point moves to its position, rapier takes one step.
    pub fn tick(&mut self, target: Steps) {
        let d = &self.drive;
        let target = d.clamp_target(target.0);
        let tick = d.spec.tick_s;
        drive::advance(d, &mut self.pulses, None, target, tick, tick);
        let x_star = self.commanded_steps() as f64 / d.steps_per_mm * 1e-3 - self.x0_m;
        let p = self.params;
        if let Some((mb, link)) = self.world.multibody_joints.get_mut(self.motor) {
            if let Some(l) = mb.link_mut(link) {
                l.joint.data.set_motor_position(
                    JointAxis::LinX,
                    x_star,
                    p.stiffness_n_per_m,
                    p.damping_n_s_per_m,
                );
            }
        }
        self.world.step();
    }

    /// Follow one command per control period of `control_dt_s` (a whole number of ticks);
    /// returns the carriage's crest travel (mm) at the end of every period.
    pub fn follow(
        &mut self,
        commands: &[Steps],
        control_dt_s: f64,
    ) -> Result<Vec<f64>, RapierDriveError> {
        let tick = self.drive.spec.tick_s;
        let n = (control_dt_s / tick).round();
        if !(n >= 1.0 && (n * tick - control_dt_s).abs() < 1e-9 * control_dt_s.max(1.0)) {
            return Err(RapierDriveError::Period {
                control_s: control_dt_s,
                tick_s: tick,
            });
        }
        let mut out = Vec::with_capacity(commands.len());
        for &u in commands {
            for _ in 0..(n as u64) {
                self.tick(u);
            }
            out.push(self.crest_travel_mm());
        }
        Ok(out)
    }
}

/// FNV-1a (64 bit) over positions quantised to whole nanometres (input in mm): a digest of a
/// trajectory that is stable against the last bits of floating point.
pub fn trajectory_digest(travel_mm: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &x in travel_mm {
        let q = (x * 1e6).round() as i64;
        for b in q.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}
