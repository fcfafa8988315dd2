//! The priority path of land-now and emergency (gcs.md §5 "emergency stop always wins").
//!
//! The ordinary command path is a bounded queue that a flood can fill; land-now and emergency
//! must never wait behind it nor be refused as busy. They go into a one-slot mailbox instead:
//! the strongest pending command wins (emergency beats land-now, [`Authority`] order), a
//! [`Notify`] wakes the loop's forwarder, and the loop thread takes the slot before every job it
//! runs, so at most one job (one frame's vision) separates a press from the order. Setting the
//! slot never blocks and never fails: a second emergency while one is pending is the same
//! emergency.

use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use pursuit_drone::command::{Authority, Command};
use tokio::sync::Notify;

/// A priority command and when it was raised (the loop drops flight commands received
/// before it: what was queued before an emergency must not undo it).
#[derive(Debug, Clone, PartialEq)]
pub struct Raised {
    /// Land-now or emergency.
    pub command: Command,
    /// When the app raised it.
    pub at: Instant,
}

/// The shared one-slot mailbox (cheap to clone).
#[derive(Debug, Clone, Default)]
pub struct PrioritySlot {
    slot: Arc<Mutex<Option<Raised>>>,
    wake: Arc<Notify>,
}

/// Whether `cmd` travels the priority path (land-now or emergency).
pub fn is_priority(cmd: &Command) -> bool {
    cmd.authority() <= Authority::LandNow
}

impl PrioritySlot {
    /// Raises `cmd` (a priority command) unless a stronger one is already pending.
    pub fn raise(&self, cmd: Command) {
        debug_assert!(is_priority(&cmd));
        {
            let mut slot = self.slot.lock().unwrap_or_else(PoisonError::into_inner);
            let stronger_pending = slot
                .as_ref()
                .is_some_and(|r| r.command.authority() <= cmd.authority());
            if !stronger_pending {
                *slot = Some(Raised {
                    command: cmd,
                    at: Instant::now(),
                });
            }
        }
        self.wake.notify_one();
    }

    /// Takes the pending command, if any.
    pub fn take(&self) -> Option<Raised> {
        self.slot
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take()
    }

    /// Resolves when a command was raised since the last wake-up.
    pub async fn raised(&self) {
        self.wake.notified().await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_drone::command::FlightAction;

    #[test]
    fn emergency_beats_land_now_whatever_the_order() {
        let slot = PrioritySlot::default();
        slot.raise(Command::flight(FlightAction::Emergency));
        slot.raise(Command::flight(FlightAction::LandNow));
        assert_eq!(
            slot.take().map(|r| r.command),
            Some(Command::flight(FlightAction::Emergency))
        );
        assert!(slot.take().is_none(), "taken once");
        slot.raise(Command::flight(FlightAction::LandNow));
        slot.raise(Command::flight(FlightAction::Emergency));
        assert_eq!(
            slot.take().map(|r| r.command),
            Some(Command::flight(FlightAction::Emergency))
        );
    }

    #[test]
    fn only_land_now_and_emergency_are_priority() {
        assert!(is_priority(&Command::flight(FlightAction::Emergency)));
        assert!(is_priority(&Command::flight(FlightAction::LandNow)));
        assert!(!is_priority(&Command::flight(FlightAction::Land)));
        assert!(!is_priority(&Command::flight(FlightAction::Takeoff)));
    }

    #[tokio::test]
    async fn raising_wakes_a_waiter() {
        let slot = PrioritySlot::default();
        let waiter = {
            let slot = slot.clone();
            tokio::spawn(async move { slot.raised().await })
        };
        slot.raise(Command::flight(FlightAction::LandNow));
        tokio::time::timeout(std::time::Duration::from_secs(5), waiter)
            .await
            .expect("woken")
            .expect("joined");
    }
}
