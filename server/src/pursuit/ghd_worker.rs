//! GHD off the loop's thread: the refresh of a tracked target and the acquisition of a lost
//! one ([`super::PursuitConfig::refresh_async`], [`super::PursuitConfig::acquire_async`]).
//!
//! A GHD call costs ≈ 45 ms on a 640x360 frame with the whole-frame face search
//! ([`pursuit_vision::ghd::GhdConfig::cut_cnn_frames`]): median 44 ms, 90th percentile
//! 56 ms, one thread, idle machine, over the 396 simulator views that `make results-run`
//! renders (33 validation photos × 2 distances, 3 and 4 m, × 6 headings; each view holds the
//! person and two look-alikes; `ghd-frames` in docs/results.md; a loaded machine has taken
//! three times as long). MTCNN over the frame takes ≈ 18 ms of it, and the graph cut of the
//! two most probable people ≈ 17 ms. On the loop's vision thread it would hold
//! back the PCMD of its frame by as much. Here the loop
//! hands a copy of the frame to this thread and goes on; a later frame picks the result up.
//! One job at a time: a job that falls due while one runs waits (acquisition) or is skipped
//! (refresh).

use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::thread;

use opencv::core::{Mat, Rect};
use pursuit_vision::acquire::{AcquireConfig, AcquireError, Acquisition, PhotoTarget};

use super::acquirer::Acquirer;

/// What a GHD job is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// Re-verify the target tracked at `tracked` in the job's frame (GHD looks at the whole
    /// frame: a person who moved between refreshes is still in it).
    Refresh {
        /// The tracked box in the job's frame.
        tracked: Rect,
    },
    /// Find the target anywhere in the frame (nothing locked, or the lock lost).
    Acquire,
}

/// One GHD job: the frame, what it is for and what to look for.
pub struct GhdJob {
    /// The lock this job belongs to; a result for another lock is stale.
    pub lock: u64,
    /// A copy of the frame.
    pub frame: Mat,
    /// Refresh or acquisition.
    pub purpose: Purpose,
    /// The photo target.
    pub target: Arc<PhotoTarget>,
    /// The acquisition test.
    pub cfg: AcquireConfig,
}

/// A finished job: its lock, frame and purpose, and what acquisition found in the frame.
pub struct GhdDone {
    /// The lock of its job.
    pub lock: u64,
    /// The job's frame (an acquisition's lock is seeded on it).
    pub frame: Mat,
    /// The job's purpose.
    pub purpose: Purpose,
    /// The acquisition on the frame.
    pub found: Result<Acquisition, AcquireError>,
}

/// Runs one job with `acquirer` (on the loop's thread or on the worker).
pub fn run<A: Acquirer + ?Sized>(acquirer: &A, job: GhdJob) -> GhdDone {
    let found = acquirer.acquire(&job.frame, &job.target, &job.cfg);
    GhdDone {
        lock: job.lock,
        frame: job.frame,
        purpose: job.purpose,
        found,
    }
}

/// The worker thread and its two channels (mpsc both ways: jobs in, results out).
pub struct GhdWorker {
    jobs: Sender<GhdJob>,
    done: Receiver<GhdDone>,
    busy: bool,
    /// A result taken off the channel early, returned by the next [`GhdWorker::poll`]
    /// (tests wait for one, or hand one in).
    #[cfg(test)]
    ready: Option<GhdDone>,
}

impl GhdWorker {
    /// Starts the thread with a shared person finder. It ends when the worker is dropped.
    pub fn spawn<A: Acquirer>(acquirer: Arc<A>) -> std::io::Result<Self> {
        let (jobs, inbox) = mpsc::channel::<GhdJob>();
        let (outbox, done) = mpsc::channel();
        thread::Builder::new()
            .name("pursuit-ghd".into())
            .spawn(move || {
                for job in inbox {
                    if outbox.send(run(acquirer.as_ref(), job)).is_err() {
                        break;
                    }
                }
            })?;
        Ok(Self {
            jobs,
            done,
            busy: false,
            #[cfg(test)]
            ready: None,
        })
    }

    /// Whether a job is running.
    pub fn busy(&self) -> bool {
        self.busy
    }

    /// Hands `job` to the thread; false (job dropped) when one is running or the thread is gone.
    pub fn submit(&mut self, job: GhdJob) -> bool {
        if self.busy {
            return false;
        }
        self.busy = self.jobs.send(job).is_ok();
        self.busy
    }

    /// The finished job, if there is one now.
    pub fn poll(&mut self) -> Option<GhdDone> {
        #[cfg(test)]
        if let Some(d) = self.ready.take() {
            return Some(d);
        }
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

    /// The running job's result, waiting for it; `None` when no job runs. Replay lands a
    /// result on the frame the recording says it landed on (gcs.md §4 `pursuit replay`).
    pub fn poll_wait(&mut self) -> Option<GhdDone> {
        if let Some(d) = self.poll() {
            return Some(d);
        }
        if !self.busy {
            return None;
        }
        self.busy = false;
        self.done.recv().ok()
    }

    /// Waits for the running job, whose result the next [`GhdWorker::poll`] returns; for
    /// tests that need the result on a given frame.
    #[cfg(test)]
    pub fn wait(&mut self) {
        if self.busy {
            self.busy = false;
            self.ready = self.done.recv().ok();
        }
    }

    /// Makes `done` the next [`GhdWorker::poll`]'s result (tests: a result made by hand).
    #[cfg(test)]
    pub fn hand(&mut self, done: GhdDone) {
        self.ready = Some(done);
    }
}
