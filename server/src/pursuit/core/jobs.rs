//! The core's GHD jobs: acquisition while searching and the refresh of a tracked target,
//! each run on the loop's thread or handed to the GHD thread ([`super::ghd_worker`]), and
//! how a finished one is applied to the frame it lands on.

use std::sync::Arc;

use opencv::core::{Mat, Rect};
use opencv::prelude::*;
use pursuit_drone::control::TargetObservation;
use pursuit_vision::tracker::Tracker;

use super::{centre_inside, Acquirer, CoreError, PursuitCore, Sight};
use crate::pursuit::ghd_worker::{self, GhdDone, GhdJob, GhdWorker, Purpose};

impl<A: Acquirer> PursuitCore<A> {
    /// Acquisition while searching: on one frame in `acquire_every_frames` GHD runs
    /// (synchronous) or starts (asynchronous,
    /// [`acquire_async`](crate::pursuit::PursuitConfig::acquire_async); while the GHD thread
    /// is busy the start waits); a finished asynchronous one is applied.
    pub(super) fn searched(
        &mut self,
        frame: &Mat,
        sight: &mut Sight,
    ) -> Result<Option<TargetObservation>, CoreError> {
        if let Some(done) = self.finished_job(true) {
            return self.apply_acquisition(frame, done, true, sight);
        }
        if self.countdown > 0 {
            self.countdown -= 1;
            return Ok(None);
        }
        if self.cfg.acquire_async && self.worker_busy() {
            return Ok(None);
        }
        self.countdown = self.cfg.acquire_every_frames.saturating_sub(1);
        let Some(job) = self.job(frame, Purpose::Acquire)? else {
            return Ok(None);
        };
        if self.cfg.acquire_async {
            self.worker()?.submit(job);
            return Ok(None);
        }
        let done = ghd_worker::run(self.acquirer.as_ref(), job);
        self.apply_acquisition(frame, done, false, sight)
    }

    /// Takes a finished acquisition: its candidates become the frame's, and the acquired one
    /// is locked on in the acquisition's own frame (its matched square is cut from the frame
    /// it was matched in). A `late` result (from an earlier frame) is then tracked into this
    /// frame before it is shown. A result for another lock (a user's pick, a new target) is
    /// dropped.
    fn apply_acquisition(
        &mut self,
        frame: &Mat,
        done: GhdDone,
        late: bool,
        sight: &mut Sight,
    ) -> Result<Option<TargetObservation>, CoreError> {
        if done.lock != self.lock_serial {
            return Ok(None);
        }
        let found = done.found?;
        self.keep_recent(found, done.frame);
        sight.acquired = true;
        let Some(c) = self.acquisition.acquired().copied() else {
            return Ok(None);
        };
        self.lock_on_in_acquisition_frame(&c)?;
        if !late {
            return Ok(Some(self.show_lock(
                frame,
                c.score.matched,
                c.score.p,
                sight,
            )));
        }
        let out = self.tracker.update(frame)?;
        Ok(out
            .found
            .then(|| self.show_lock(frame, out.bbox, out.confidence, sight)))
    }

    /// Whether this tracked frame is one for a refresh
    /// ([`refresh_every_frames`](crate::pursuit::PursuitConfig::refresh_every_frames)).
    fn refresh_due(&mut self) -> bool {
        if self.cfg.refresh_every_frames.is_none() {
            return false;
        }
        if self.refresh_countdown > 0 {
            self.refresh_countdown -= 1;
            return false;
        }
        self.restart_refresh_countdown();
        true
    }

    /// The next refresh comes `refresh_every_frames` tracked frames from now.
    pub(super) fn restart_refresh_countdown(&mut self) {
        self.refresh_countdown = self.cfg.refresh_every_frames.unwrap_or(1).saturating_sub(1);
    }

