//! Your photo in the world (docs/simulator.md): with the built-in simulator, a
//! target photo the station accepted also places that person into the simulated world —
//! cut out with the segmentation GHD computed for the photo (refined by GrabCut), walking
//! from a stand in view of the drone start — with look-alikes beside them. A replaced photo
//! replaces the person; a refused photo never reaches here, so it places no one.
//!
//! The change goes to the simulator over its in-process world channel
//! ([`pursuit_drone::sim::WorldControl`]), never into the loop: the station still sees the
//! person only through the video stream.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use opencv::core::Mat;
use opencv::prelude::*;
use std::path::PathBuf;

use pursuit_drone::sim::world::{given, place_photo, PlaceOptions, Segmentation};
use pursuit_drone::sim::WorldControl;
use pursuit_vision::acquire::{to_rect, PhotoTarget};

/// The station's handle on placement: the simulator's world channel and the settings.
#[derive(Debug, Clone)]
pub struct SimPlacer {
    control: WorldControl,
    lookalikes: usize,
    seed: u64,
    serial: Arc<AtomicU64>,
    keep: Option<PathBuf>,
}

impl SimPlacer {
    /// Placement into the world behind `control`, with `lookalikes` look-alikes per photo.
    pub fn new(control: WorldControl, lookalikes: usize, seed: u64) -> Self {
        Self {
            control,
            lookalikes,
            seed,
            serial: Arc::default(),
            keep: None,
        }
    }

    /// Also keep every placed photo's cut-out in `dir` (the world's own people take those
    /// looks next time, `pursuit_drone::sim::world::given`); `None` keeps nothing.
    pub fn keeping(mut self, dir: Option<PathBuf>) -> Self {
        self.keep = dir;
        self
    }

    /// The simulator's world channel.
    pub fn control(&self) -> &WorldControl {
        &self.control
    }
}

/// What GHD found in the photo, as the simulator's cut-out wants it.
pub fn segmentation(target: &PhotoTarget) -> Segmentation {
    Segmentation {
        person: target.mask.as_ref().and_then(|m| m.try_clone().ok()),
        garment: target.garment.as_ref().and_then(|m| m.try_clone().ok()),
        upper_body: Some(to_rect(&target.parts.upper_body)),
        face: target.parts.face.as_ref().map(to_rect),
    }
}

/// Call after a target photo was accepted: places its person (and the look-alikes) into the
/// simulated world, replacing the people of the previous photo. Returns whether anyone was
/// placed; without a simulator (or with `sim.place_target = false`) nothing happens. A
/// failure is logged and changes nothing in the world; the target itself stays set.
pub async fn after_target(sim: Option<&SimPlacer>, photo: Mat, seg: Segmentation) -> bool {
    let Some(placer) = sim else { return false };
    let serial = placer.serial.fetch_add(1, Ordering::SeqCst) + 1;
    let opts = PlaceOptions {
        lookalikes: placer.lookalikes,
        seed: placer.seed,
        serial,
    };
    let control = placer.control.clone();
    let keep = placer.keep.clone();
    let built = tokio::task::spawn_blocking(move || {
        let people = place_photo(control.scenario(), &photo, &seg, &opts)?;
        if let (Some(dir), Some(p)) = (keep, people.first()) {
            let ms = crate::clock::unix_now().as_millis();
            if let Err(e) = given::keep(&dir, &format!("{ms:015}"), &p.photo, &p.mask) {
                tracing::warn!("the placed photo was not kept: {e}");
            }
        }
        Ok::<_, pursuit_drone::sim::world::WorldError>(people)
    })
    .await;
    let people = match built {
        Ok(Ok(p)) => p,
        Ok(Err(e)) => {
            tracing::warn!("the photo's person was not placed in the simulator: {e}");
            return false;
        }
        Err(e) => {
            tracing::warn!("placing the photo's person failed: {e}");
            return false;
        }
    };
    match placer.control.place(people).await {
        Ok(()) => true,
        Err(e) => {
            tracing::warn!("the simulator refused the photo's person: {e}");
            false
        }
    }
}

/// Call after the target was cleared: the placed people leave the world.
pub async fn after_clear(sim: Option<&SimPlacer>) {
    if let Some(placer) = sim {
        if let Err(e) = placer.control.clear().await {
            tracing::warn!("the placed people were not removed from the simulator: {e}");
        }
    }
}
