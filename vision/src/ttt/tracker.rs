//! [`Ttt`]: tiered-template tracking behind the [`Tracker`] trait. Per frame
//! (vision.md §3): detection in tiers 1 → 3, then the update policy, then the
//! tracking policy; tier 3 is emptied when it received no template.

use opencv::core::{Mat, Rect, Size};
use opencv::prelude::*;

use super::adaptive::Adaptive;
use super::config::TttConfig;
use super::detect::{local_region, score_template, Hit, Searcher};
use super::policy::{self, Fact, Facts, FoundIn, Source};
use super::template::{colour_stats, quality, Prepared, Template};
use super::update::{add_to_tier, best_size, centre, overlaps};
use crate::tracker::{check_frame, clip_box, TrackError, TrackOutput, Tracker};

/// A template found in a tier this frame: its index in the tier and its hit.
#[derive(Debug, Clone, Copy)]
struct Found {
    index: usize,
    hit: Hit,
}

/// The tiered-template tracker.
pub struct Ttt {
    name: String,
    cfg: TttConfig,
    tiers: [Vec<Template>; 3],
    prep: Prepared,
    searcher: Searcher,
    /// Working scale (frame pixels × scale = working pixels).
    scale: f64,
    /// Last output region, working pixels.
    last: Option<Rect>,
    /// Last output in frame pixels (reported while lost).
    last_frame_box: Rect,
    /// Last displacement of the output centre (motion prior), working pixels.
    velocity: (f64, f64),
    min_size: Size,
    /// Target scale relative to the initial box (scale-search variant; 1 otherwise).
    box_scale: f64,
    /// The best local window that failed the success test this frame (coast variant).
    fallback: Option<(u8, Hit)>,
    /// The adaptive variant's state, when `cfg.adaptive` selects it.
    adaptive: Option<Adaptive>,
}

impl Ttt {
    /// A TTT tracker called `name` with `cfg` (validated).
    pub fn new(name: impl Into<String>, cfg: TttConfig) -> Result<Self, TrackError> {
        cfg.validate()?;
        Ok(Self {
            name: name.into(),
            cfg,
            tiers: Default::default(),
            prep: Prepared::default(),
            searcher: Searcher::default(),
            scale: 1.0,
            last: None,
            last_frame_box: Rect::default(),
            velocity: (0.0, 0.0),
            min_size: Size::default(),
            box_scale: 1.0,
            fallback: None,
            adaptive: None,
        })
    }

    /// How many templates each tier holds now (the adaptive variant keeps
    /// one stable and one blended template, tier 3 unused).
    pub fn tier_sizes(&self) -> [usize; 3] {
        if self.adaptive.is_some() {
            return [1, 1, 0];
        }
        [
            self.tiers[0].len(),
            self.tiers[1].len(),
            self.tiers[2].len(),
        ]
    }

    /// The configuration in use.
    pub fn config(&self) -> &TttConfig {
        &self.cfg
    }

    fn to_frame(&self, r: Rect) -> Rect {
        let s = self.scale;
        let v = |x: i32| (f64::from(x) / s).round() as i32;
        Rect::new(v(r.x), v(r.y), v(r.width).max(1), v(r.height).max(1))
    }

    fn to_work(&self, r: Rect) -> Rect {
        let s = self.scale;
        let v = |x: i32| (f64::from(x) * s).round() as i32;
        Rect::new(v(r.x), v(r.y), v(r.width).max(1), v(r.height).max(1)) & self.prep.frame_rect()
    }

    /// Detection (§3.1): for each tier, its newest template first, the first
    /// found ends that tier's search. Local region first, the full frame when it fails.
    fn detect(&mut self) -> Result<[Option<Found>; 3], TrackError> {
        let frame = self.prep.frame_rect();
        let last = self.last.unwrap_or(frame);
        let (cx, cy) = centre(last);
        let centre = if self.cfg.motion_prior {
            (cx + self.velocity.0, cy + self.velocity.1)
        } else {
            (cx, cy)
        };
        let mut found = [None; 3];
        self.fallback = None;
        for (k, (tier, slot)) in self.tiers.iter().zip(found.iter_mut()).enumerate() {
            for index in (0..tier.len()).rev() {
                let t = &tier[index];
                let region = local_region(centre, t.size(), &self.cfg, frame);
                let mut hit = self.searcher.search(&self.prep, t, region, &self.cfg)?;
                let local = hit.filter(|h| !h.found);
                if let Some(h) =
                    local.filter(|h| self.fallback.is_none_or(|(_, b)| h.score.p > b.score.p))
                {
                    self.fallback = Some((k as u8 + 1, h));
                }
                let coasting =
                    local.is_some_and(|h| self.cfg.coast.is_some_and(|m| h.score.p >= m));
                if local.is_some() && !coasting && self.cfg.full_frame_fallback && region != frame {
                    hit = self.searcher.search(&self.prep, t, frame, &self.cfg)?;
                }
                if let Some(hit) = hit.filter(|h| h.found) {
                    *slot = Some(Found { index, hit });
                    break;
                }
            }
        }
        Ok(found)
    }
}

