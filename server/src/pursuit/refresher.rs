//! The tracked target's refresh on a thread of its own ([`super::PursuitConfig::refresh_async`]).
//!
//! The refresh runs GHD (150–300 ms on a 640x360 frame here) to re-verify a tracked target
//! (vision.md §4). On the loop's vision thread it held back the PCMD of its frame by as much.
//! Here the loop hands a copy of the frame to this thread and goes on tracking; a later frame
//! picks the result up. One job at a time: a refresh that falls due while one runs is skipped.

use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::thread;

use opencv::core::{Mat, Rect};
use pursuit_vision::acquire::{AcquireConfig, AcquireError, Acquisition, PhotoTarget};

use super::core::{run_refresh, Acquirer};

/// One refresh to run: the frame, where the target was tracked in it and what to look for.
pub struct RefreshJob {
    /// The lock this job belongs to; a result for an older lock is dropped.
    pub lock: u64,
    /// A copy of the frame.
    pub frame: Mat,
    /// The tracked box in `frame`.
    pub tracked: Rect,
    /// GHD looks only here when set ([`super::PursuitConfig::refresh_window`]).
    pub window: Option<Rect>,
    /// The photo target.
    pub target: Arc<PhotoTarget>,
    /// The acquisition test.
    pub cfg: AcquireConfig,
}

/// A finished refresh.
pub struct RefreshDone {
    /// The lock of its job.
    pub lock: u64,
    /// The tracked box of its job's frame.
    pub tracked: Rect,
    /// The acquisition on that frame.
    pub found: Result<Acquisition, AcquireError>,
}

/// The refresh thread and its two channels (mpsc both ways: jobs in, results out).
pub struct Refresher {
    jobs: Sender<RefreshJob>,
    done: Receiver<RefreshDone>,
    busy: bool,
}

impl Refresher {
    /// Starts the thread with a shared person finder. It ends when the refresher is dropped.
    pub fn spawn<A: Acquirer>(acquirer: Arc<A>) -> std::io::Result<Self> {
        let (jobs, inbox) = mpsc::channel::<RefreshJob>();
        let (outbox, done) = mpsc::channel();
        thread::Builder::new()
            .name("pursuit-refresh".into())
            .spawn(move || {
                for job in inbox {
                    if outbox.send(run_refresh(acquirer.as_ref(), job)).is_err() {
                        break;
                    }
                }
            })?;
        Ok(Self {
            jobs,
            done,
            busy: false,
        })
    }

    /// Whether a job is running.
    pub fn busy(&self) -> bool {
        self.busy
    }

    /// Hands `job` to the thread; false (job dropped) when one is running or the thread is gone.
    pub fn submit(&mut self, job: RefreshJob) -> bool {
        if self.busy {
            return false;
        }
        self.busy = self.jobs.send(job).is_ok();
        self.busy
    }

    /// The finished job, if there is one now.
    pub fn poll(&mut self) -> Option<RefreshDone> {
        match self.done.try_recv() {
            Ok(d) => {
                self.busy = false;
                Some(d)
            }
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                self.busy = false;
                None
            }
        }
    }

    /// Waits for the running job (None when there is none); for tests that need the
    /// result on a given frame.
    #[cfg(test)]
    pub fn wait(&mut self) -> Option<RefreshDone> {
        if !self.busy {
            return None;
        }
        self.busy = false;
        self.done.recv().ok()
    }
}
