//! The built-in laws as [`FormationLaw`]s: the paper's distance law, the
//! guarded law, and "assigned", which runs the one the assignment names
//! (the default); and the registry of every law `agent --law NAME` knows,
//! with the example written from scratch ([`rendezvous`], a tutorial in
//! `examples/laws/rendezvous.rs`). The equations are in [`crate::law`].

use crate::formation_law::{FormationLaw, LawInput, LawOutput, NeighbourInput};
use crate::law::{self, NeighbourTerm};
use std::sync::Arc;
use swarm_msgs::Law;

// The example law, kept with the examples so it reads as one; a law of your
// own goes the same way (a `mod` line, its name in NAMES, an arm in by_name).
#[path = "../../examples/laws/rendezvous.rs"]
pub mod rendezvous;

fn terms(neighbours: &[NeighbourInput]) -> impl Iterator<Item = NeighbourTerm> + '_ {
    neighbours.iter().map(|n| NeighbourTerm {
        position: n.position(),
        desired_distance: n.desired_distance,
        offset: n.offset,
    })
}

/// The paper's law, [`law::paper_velocity`] with gain `assignment.gain`:
/// `dp_i/dt = -k sum_j (|p_i - p_j|^2 - d_ij^2)(p_i - p_j)`.
#[derive(Debug, Clone, Copy, Default)]
pub struct PaperLaw;

impl FormationLaw for PaperLaw {
    fn name(&self) -> &str {
        "paper"
    }
    fn output(&self, input: &LawInput<'_>) -> LawOutput {
        LawOutput::Velocity(law::paper_velocity(
            input.position(),
            terms(input.neighbours),
            input.assignment.gain,
        ))
    }
}

/// The guarded law, [`law::guarded_velocity`]: distance gain
/// `assignment.gain`, displacement and target gain
/// `assignment.displacement_gain`, target `assignment.target`. A robot that
/// hears none of its listed neighbours holds still rather than drive on its
/// own (a lost link).
#[derive(Debug, Clone, Copy, Default)]
pub struct GuardedLaw;

impl FormationLaw for GuardedLaw {
    fn name(&self) -> &str {
        "guarded"
    }
    fn output(&self, input: &LawInput<'_>) -> LawOutput {
        let heard =
            input.neighbours.is_empty() || input.neighbours.iter().any(|n| n.pose.is_some());
        if !heard {
            return LawOutput::Velocity([0.0; 2]);
        }
        let a = input.assignment;
        LawOutput::Velocity(law::guarded_velocity(
            input.position(),
            a.target,
            terms(input.neighbours),
            a.gain,
            a.displacement_gain,
            a.displacement_gain,
        ))
    }
}

/// The law the assignment names ([`Law`]): guarded or paper.
#[derive(Debug, Clone, Copy, Default)]
pub struct AssignedLaw;

impl FormationLaw for AssignedLaw {
    fn name(&self) -> &str {
        "assigned"
    }
    fn output(&self, input: &LawInput<'_>) -> LawOutput {
        match input.assignment.law() {
            Some(Law::Guarded) => GuardedLaw.output(input),
            _ => PaperLaw.output(input),
        }
    }
}

/// The names [`by_name`] knows (`agent --law NAME`).
pub const NAMES: [&str; 4] = ["assigned", "paper", "guarded", "rendezvous"];

/// The built-in law called `name`.
pub fn by_name(name: &str) -> Option<Arc<dyn FormationLaw>> {
    match name {
        "assigned" => Some(Arc::new(AssignedLaw)),
        "paper" => Some(Arc::new(PaperLaw)),
        "guarded" => Some(Arc::new(GuardedLaw)),
        "rendezvous" => Some(Arc::new(rendezvous::RendezvousLaw::default())),
        _ => None,
    }
}

/// `name` if [`by_name`] knows it; otherwise a message listing the names
/// it knows (a command-line value parser: `agent --law`,
/// `coordinator run --agent-law`).
pub fn known_name(name: &str) -> Result<String, String> {
    if by_name(name).is_some() {
        Ok(name.to_string())
    } else {
        Err(format!(
            "no law is called {name:?}; the laws are: {} (a law of your own: see \
             examples/laws/rendezvous.rs)",
            NAMES.join(", ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_msgs::{Assignment, Neighbour, Role};

    fn input_parts() -> (Assignment, Vec<NeighbourInput>) {
        let mut a = Assignment::idle(0);
        a.epoch = 1;
        a.role = Role::Formation as u32;
        a.gain = 10.0;
        a.displacement_gain = 1.5;
        a.max_speed = 0.15;
        a.target = [0.2, -0.1];
        a.neighbour_count = 2;
        a.neighbours[0] = Neighbour {
            robot: 1,
            _reserved: 0,
            desired_distance: 0.5,
            offset: [-0.5, 0.0],
        };
        a.neighbours[1] = Neighbour {
            robot: 2,
            _reserved: 0,
            desired_distance: 0.4,
            offset: [0.0, -0.4],
        };
        let n = vec![
            NeighbourInput {
                robot: 1,
                pose: Some([0.9, 0.1, 0.3]),
                desired_distance: 0.5,
                offset: [-0.5, 0.0],
            },
            NeighbourInput {
                robot: 2,
                pose: Some([0.1, 0.7, -1.0]),
                desired_distance: 0.4,
                offset: [0.0, -0.4],
            },
        ];
        (a, n)
    }

    #[test]
    fn the_built_in_laws_give_the_equations_bit_for_bit() {
        let (a, n) = input_parts();
        let own = [0.05, -0.2, 0.4];
        let p = [own[0], own[1]];
        let t = |n: &[NeighbourInput]| terms(n).collect::<Vec<_>>();
        let input = LawInput {
            own,
            time_s: 0.0,
            neighbours: &n,
            proximity: &[],
            assignment: &a,
        };
        assert_eq!(
            PaperLaw.output(&input),
            LawOutput::Velocity(law::paper_velocity(p, t(&n), 10.0))
        );
        let guarded = law::guarded_velocity(p, a.target, t(&n), 10.0, 1.5, 1.5);
        assert_eq!(GuardedLaw.output(&input), LawOutput::Velocity(guarded));
        let mut b = a;
        b.law = Law::Guarded as u32;
        let input = LawInput {
            assignment: &b,
            ..input
        };
        assert_eq!(AssignedLaw.output(&input), LawOutput::Velocity(guarded));
        assert_ne!(PaperLaw.output(&input), LawOutput::Velocity(guarded));
    }

    #[test]
    fn a_guarded_robot_that_hears_no_neighbour_holds_still() {
        let (a, mut n) = input_parts();
        for x in &mut n {
            x.pose = None;
        }
        let input = LawInput {
            own: [0.0, 0.0, 0.0],
            time_s: 0.0,
            neighbours: &n,
            proximity: &[],
            assignment: &a,
        };
        assert_eq!(GuardedLaw.output(&input), LawOutput::Velocity([0.0; 2]));
        // Its target alone would have pulled it.
        let alone = LawInput {
            neighbours: &[],
            ..input
        };
        assert_ne!(GuardedLaw.output(&alone), LawOutput::Velocity([0.0; 2]));
    }

    #[test]
    fn every_name_is_known_and_no_other() {
        for name in NAMES {
            assert_eq!(
                by_name(name).map(|l| l.name().to_string()),
                Some(name.into())
            );
        }
        assert!(by_name("nope").is_none());
        let refused = known_name("nope").unwrap_err();
        for name in NAMES {
            assert!(refused.contains(name), "{refused}");
        }
    }
}