/// The facts of one frame, computed on first use (see [`policy::Facts`]).
struct FrameFacts<'a> {
    cfg: &'a TttConfig,
    prep: &'a Prepared,
    tiers: &'a [Vec<Template>; 3],
    found: &'a [Option<Found>; 3],
    searcher: &'a mut Searcher,
    cache: [Option<bool>; 5],
    /// The p_m hit of the size re-adjustment, once computed.
    resized: Option<Hit>,
    error: Option<TrackError>,
}

impl<'a> FrameFacts<'a> {
    fn region(&self, tier: usize) -> Option<Rect> {
        self.found[tier].map(|f| f.hit.rect)
    }

    fn p(&self, tier: usize) -> f64 {
        self.found[tier].map_or(0.0, |f| f.hit.score.p)
    }

    fn template(&self, tier: usize) -> Option<&'a Template> {
        let f = self.found[tier]?;
        self.tiers[tier].get(f.index)
    }

    /// Q of `region` and Q₁ (§3.2), against the newest tier-1 template's hue histogram.
    fn qualities(&self, region: Rect) -> Result<(f64, f64), TrackError> {
        let reference = self.tiers[0].last().ok_or(TrackError::NotInitialised)?;
        let tier1 = match self.region(0) {
            Some(r1) => colour_stats(&self.prep.bgr, r1, &reference.hue_hist)?,
            None => {
                let whole = Rect::new(0, 0, reference.bgr.cols(), reference.bgr.rows());
                colour_stats(&reference.bgr, whole, &reference.hue_hist)?
            }
        };
        let q = quality(
            colour_stats(&self.prep.bgr, region, &reference.hue_hist)?,
            tier1,
        );
        Ok((q, quality(tier1, tier1)))
    }

    fn compute(&mut self, fact: Fact) -> Result<bool, TrackError> {
        let (r1, r2, r3) = (self.region(0), self.region(1), self.region(2));
        Ok(match fact {
            Fact::O12 => r1.zip(r2).is_some_and(|(a, b)| overlaps(a, b, self.cfg)),
            Fact::O23 => r2.zip(r3).is_some_and(|(a, b)| overlaps(a, b, self.cfg)),
            Fact::Better => match r2 {
                Some(r2) => {
                    let (q2, q1) = self.qualities(r2)?;
                    q2 >= q1 && self.p(1) > self.p(0)
                }
                None => false,
            },
            Fact::S12 => match (self.tiers[0].last(), self.region(1)) {
                (Some(t1), Some(r2)) => {
                    let candidate = Template::cut(self.prep, r2, self.cfg, None)?;
                    score_template(t1, &candidate, self.cfg)?.p >= self.cfg.probability
                }
                _ => false,
            },
            Fact::Resize => match (self.template(1), self.found[1]) {
                (Some(t2), Some(f2)) => {
                    let hit = best_size(self.searcher, self.prep, t2, f2.hit, self.cfg)?;
                    self.resized = Some(hit);
                    let (qm, q1) = self.qualities(hit.rect)?;
                    qm >= q1 * self.cfg.saliency && 2.0 * hit.score.p - 1.0 >= self.cfg.probability
                }
                _ => false,
            },
        })
    }
}

impl Facts for FrameFacts<'_> {
    fn get(&mut self, fact: Fact) -> bool {
        let slot = fact as usize;
        if let Some(v) = self.cache[slot] {
            return v;
        }
        let v = self.compute(fact).unwrap_or_else(|e| {
            self.error.get_or_insert(e);
            false
        });
        self.cache[slot] = Some(v);
        v
    }
}

impl Tracker for Ttt {
    fn init(&mut self, frame: &Mat, bbox: Rect) -> Result<(), TrackError> {
        if let Some(cfg) = &self.cfg.adaptive {
            self.adaptive = Some(Adaptive::init(cfg, frame, bbox)?);
            return Ok(());
        }
        check_frame(frame)?;
        let bbox = clip_box(frame, bbox)?;
        self.scale = match self.cfg.work_side {
            Some(side) => (f64::from(side) / f64::from(bbox.width.min(bbox.height))).min(1.0),
            None => 1.0,
        };
        self.prep.load(frame, self.scale, self.cfg.rgb_bins)?;
        let region = self.to_work(bbox);
        if region.width <= 0 || region.height <= 0 {
            return Err(TrackError::BadBox(bbox));
        }
        let first = Template::cut(&self.prep, region, &self.cfg, None)?;
        self.min_size = first.min_size;
        self.tiers = [vec![first], Vec::new(), Vec::new()];
        self.last = Some(region);
        self.last_frame_box = bbox;
        self.velocity = (0.0, 0.0);
        self.box_scale = 1.0;
        Ok(())
    }

