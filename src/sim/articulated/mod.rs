//! The robot's physics step built for one articulated body on its ground, outside rapier's
//! general pipeline (no broad phase, islands, user-change tracking or solver graph):
//! rapier's multibody dynamics called directly ([`Multibody::begin_step`], a vendored
//! entry point), ground contacts from parry ([`contacts`]), and a contact and joint-limit
//! solve for the one body ([`solve`]).
//!
//! It computes what rapier's pipeline computes for this world, in the same order
//! (docs/simulator.md, "Step path"): one substep of length dt, whose velocity stage adds
//! dt·M⁻¹(τ − c) to the velocities, builds the joint-limit rows and the contact rows (one
//! normal and two friction rows per point, soft normal rows after Box2D v3's soft step),
//! warm-starts the contacts, solves the limits then the contact normals with their bias,
//! integrates the positions with that velocity, then solves the limits, normals and friction
//! again without bias or softness (the relax sweep) for the velocity the step ends with.

pub mod contacts;
pub mod solve;

use rapier3d::math::{DVector, Real};
use rapier3d::prelude::{MultibodyJointHandle, PhysicsWorld};

use contacts::GroundContacts;
use solve::{ContactRows, LimitRows};

/// The step's persistent state (the contacts' warm starts live in the manifolds) and its
/// scratch buffers.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct ArticulatedStep {
    pub contacts: GroundContacts,
    multibody: MultibodyJointHandle,
    /// Whether the link poses are known to be current (false after construction, a
    /// restore or a reset, until the next step checks them).
    #[serde(skip)]
    kinematics_checked: bool,
    #[serde(skip)]
    scratch: Scratch,
}

/// Buffers reused from step to step.
#[derive(Default)]
struct Scratch {
    /// The solver's generalised velocity, and the velocity stage's increment dt·a.
    v: DVector,
    incr: DVector,
    limits: LimitRows,
    contacts: ContactRows,
}

impl ArticulatedStep {
    /// `multibody`: any joint of the robot's multibody.
    pub fn new(contacts: GroundContacts, multibody: MultibodyJointHandle) -> ArticulatedStep {
        ArticulatedStep {
            contacts,
            multibody,
            kinematics_checked: false,
            scratch: Scratch::default(),
        }
    }

    /// Finds the contacts at the current poses without advancing time (after a reset,
    /// which also moved the bodies).
    pub fn refresh_contacts(&mut self, world: &PhysicsWorld) {
        let prediction = world.integration_parameters.prediction_distance();
        self.contacts
            .update(&world.bodies, &world.colliders, prediction, None);
        self.kinematics_checked = false;
    }

    /// Advances `world` by one step of `world.integration_parameters.dt`. Long because it is
    /// the step's one sequence of stages, each a call, in rapier's order.
    pub fn step(&mut self, world: &mut PhysicsWorld) {
        let params = world.integration_parameters;
        assert_eq!(
            params.num_solver_iterations, 1,
            "the articulated step runs one substep (sim.solver_iterations = 1)"
        );
        let dt: Real = params.dt;
        let (mb, _) = world
            .multibody_joints
            .get_mut_internal(self.multibody)
            .expect("the robot's multibody");
        if !self.kinematics_checked {
            mb.ensure_kinematics(&mut world.bodies);
            self.kinematics_checked = true;
        }
        let recycle_m = if params.contact_recycling {
            params.contact_recycle_distance()
        } else {
            0.0
        };
        self.contacts.update(
            &world.bodies,
            &world.colliders,
            params.prediction_distance(),
            Some(recycle_m),
        );
        let (mb, _) = world
            .multibody_joints
            .get_mut_internal(self.multibody)
            .expect("the robot's multibody");
        mb.begin_step(dt, world.gravity, &mut world.bodies);

        // Velocity stage: v + dt·a, as rapier forms it (an increment, then a sum).
        let s = &mut self.scratch;
        let n = mb.ndofs();
        if s.v.nrows() != n {
            s.v = DVector::zeros(n);
            s.incr = DVector::zeros(n);
        }
        s.incr.axpy(dt, &mb.generalized_acceleration(), 0.0);
        s.v.copy_from(&mb.generalized_velocity());
        s.v += &s.incr;

        s.limits.build(&params, mb);
        s.contacts
            .build(&params, mb, &world.bodies, &self.contacts.solver);
        s.contacts.warm_start(&mut s.v);

        // Biased sweep: limits, then contact normals.
        s.limits.solve(&mut s.v);
        s.contacts.solve(&mut s.v, false);

        mb.integrate_step(s.v.as_slice(), dt, &mut world.bodies);

        // Relax sweep: no bias, no softness; normals, then friction.
        s.limits.remove_bias();
        s.contacts.remove_bias_and_softness();
        s.limits.solve(&mut s.v);
        s.contacts.solve(&mut s.v, true);

        mb.generalized_velocity_mut().copy_from(&s.v);
        s.contacts.write_back(&mut self.contacts);
    }
}