    /// The refresh of this tracked frame (`tracked` = the tracker's box in `frame`): a
    /// finished asynchronous one is applied, and a due one is run (synchronous) or started
    /// (asynchronous, [`refresh_async`](crate::pursuit::PursuitConfig::refresh_async)).
    /// Returns the observation of a re-lock.
    pub(super) fn refreshed(
        &mut self,
        frame: &Mat,
        tracked: Rect,
        sight: &mut Sight,
    ) -> Result<Option<TargetObservation>, CoreError> {
        let mut seen = None;
        if let Some(done) = self.finished_job(false) {
            seen = self.apply_refresh(frame, tracked, done, sight)?;
        }
        let free = !self.cfg.refresh_async || !self.worker_busy();
        if seen.is_none() && free && self.refresh_due() {
            match self.job(frame, Purpose::Refresh { tracked })? {
                Some(job) if self.cfg.refresh_async => {
                    self.worker()?.submit(job);
                }
                Some(job) => {
                    let done = ghd_worker::run(self.acquirer.as_ref(), job);
                    seen = self.apply_refresh(frame, tracked, done, sight)?;
                }
                None => {}
            }
        }
        Ok(seen)
    }

    /// A GHD job on (a copy of) `frame` for the current lock and target (None without a
    /// target: there is nothing to look for).
    pub(super) fn job(&self, frame: &Mat, purpose: Purpose) -> Result<Option<GhdJob>, CoreError> {
        let Some(target) = self.target.clone() else {
            return Ok(None);
        };
        Ok(Some(GhdJob {
            lock: self.lock_serial,
            frame: frame.try_clone()?,
            purpose,
            target,
            cfg: self.cfg.acquire.clone(),
        }))
    }

    /// Whether a job runs on the GHD thread.
    pub(super) fn worker_busy(&self) -> bool {
        self.worker.as_ref().is_some_and(GhdWorker::busy)
    }

    /// The GHD thread, started on first use.
    fn worker(&mut self) -> Result<&mut GhdWorker, CoreError> {
        let worker = match self.worker.take() {
            Some(w) => w,
            None => GhdWorker::spawn(Arc::clone(&self.acquirer)).map_err(CoreError::Thread)?,
        };
        Ok(self.worker.insert(worker))
    }

    /// A finished job of the wanted kind (acquisition or refresh), if one is waiting; one
    /// of the other kind is stale (the lock was lost or found again meanwhile) and dropped.
    fn finished_job(&mut self, acquisition: bool) -> Option<GhdDone> {
        let worker = self.worker.as_mut()?;
        let done = match &mut self.replay_landings {
            None => worker.poll(),
            Some(0) => None,
            Some(n) => {
                *n -= 1;
                worker.poll_wait()
            }
        }?;
        self.landed += 1;
        ((done.purpose == Purpose::Acquire) == acquisition).then_some(done)
    }

    /// Re-verifies the tracked target with a finished refresh, whose people become the
    /// frame's candidates (tap another person to track them): the acquired match that
    /// overlaps the box tracked in the refresh's frame (either centre inside the other box)
    /// re-seeds the tracker, keeping k; any other match, or none, leaves the track alone (a
    /// distractor never takes over a good track). The match is moved by the track's motion
    /// since the refresh's frame (none when the refresh ran on this frame), so a person who
    /// walked on while GHD ran is re-seeded where they are now.
    fn apply_refresh(
        &mut self,
        frame: &Mat,
        tracked: Rect,
        done: GhdDone,
        sight: &mut Sight,
    ) -> Result<Option<TargetObservation>, CoreError> {
        let Purpose::Refresh { tracked: then, .. } = done.purpose else {
            return Ok(None);
        };
        if done.lock != self.lock_serial {
            return Ok(None);
        }
        let found = done.found?;
        let acquired = found.acquired().copied();
        self.keep_recent(found, done.frame);
        let Some(c) = acquired else {
            return Ok(None);
        };
        let m = c.score.matched;
        if !(centre_inside(m, then) || centre_inside(then, m)) {
            return Ok(None);
        }
        let (dx, dy) = (tracked.x - then.x, tracked.y - then.y);
        let seed = Rect::new(m.x + dx, m.y + dy, m.width, m.height)
            & Rect::new(0, 0, frame.cols(), frame.rows());
        if seed.width < 1 || seed.height < 1 {
            return Ok(None);
        }
        // k stays the one recorded at acquisition (drone.md §4.0): GHD's upper-body box on a
        // live frame is noisier than the tracked square, and a new k would jump D.
        self.seed(frame, seed, self.lock_k())?;
        Ok(Some(self.show_lock(frame, seed, c.score.p, sight)))
    }

    /// Waits for a running asynchronous job; its result lands on the next frame (tests: the
    /// frame a result lands on is otherwise up to the thread).
    #[cfg(test)]
    pub(super) fn settle(&mut self) {
        if let Some(w) = self.worker.as_mut() {
            w.wait();
        }
    }
}
