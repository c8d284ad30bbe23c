//! One robot's controller: from its assignment, its own pose, its graph
//! neighbours' poses and its proximity reading to a unicycle command (v, w).
//!
//! Per step, for a formation robot: the law of [`crate::law`] (paper or
//! guarded), the speed cap, the barrier filter of [`crate::barrier`], the
//! single-integrator to unicycle map and the wheel limit of
//! [`crate::unicycle`], and finally the forward speed certified along the
//! heading (the centre can only move along it). Positions are robot centres
//! throughout (see [`crate::unicycle`] for why).
//!
//! No allocation, no randomness, no clock: the same inputs give the same
//! command, in the `agent` process and in `coordinator trials` alike.

use crate::barrier::{Constraints, Status};
use crate::deflect;
use crate::formation_law::{FormationLaw, LawInput, LawOutput, NeighbourInput};
use crate::law;
use crate::laws::AssignedLaw;
pub use crate::params::{ControllerParams, ParamsError};
use crate::reference::Reference;
use crate::route::{ROUTE_GAIN, RouteProgress};
use crate::unicycle;
use std::sync::Arc;
use swarm_msgs::limits::MAX_NEIGHBOURS;
use swarm_msgs::{Assignment, Command, Motion, Pose, Proximity, Role};

/// Why one step's inputs were refused (the command is then (0, 0)).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error(
        "the controller parameters are invalid ({0}); the robot holds still until restarted with valid ones"
    )]
    Params(ParamsError),
    #[error(
        "the assignment is invalid ({0}); the robot holds still until the coordinator sends a valid one"
    )]
    Assignment(&'static str),
    #[error("the own pose of robot {robot} holds a non-finite number; check the simulator")]
    OwnPose { robot: u32 },
    #[error(
        "the own pose is of robot {got}, but the assignment is for robot {expected}; the pose subscription is wired to the wrong robot"
    )]
    WrongOwnRobot { expected: u32, got: u32 },
    #[error("the pose of neighbour {robot} holds a non-finite number; check the simulator")]
    NeighbourPose { robot: u32 },
    #[error(
        "neighbour slot {slot} holds robot {got}'s pose but the assignment names robot {expected}; pass poses in the order of assignment.neighbours()"
    )]
    WrongNeighbour {
        slot: usize,
        expected: u32,
        got: u32,
    },
    #[error("the proximity reading holds a non-finite number; check the simulator")]
    Proximity,
    #[error(
        "the formation law gave a non-finite velocity or command; the robot holds still this step"
    )]
    LawOutput,
}

/// The law a controller runs, shared between clones (a law is a pure
/// function of its input, so sharing it changes nothing).
#[derive(Clone)]
struct LawSlot(Arc<dyn FormationLaw>);

impl std::fmt::Debug for LawSlot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LawSlot({})", self.0.name())
    }
}

/// One step's result in detail (see [`Controller::try_command`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Linear speed, m/s.
    pub v: f64,
    /// Angular speed, rad/s.
    pub w: f64,
    /// The single-integrator velocity after the barrier filter, m/s.
    pub u: [f64; 2],
    /// What the barrier did (`None` for an idle robot).
    pub barrier: Option<Status>,
}

impl Step {
    const STILL: Step = Step {
        v: 0.0,
        w: 0.0,
        u: [0.0; 2],
        barrier: None,
    };
}

/// One robot's controller. Holds its parameters, counters and how far
/// along its route it is; every message comes in with each
/// [`Controller::command`].
#[derive(Debug, Clone)]
pub struct Controller {
    params: ControllerParams,
    law: LawSlot,
    params_error: Option<ParamsError>,
    route: RouteProgress,
    /// The motion of the formed shape, if the coordinator sent one.
    reference: Reference,
    rejected_inputs: u64,
    infeasible_steps: u64,
    last_rejection: Option<InputError>,
}

impl Controller {
    /// A controller with `params`. Invalid parameters are not a panic: every
    /// command is then (0, 0) and counts as rejected; see
    /// [`Controller::params_error`] (or call [`ControllerParams::validate`]
    /// first).
    pub fn new(params: ControllerParams) -> Self {
        Self::with_law(params, Arc::new(AssignedLaw))
    }

    /// A controller that runs `law` for a formation robot instead of the
    /// one its assignment names (the rest of the step is the same).
    pub fn with_law(params: ControllerParams, law: Arc<dyn FormationLaw>) -> Self {
        Self {
            params_error: params.validate().err(),
            law: LawSlot(law),
            params,
            route: RouteProgress::default(),
            reference: Reference::default(),
            rejected_inputs: 0,
            infeasible_steps: 0,
            last_rejection: None,
        }
    }

    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// Why the parameters were refused, if they were.
    pub fn params_error(&self) -> Option<ParamsError> {
        self.params_error
    }

    /// Steps whose inputs were refused so far (each gave (0, 0)).
    pub fn rejected_inputs(&self) -> u64 {
        self.rejected_inputs
    }

