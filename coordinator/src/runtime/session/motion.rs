//! The session's side of a travelling shape (docs/path.md): one
//! [`Motion`] on the swarm-wide `motion` service, once per motion, for the
//! formation in force under a new assignment epoch ([`Session::send_motion`],
//! `run --path` in lockstep), or a new motion of the epoch in force
//! ([`Session::publish_motion`], the sketch page's Go and drag: each
//! replaces the one the agents hold).

use super::{Session, SessionError};
use swarm_msgs::ipc::port_error;
use swarm_msgs::{Motion, SimCommand};

impl Session {
    /// Sets the formation in force moving: the same places, graph and roles
    /// under a new epoch, with `motion(epoch)` published first, so that an
    /// agent holds the motion by the time it takes the epoch. Waits until
    /// every responsive agent acts on it (in lockstep with the sim paused:
    /// every live one), then lets the sim run. Returns the motion's epoch,
    /// or None when an agent died meanwhile: the swarm is then re-formed
    /// without it, where it stands, and the motion is not made.
    pub fn send_motion(
        &mut self,
        motion: impl FnOnce(u64) -> Motion,
    ) -> Result<Option<u64>, SessionError> {
        let Some(mut formation) = self.formation.clone() else {
            return Err(SessionError::Formation(
                planner::formation::FormationError::NoTargets,
            ));
        };
        self.open_motion()?;
        self.epoch += 1;
        let epoch = self.epoch;
        if let Some(publisher) = &self.motion
            && let Err(e) = publisher.send_copy(motion(epoch))
        {
            tracing::warn!("motion of epoch {epoch} not sent: {e:?}");
        }
        // The places are reached: no robot drives its route again.
        formation.routes.clear();
        formation.epoch = epoch;
        let assignments = formation.assignments(epoch, self.launch.robots);
        for a in &assignments {
            self.ports.assign(a);
        }
        let held = self.launch.mode == "lockstep" && self.last.status.paused == 1;
        if !self.wait_for_epoch(epoch, &assignments, held)? {
            self.reform()?;
            return Ok(None);
        }
        self.formation = Some(formation);
        if !(self.last.status.paused == 1 && self.schedule.due(self.last.status.time_s)) {
            self.ports.control(SimCommand::Run);
        }
        Ok(Some(epoch))
    }

    /// Publishes `motion` for the formation in force, which must be of its
    /// epoch: every agent replaces the motion it holds with it (the
    /// service keeps only the newest, for an agent that starts later). No
    /// new epoch, no wait: the motion's samples up to the moment it is
    /// sent must agree with the one it replaces (the page's drags and Go
    /// start from where the reference stands), so an agent that takes it
    /// a step late sees no jump.
    pub fn publish_motion(&mut self, motion: Motion) -> Result<(), SessionError> {
        self.open_motion()?;
        if let Some(publisher) = &self.motion
            && let Err(e) = publisher.send_copy(motion)
        {
            tracing::warn!("motion of epoch {} not sent: {e:?}", motion.epoch);
        }
        Ok(())
    }

    /// Opens the `motion` publisher, once.
    fn open_motion(&mut self) -> Result<(), SessionError> {
        if self.motion.is_none() {
            let names = self.ports.names.clone();
            let publisher = swarm_msgs::ipc::motion(&self.ports.node, &names)
                .map_err(swarm_msgs::ipc::PortsError::from)?
                .publisher_builder()
                .create()
                .map_err(port_error(
                    "publisher",
                    names.motion(),
                    "Only one coordinator may drive a swarm: is another `coordinator run` using this --swarm name?",
                ))?;
            self.motion = Some(publisher);
        }
        Ok(())
    }
}