    fn update(&mut self, frame: &Mat) -> Result<TrackOutput, TrackError> {
        if self.cfg.adaptive.is_some() {
            let state = self.adaptive.as_mut().ok_or(TrackError::NotInitialised)?;
            return state.update(frame);
        }
        check_frame(frame)?;
        if self.last.is_none() {
            return Err(TrackError::NotInitialised);
        }
        self.prep.load(frame, self.scale, self.cfg.rgb_bins)?;
        let mut found = self.detect()?;
        let set = FoundIn([found[0].is_some(), found[1].is_some(), found[2].is_some()]);
        let mut facts = FrameFacts {
            cfg: &self.cfg,
            prep: &self.prep,
            tiers: &self.tiers,
            found: &found,
            searcher: &mut self.searcher,
            cache: [None; 5],
            resized: None,
            error: None,
        };
        let updates = policy::updates(set, &mut facts);
        let tracked = policy::tracked(set, &mut facts);
        let resized = facts.resized;
        if let Some(e) = facts.error {
            return Err(e);
        }
        let rescaled = match tracked {
            Some(tier) if self.cfg.scale_search => {
                self.search_scale(&mut found[usize::from(tier - 1)], tier)?
            }
            _ => false,
        };
        self.apply(updates, &found, resized)?;
        if rescaled {
            self.rescale_templates()?;
        }
        Ok(self.output(tracked, &found))
    }

    fn name(&self) -> &str {
        &self.name
    }
}

impl Ttt {
    /// Add the chosen regions to their tiers and empty tier 3 when it got none (§3, §3.2).
    fn apply(
        &mut self,
        updates: [Option<Source>; 3],
        found: &[Option<Found>; 3],
        resized: Option<Hit>,
    ) -> Result<(), TrackError> {
        for (tier, source) in updates.iter().enumerate() {
            let rect = match source {
                Some(Source::Region(k)) => found[usize::from(k - 1)].map(|f| f.hit.rect),
                Some(Source::Resized) => resized.map(|h| h.rect),
                None => None,
            };
            let Some(rect) = rect else { continue };
            let mut candidate = Template::cut(&self.prep, rect, &self.cfg, Some(self.min_size))?;
            candidate.origin_scale = self.box_scale;
            let index = found[tier].map(|f| f.index);
            add_to_tier(
                &mut self.tiers[tier],
                self.cfg.capacities[tier],
                candidate,
                index,
                &self.cfg,
            )?;
        }
        if updates[2].is_none() {
            self.tiers[2].clear();
        }
        Ok(())
    }

    /// Scale-search variant: try the tracked template at ±`size_step` around its
    /// hit; when a size wins, move the target scale and the hit there.
    fn search_scale(&mut self, found: &mut Option<Found>, tier: u8) -> Result<bool, TrackError> {
        let Some(f) = found.as_mut() else {
            return Ok(false);
        };
        let Some(t) = self.tiers[usize::from(tier - 1)].get(f.index) else {
            return Ok(false);
        };
        let best = best_size(&mut self.searcher, &self.prep, t, f.hit, &self.cfg)?;
        if best.rect.size() == f.hit.rect.size() {
            return Ok(false);
        }
        let (old, new) = (t.size(), best.rect.size());
        let ratio = (f64::from(new.width) / f64::from(old.width)
            + f64::from(new.height) / f64::from(old.height))
            / 2.0;
        self.box_scale *= ratio;
        f.hit = best;
        Ok(true)
    }

    /// Re-sample every template for the current target scale (scale-search variant).
    fn rescale_templates(&mut self) -> Result<(), TrackError> {
        for tier in self.tiers.iter_mut() {
            for t in tier.iter_mut() {
                if let Some(scaled) = t.at_scale(self.box_scale, &self.cfg)? {
                    *t = scaled;
                }
            }
        }
        Ok(())
    }

    /// The output of the tracking policy (§3.3); lost keeps the last box.
    fn output(&mut self, tracked: Option<u8>, found: &[Option<Found>; 3]) -> TrackOutput {
        let coast = self
            .fallback
            .filter(|(_, h)| self.cfg.coast.is_some_and(|m| h.score.p >= m));
        let Some((tier, hit)) = tracked
            .and_then(|t| Some((t, found[usize::from(t - 1)]?.hit)))
            .or(coast)
        else {
            return TrackOutput {
                bbox: self.last_frame_box,
                confidence: 0.0,
                tier: None,
                found: false,
            };
        };
        if let Some(last) = self.last {
            let (a, b) = (centre(last), centre(hit.rect));
            self.velocity = (b.0 - a.0, b.1 - a.1);
        }
        self.last = Some(hit.rect);
        self.last_frame_box = self.to_frame(hit.rect);
        TrackOutput {
            bbox: self.last_frame_box,
            confidence: hit.score.p,
            tier: Some(tier),
            found: true,
        }
    }
}
