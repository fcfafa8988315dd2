//! The simulator's in-process world channel: the station asks the render thread
//! to change the world — place the people of a target photo, remove them — over an mpsc,
//! between two frames. Nothing here touches the wire protocol: what the station then sees
//! of the new people still comes through the video stream like everything else.

use super::world::{PlacedPerson, Scenario, WorldError};
use super::SimError;
use std::sync::mpsc;
use std::sync::Arc;
use tokio::sync::oneshot;

/// A change of the world, applied by the render thread before its next frame.
#[derive(Debug)]
pub enum WorldRequest {
    /// Replace the placed people by these ([`super::world::World::place`]).
    Place(Vec<PlacedPerson>, oneshot::Sender<Result<(), WorldError>>),
    /// Remove every placed person.
    Clear(oneshot::Sender<Result<(), WorldError>>),
    /// Names of the placed people.
    Placed(oneshot::Sender<Vec<String>>),
}

/// A cloneable handle on the world channel of one running simulator.
#[derive(Debug, Clone)]
pub struct WorldControl {
    tx: mpsc::Sender<WorldRequest>,
    scenario: Arc<Scenario>,
}

impl WorldControl {
    /// A handle over `tx` for a world built from `scenario`.
    pub(super) fn new(tx: mpsc::Sender<WorldRequest>, scenario: Arc<Scenario>) -> Self {
        WorldControl { tx, scenario }
    }

    /// The scenario the world was built from (paths of placed people are planned in it).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Replace the placed people by `people`; resolves once the render thread applied it
    /// (or refused it: the world is then unchanged).
    pub async fn place(&self, people: Vec<PlacedPerson>) -> Result<(), SimError> {
        let (reply, rx) = oneshot::channel();
        self.send(WorldRequest::Place(people, reply))?;
        rx.await
            .map_err(|_| stopped())?
            .map_err(|e| SimError::Scene(e.to_string()))
    }

    /// Remove every placed person (the scenario's own target is the target again).
    pub async fn clear(&self) -> Result<(), SimError> {
        let (reply, rx) = oneshot::channel();
        self.send(WorldRequest::Clear(reply))?;
        rx.await
            .map_err(|_| stopped())?
            .map_err(|e| SimError::Scene(e.to_string()))
    }

    /// Names of the people placed now, in world order.
    pub async fn placed(&self) -> Result<Vec<String>, SimError> {
        let (reply, rx) = oneshot::channel();
        self.send(WorldRequest::Placed(reply))?;
        rx.await.map_err(|_| stopped())
    }

    fn send(&self, r: WorldRequest) -> Result<(), SimError> {
        self.tx.send(r).map_err(|_| stopped())
    }
}

fn stopped() -> SimError {
    SimError::Config("the simulator's render thread has stopped".into())
}

/// Apply every waiting request to `world` (the render thread, between frames).
pub(super) fn apply_pending(rx: &mpsc::Receiver<WorldRequest>, world: &mut super::world::World) {
    while let Ok(r) = rx.try_recv() {
        match r {
            WorldRequest::Place(people, reply) => {
                let _ = reply.send(world.place(people));
            }
            WorldRequest::Clear(reply) => {
                let _ = reply.send(world.clear_placed());
            }
            WorldRequest::Placed(reply) => {
                let _ = reply.send(world.placed_names());
            }
        }
    }
}
