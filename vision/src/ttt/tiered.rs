//! [`Tiered`]: the tiered-template tracker of the thesis (`ttt`, `ttt111`) behind the
//! [`Tracker`] trait, exactly as vision.md §3 specifies it. Per frame: detection in
//! tiers 1 → 3 (§3.1), then the update policy (§3.2), then the tracking policy (§3.3);
//! tier 3 is emptied when it received no template. It is the reference the improved
//! tracker ([`super::adaptive::Adaptive`]) is measured against, so it has no switches
//! beyond the constants of §3.4.

use opencv::core::{Mat, Rect, Size};
use opencv::prelude::*;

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

/// The tiered-template tracker of vision.md §3.1–3.4, as specified (`ttt`, `ttt111`):
/// the reference the adaptive tracker is measured against.
pub struct Tiered {
    name: String,
    cfg: TttConfig,
    tiers: [Vec<Template>; 3],
    prep: Prepared,
    searcher: Searcher,
    /// Last output region (also what is reported while lost).
    last: Option<Rect>,
    min_size: Size,
}

impl Tiered {
    /// A tiered tracker called `name` with `cfg` (validated).
    pub fn new(name: impl Into<String>, cfg: TttConfig) -> Result<Self, TrackError> {
        cfg.validate()?;
        Ok(Self {
            name: name.into(),
            cfg,
            tiers: Default::default(),
            prep: Prepared::default(),
            searcher: Searcher::default(),
            last: None,
            min_size: Size::default(),
        })
    }

    /// How many templates each tier holds now.
    pub fn tier_sizes(&self) -> [usize; 3] {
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

    /// Detection (§3.1): for each tier, its newest template first, the first
    /// found ends that tier's search. Local region first, the full frame when it fails.
    fn detect(&mut self) -> Result<[Option<Found>; 3], TrackError> {
        let frame = self.prep.frame_rect();
        let centre = centre(self.last.unwrap_or(frame));
        let mut found = [None; 3];
        for (tier, slot) in self.tiers.iter().zip(found.iter_mut()) {
            for index in (0..tier.len()).rev() {
                let t = &tier[index];
                let region = local_region(centre, t.size(), &self.cfg, frame);
                let mut hit = self.searcher.search(&self.prep, t, region, &self.cfg)?;
                if hit.is_some_and(|h| !h.found) && region != frame {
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

impl Tracker for Tiered {
    fn init(&mut self, frame: &Mat, bbox: Rect) -> Result<(), TrackError> {
        check_frame(frame)?;
        let bbox = clip_box(frame, bbox)?;
        self.prep.load(frame, self.cfg.rgb_bins)?;
        let first = Template::cut(&self.prep, bbox, &self.cfg, None)?;
        self.min_size = first.min_size;
        self.tiers = [vec![first], Vec::new(), Vec::new()];
        self.last = Some(bbox);
        Ok(())
    }

    fn update(&mut self, frame: &Mat) -> Result<TrackOutput, TrackError> {
        check_frame(frame)?;
        let Some(last) = self.last else {
            return Err(TrackError::NotInitialised);
        };
        self.prep.load(frame, self.cfg.rgb_bins)?;
        let found = self.detect()?;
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
        self.apply(updates, &found, resized)?;
        let hit = tracked.and_then(|t| Some((t, found[usize::from(t - 1)]?.hit)));
        let Some((tier, hit)) = hit else {
            return Ok(TrackOutput {
                bbox: last,
                confidence: 0.0,
                tier: None,
                found: false,
            });
        };
        self.last = Some(hit.rect);
        Ok(TrackOutput {
            bbox: hit.rect,
            confidence: hit.score.p,
            tier: Some(tier),
            found: true,
        })
    }

    fn name(&self) -> &str {
        &self.name
    }
}

impl Tiered {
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
            let candidate = Template::cut(&self.prep, rect, &self.cfg, Some(self.min_size))?;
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
}