    /// Follows `motion` from now on (a path the formed shape travels
    /// along, [`crate::reference`]); a motion that does not validate is
    /// refused and the one held is kept.
    pub fn set_motion(&mut self, motion: Motion) -> Result<(), &'static str> {
        self.reference.set(motion)
    }

    /// Why the latest refused step was refused.
    pub fn last_rejection(&self) -> Option<InputError> {
        self.last_rejection
    }

    /// Steps where the barrier found no safe velocity (a robot already inside
    /// another's safety disc and boxed in) and fell back to a best effort.
    pub fn infeasible_steps(&self) -> u64 {
        self.infeasible_steps
    }

    /// The unicycle command `(v, w)` for this step: Idle gives (0, 0); a
    /// robot with waypoints of its route still ahead ([`crate::route`])
    /// drives straight at the next one through the barrier; then Park
    /// drives to `assignment.target` ([`law::go_to`], `assignment.gain` in
    /// 1/s) through the barrier; Formation runs the assignment's law, capped
    /// at `assignment.max_speed` (and the robot's top speed), through the
    /// barrier, the unicycle map and the wheel limit. Paper:
    /// [`law::paper_velocity`] with gain `assignment.gain`. Guarded:
    /// [`law::guarded_velocity`] with distance gain `assignment.gain` and
    /// `displacement_gain` for both the displacement and the target term
    /// (towards `assignment.target`, the robot's place in the placed shape);
    /// a guarded robot that hears none of its listed neighbours holds still.
    ///
    /// `neighbour_poses[i]` is the pose of `assignment.neighbours()[i]`, or
    /// `None` if it did not arrive (that term is skipped); a shorter slice
    /// counts the missing tail as `None`, extra entries are ignored.
    ///
    /// Refused inputs (see [`InputError`]) give (0, 0) and increment
    /// [`Controller::rejected_inputs`]; the output is never NaN.
    pub fn command(
        &mut self,
        assignment: &Assignment,
        own: &Pose,
        neighbour_poses: &[Option<Pose>],
        proximity: &Proximity,
    ) -> (f64, f64) {
        // No second validation here: a refused assignment's step is (0, 0)
        // anyway, and a non-finite waypoint or pose is never reached.
        if own.robot == assignment.robot {
            self.route.advance(assignment, [own.x, own.y]);
        }
        match self.try_command(assignment, own, neighbour_poses, proximity) {
            Ok(step) => {
                if step.barrier == Some(Status::Infeasible) {
                    self.infeasible_steps += 1;
                }
                (step.v, step.w)
            }
            Err(e) => {
                self.rejected_inputs += 1;
                self.last_rejection = Some(e);
                (0.0, 0.0)
            }
        }
    }

    /// The agent's answer to one tick, as the `agent` process sends it and
    /// `coordinator trials` feeds it to the physics: [`Controller::command`]
    /// for the step of `own`, stamped with that step and the assignment's
    /// epoch (which the sim reports back to the coordinator), asking for
    /// the assignment's neighbours' poses in the next sensor samples.
    pub fn answer(
        &mut self,
        assignment: &Assignment,
        own: &Pose,
        neighbour_poses: &[Option<Pose>],
        proximity: &Proximity,
    ) -> Command {
        let (v, w) = self.command(assignment, own, neighbour_poses, proximity);
        Command {
            step: own.step,
            epoch: assignment.epoch,
            v,
            w,
            robot: assignment.robot,
            ..Command::default()
        }
        .with_neighbours(assignment.neighbours().iter().map(|n| n.robot))
    }

    /// [`Controller::command`] without the counters, with the reason for a
    /// refusal and the step's detail.
    pub fn try_command(
        &self,
        assignment: &Assignment,
        own: &Pose,
        neighbour_poses: &[Option<Pose>],
        proximity: &Proximity,
    ) -> Result<Step, InputError> {
        self.check(assignment, own, neighbour_poses, proximity)?;
        let p = [own.x, own.y];
        let cap = assignment.max_speed.min(self.params.robot.max_linear_speed);
        let nominal = match (assignment.role(), self.route.waypoint(assignment)) {
            // Round stopped robots first, straight at each waypoint.
            (Some(Role::Formation | Role::Park), Some(w)) => law::go_to(p, w, ROUTE_GAIN, cap),
            (Some(Role::Formation), None) => {
                // A travelling shape: the law runs on the moved place,
                // plus the place's own velocity (crate::reference).
                // While it moves, the law sees each robot's point `lead`
                // ahead of its centre (crate::reference says why).
                let moved = self.reference.apply(assignment, own.time_s);
                let (assignment, feed_forward, lead, scale) = match &moved {
                    Some(m) => (
                        &m.assignment,
                        m.feed_forward,
                        m.lead * self.params.robot.projection_distance,
                        m.feedback_scale(),
                    ),
                    None => (assignment, [0.0; 2], 0.0, 1.0),
                };
                // Waiting to set off: face the way first (in place, near
                // the place), so no robot starts out backwards.
                if let Some(m) = &moved
                    && let Some(towards) = m.set_off
                    && let Some(w) = crate::reference::turn_in_place(
                        [own.x, own.y, own.theta],
                        m.assignment.target,
                        towards,
                    )
                {
                    return Ok(self.unicycle(own, proximity, 0.0, w));
                }
                let ahead = |q: &Pose| {
                    let (s, c) = q.theta.sin_cos();
                    [q.x + lead * c, q.y + lead * s, q.theta]
                };
                let listed = assignment.neighbours();
                let mut neighbours = [NeighbourInput::default(); MAX_NEIGHBOURS];
                for (i, (slot, n)) in neighbours.iter_mut().zip(listed).enumerate() {
                    *slot = NeighbourInput {
                        robot: n.robot,
                        pose: neighbour_poses.get(i).copied().flatten().map(|q| ahead(&q)),
                        desired_distance: n.desired_distance,
                        offset: n.offset,
                    };
                }
                let input = LawInput {
                    own: ahead(own),
                    time_s: own.time_s,
                    neighbours: &neighbours[..listed.len()],
                    proximity: proximity.readings(),
                    assignment,
                };
                match self.law.0.output(&input) {
                    LawOutput::Velocity(u) if u[0].is_finite() && u[1].is_finite() => [
                        feed_forward[0] + scale * u[0],
                        feed_forward[1] + scale * u[1],
                    ],
                    LawOutput::Unicycle { v, w } if v.is_finite() && w.is_finite() => {
                        return Ok(self.unicycle(own, proximity, v, w));
                    }
                    _ => return Err(InputError::LawOutput),
                }
            }
            (Some(Role::Park), None) => law::go_to(p, assignment.target, assignment.gain, cap),
            _ => return Ok(Step::STILL),
        };
        let sensing2 = self.params.sensing_radius * self.params.sensing_radius;
        let readings = || {
            (proximity.readings().iter())
                .map(|r| [r.dx, r.dy])
                .filter(move |d| d[0] * d[0] + d[1] * d[1] <= sensing2)
        };
        let (barrier, arena) = (&self.params.barrier, &self.params.arena);
        let constraints = Constraints::for_robot(barrier, arena, p, readings());
        let nominal = law::saturate(nominal, cap);
        let filtered =
            deflect::solve_or_slide(nominal, &constraints, readings, barrier.safety_radius, cap);
        let robot = &self.params.robot;
        let (v, w) = unicycle::si_to_uni(filtered.u, own.theta, robot.projection_distance);
        let (v, w) = unicycle::limit_wheels(v, w, robot);
        let (s, c) = own.theta.sin_cos();
        let v = constraints.clamp_along([c, s], v);
        if !(v.is_finite() && w.is_finite()) {
            // Unreachable with validated inputs; kept so no NaN ever leaves.
            return Err(InputError::OwnPose { robot: own.robot });
        }
        Ok(Step {
            v,
            w,
            u: filtered.u,
            barrier: Some(filtered.status),
        })
    }

    /// A law's own (finite) unicycle command `(v, w)` through the wheel limits and the barrier's bound on forward speed (the
    /// centre moves along the heading; [`Constraints::clamp_along`]). No
    /// speed cap beyond the robot's own: the law asked for this command.
    fn unicycle(&self, own: &Pose, proximity: &Proximity, v: f64, w: f64) -> Step {
        let p = [own.x, own.y];
        let sensing2 = self.params.sensing_radius * self.params.sensing_radius;
        let readings = (proximity.readings().iter())
            .map(|r| [r.dx, r.dy])
            .filter(move |d| d[0] * d[0] + d[1] * d[1] <= sensing2);
        let constraints =
            Constraints::for_robot(&self.params.barrier, &self.params.arena, p, readings);
        let (v, w) = unicycle::limit_wheels(v, w, &self.params.robot);
        let (s, c) = own.theta.sin_cos();
        let v = constraints.clamp_along([c, s], v);
        Step {
            v,
            w,
            u: [v * c, v * s],
            barrier: None,
        }
    }

    fn check(
        &self,
        assignment: &Assignment,
        own: &Pose,
        neighbour_poses: &[Option<Pose>],
        proximity: &Proximity,
    ) -> Result<(), InputError> {
        if let Some(e) = self.params_error {
            return Err(InputError::Params(e));
        }
        assignment.validate().map_err(InputError::Assignment)?;
        if !own.is_finite() {
            return Err(InputError::OwnPose { robot: own.robot });
        }
        if own.robot != assignment.robot {
            return Err(InputError::WrongOwnRobot {
                expected: assignment.robot,
                got: own.robot,
            });
        }
        for (slot, (n, pose)) in assignment
            .neighbours()
            .iter()
            .zip(neighbour_poses)
            .enumerate()
        {
            let Some(pose) = pose else { continue };
            if !pose.is_finite() {
                return Err(InputError::NeighbourPose { robot: n.robot });
            }
            if pose.robot != n.robot {
                return Err(InputError::WrongNeighbour {
                    slot,
                    expected: n.robot,
                    got: pose.robot,
                });
            }
        }
        if !proximity
            .readings()
            .iter()
            .all(|r| r.dx.is_finite() && r.dy.is_finite())
        {
            return Err(InputError::Proximity);
        }
        Ok(())
    }
}
