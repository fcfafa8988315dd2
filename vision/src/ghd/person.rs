//! From a winning hypothesis to a person: body estimation (§2.3), figure
//! extraction (§2.4), part boxes and the template, all in working pixels.

use serde::{Deserialize, Serialize};

use super::body::{blocks, find_gaps, Anchor, BodyConfig, GapResult, Gaps};
use super::cases::Hypothesis;
use super::figure::{extract, Figure, FigureConfig, Layout, HEAD, LOWER, UPPER};
use super::geom::{Plane, Region};
use super::gradients::ScaledMap;
use super::template::template_square;

/// The part boxes of one person (vision.md §2: head, neck, shoulders, upper
/// body, lower body, and the person box = union of head, upper and lower body).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Parts {
    /// Head (head blob + neck blocks, as segmented).
    pub head: Region,
    /// Neck (blocks 4 ∪ 5).
    pub neck: Region,
    /// Shoulder blob.
    pub shoulders: Region,
    /// Upper body (shoulder blob + blocks 6, 7, as segmented).
    pub upper_body: Region,
    /// Lower body (blocks 10, 11, as segmented).
    pub lower_body: Region,
    /// Union of head, upper body and lower body.
    pub person: Region,
    /// The target template: the largest square centred in the upper body (§2.4).
    pub template: Region,
    /// The face box, when a face explained the person.
    pub face: Option<Region>,
}

impl Parts {
    /// Replace the upper body (a refinement found it better) and recompute
    /// what depends on it: the template and the person box (§2.4).
    pub fn with_upper_body(mut self, upper: Region) -> Parts {
        self.upper_body = upper;
        self.template = template_square(&upper);
        self.person = self.head.union(&upper).union(&self.lower_body);
        self
    }

    /// Every box multiplied by `s` (working → original pixels).
    pub fn scaled(&self, s: f64) -> Parts {
        self.map(|r| r.scaled(s))
    }

    /// Every box moved by `(dx, dy)` (crop → frame pixels).
    pub fn shifted(&self, dx: f64, dy: f64) -> Parts {
        self.map(|r| Region::new(r.x + dx, r.y + dy, r.w, r.h))
    }

    fn map(&self, f: impl Fn(&Region) -> Region) -> Parts {
        Parts {
            head: f(&self.head),
            neck: f(&self.neck),
            shoulders: f(&self.shoulders),
            upper_body: f(&self.upper_body),
            lower_body: f(&self.lower_body),
            person: f(&self.person),
            template: f(&self.template),
            face: self.face.as_ref().map(f),
        }
    }
}

/// Everything computed for one person (debug layers and the result).
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    /// The head/shoulder measurements the blocks come from.
    pub anchor: Anchor,
    /// Gap detections and the gap positions used.
    pub gaps: GapResult,
    /// The eleven blocks and the blobs.
    pub layout: Layout,
    /// Outline, filled figure and labels.
    pub figure: Figure,
    /// Part boxes in working pixels.
    pub parts: Parts,
}

/// The anchor of the block table from a hypothesis: head centroid and width,
/// shoulder centroid y and height (§2.3).
pub fn anchor(h: &Hypothesis) -> Anchor {
    Anchor {
        xh: h.head.centroid.0,
        yh: h.head.centroid.1,
        wh: h.head.region.w,
        ys: h.shoulder.centroid.1,
        hs: h.shoulder.region.h,
    }
}

/// Body estimation and figure extraction for one hypothesis.
pub fn build(
    h: &Hypothesis,
    maps: &[ScaledMap],
    magnitude: &Plane,
    omega: f32,
    body: &BodyConfig,
    fig: &FigureConfig,
) -> Person {
    let a = anchor(h);
    let gaps = find_gaps(maps, &a, omega, body);
    let g = gaps.gaps.unwrap_or_else(|| Gaps::defaults(&a));
    let layout = Layout {
        head: h.head.region,
        shoulder: h.shoulder.region,
        blocks: blocks(&a, &g),
    };
    let figure = extract(magnitude, &layout, &gaps.used, fig);
    let parts = parts(&layout, &figure, h);
    Person {
        anchor: a,
        gaps,
        layout,
        figure,
        parts,
    }
}

/// Part boxes from the segmentation, falling back to the regions themselves
/// where a part got no pixels (clipped away at the image border, say).
fn parts(layout: &Layout, figure: &Figure, h: &Hypothesis) -> Parts {
    let b = &layout.blocks;
    let head = figure
        .labels
        .bbox_of(HEAD)
        .unwrap_or_else(|| layout.head.union(&b[3]).union(&b[4]));
    let upper_body = figure
        .labels
        .bbox_of(UPPER)
        .unwrap_or_else(|| layout.shoulder.union(&b[5]).union(&b[6]));
    let lower_body = figure
        .labels
        .bbox_of(LOWER)
        .unwrap_or_else(|| b[9].union(&b[10]));
    Parts {
        head,
        neck: b[3].union(&b[4]),
        shoulders: layout.shoulder,
        upper_body,
        lower_body,
        person: head.union(&upper_body).union(&lower_body),
        template: template_square(&upper_body),
        face: h.face.map(|f| f.region),
    }
}
