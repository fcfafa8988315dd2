//! Upper body by graph cut — the `ghd-cut` variant family.
//!
//! Why: the faithful pipeline sizes the upper body from the block table
//! alone, a φ-proportioned box from the head width. On street photos the
//! labelled upper body is the upper *garment*, whose extent varies from the
//! waist to the knees and from the chest to the sleeves, so even a perfectly
//! placed φ box misses it on a good share of CCP, and the faithful `ghd`
//! scores low on upper_hit_50 and template purity (`pursuit eval detect`).
//!
//! This step keeps GHD's person (head, face) and segments the garment under
//! it with OpenCV's GrabCut (colour mixture models and a graph cut; training
//! free) on a small crop around the person, seeded by the body proportions
//! the spec already uses (vision.md §2.2–2.3):
//! - certain garment: a chest patch on the body axis just below the chin;
//! - certain not-garment: the face and the head above the chin, the crop's
//!   far sides and everything from mid-thigh down (`legs_from`);
//! - probably garment: the torso zone (shoulder width φ² head widths) from
//!   the chin down; probably not: the rest.
//!
//! The upper body is the robust bounding box of the garment component that
//! holds the chest seed, and the template is a square whose pixels lie at
//! least `template_fill` inside the garment — centred on its centroid, or the
//! largest such square above the chest limit ([`CutConfig::template_placement`])
//! — so it holds clothing, not background or arms.
//! When the crop is degenerate the faithful boxes stay.

use opencv::core::{self, Mat, Rect, Scalar, Size, CV_8UC1};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use super::check::{check, check_some, count, ordered, whole, Span, NON_NEGATIVE, POSITIVE};
use super::check::{SHARE, UNIT};
use super::geom::{Mask, Region, PHI};
use super::skin::skin_in;
use super::template::{template_in, Placement};
use super::GhdError;

/// GrabCut starts its colour mixtures with k-means drawn from OpenCV's
/// per-thread RNG. Seeding it before every cut makes a photo's cut the same
/// whatever ran before it on the thread (without it one CCP photo's upper
/// IoU moved between 0.50 and 0.64 from run to run).
const GRABCUT_SEED: i32 = 0x6863;

/// Tunables of the graph-cut upper body. Lengths are in head units `u`
/// (the face box width, or 0.85 head-blob widths without a face).
///
/// [`CutConfig::validate`] checks the ranges the fields' comments give and the
/// order of the seed zones: across the body axis the certain chest inside the probable
/// torso inside the crop (`chest_half_width` ≤ `torso_half_width` ≤ `crop_half_width`),
/// down from the chin the chest before the legs' band and the band inside the crop
/// (0 ≤ `chest_rows.0` < `chest_rows.1` ≤ `legs_from` < `crop_below_chin`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CutConfig {
    /// Crop half-width around the body axis, head units.
    pub crop_half_width: f64,
    /// Crop extent below the chin, head units (past `legs_from`, so the legs
    /// feed the background colour model).
    pub crop_below_chin: f64,
    /// The crop is resized to this height for the cut (speed; ~128 is plenty), at least
    /// [`MIN_CUT_HEIGHT`].
    pub cut_height: i32,
    /// How the garment and background colour models are learnt ([`CutModels`]).
    pub models: CutModels,
    /// Chest seed: half-width, head units.
    pub chest_half_width: f64,
    /// Chest seed: top and bottom below the chin, head units.
    pub chest_rows: (f64, f64),
    /// Probable-torso zone half-width, head units (half the shoulder width φ²/2 ≈ 1.3, plus arms).
    pub torso_half_width: f64,
    /// Certain background from this many head units below the chin down
    /// (mid-thigh). Why 4.6: on CCP (faces found by the cascade, u = face
    /// width) the feet are 7.5 u below the chin (median; 6.6–9.2 for 80 %),
    /// the labelled upper garment ends at 3.2 u (median; 2.6–4.5 for 80 %,
    /// long coats to 5.5 u). Without this band a lower garment of a similar
    /// colour joined the upper one down to the feet; at 4.6 u such a leak
    /// still overlaps a median garment by ~0.7 and a knee-long coat keeps ~0.8.
    pub legs_from: f64,
    /// Rows/columns with less than this share of the fullest one's garment
    /// pixels do not extend the box (thin leaks, a hand, a strap); in [0, 1] (0: the
    /// plain bounding box).
    pub coverage: f64,
    /// The template shrinks until at least this share of it is garment; in (0, 1].
    pub template_fill: f64,
    /// Where the template goes in the garment.
    pub template_placement: Placement,
    /// With [`Placement::Largest`], the template's centre is at most this
    /// many head units below the chin (the chest; the labelled garment
    /// ends 3.2 u below the chin on the median CCP photo, see `legs_from`); above 0,
    /// the garment starts below the chin.
    pub template_max_below_chin: f64,
    /// Only the most probable this many people get a cut (each costs a few ms); at
    /// least 1 (no cut at all is `cut: None` in [`super::GhdConfig`]).
    pub max_people: usize,
    /// The template avoids skin-coloured pixels (the fixed skin box of
    /// [`super::skin`]; not when the chest itself is skin-coloured): arms, a
    /// neckline and hands inside the cut's garment are not clothing.
    pub template_avoids_skin: bool,
    /// The reported upper body is at least the body model's (see
    /// [`MinExtent`]); None = the cut's box as it is. The template is placed
    /// before this, inside the cut's own box, so it does not move.
    pub min_extent: Option<MinExtent>,
    /// The reported upper body's wider side about the body axis is at most
    /// this many times its narrower side (after [`CutConfig::min_extent`],
    /// so it never undoes it); None = as cut. Why: a garment is roughly
    /// symmetric about the body axis, while what the cut joins to one side
    /// of it is not — a handbag or a coat over the arm, a bent arm, a hand
    /// on the hip. See [`within_side_ratio`] for the measurements. At least 1
    /// (1 = a strict mirror of the narrower side).
    pub max_side_ratio: Option<f64>,
}

/// The least [`CutConfig::cut_height`]: the cut skips crops under 16 px (the seeds need
/// rows for the head band, the chest and the legs' band, and GrabCut at least 10 pixels
/// of each certain label), and a cut height under it would shrink every crop below that.
pub const MIN_CUT_HEIGHT: i32 = 16;

impl CutConfig {
    /// Every field in the range its comment gives and the seed zones in order (see
    /// [`CutConfig`]), or [`GhdError::Config`] naming the field.
    pub fn validate(&self) -> Result<(), GhdError> {
        self.validate_sizes()?;
        self.validate_zones()?;
        self.validate_template()?;
        if let Some(m) = &self.min_extent {
            m.validate().map_err(|e| e.within("min_extent"))?;
        }
        check_some("max_side_ratio", self.max_side_ratio, Span::AtLeast(1.0))
    }

    /// The cut's size, models and head count.
    fn validate_sizes(&self) -> Result<(), GhdError> {
        whole(
            "cut_height",
            "",
            self.cut_height,
            (MIN_CUT_HEIGHT.into(), i64::MAX),
        )?;
        if let CutModels::Relearnt(n) = self.models {
            whole("models", "Relearnt iterations", n, (1, i64::MAX))?;
        }
        count("max_people", self.max_people)
    }

    /// The seed zones: each size above 0, across the axis and down from the chin in order.
    fn validate_zones(&self) -> Result<(), GhdError> {
        let (chest, torso, crop) = (
            self.chest_half_width,
            self.torso_half_width,
            self.crop_half_width,
        );
        check("chest_half_width", chest, POSITIVE)?;
        check("torso_half_width", torso, POSITIVE)?;
        check("crop_half_width", crop, POSITIVE)?;
        let got = format!("chest {chest}, torso {torso}, crop {crop}");
        let order = "chest_half_width ≤ torso_half_width ≤ crop_half_width";
        ordered(
            "torso_half_width",
            chest <= torso && torso <= crop,
            order,
            got,
        )?;
        let ((top, bottom), legs, below) = (self.chest_rows, self.legs_from, self.crop_below_chin);
        check("chest_rows.0", top, NON_NEGATIVE)?;
        check("chest_rows.1", bottom, POSITIVE)?;
        check("legs_from", legs, POSITIVE)?;
        check("crop_below_chin", below, POSITIVE)?;
        let got =
            format!("chest_rows ({top}, {bottom}), legs_from {legs}, crop_below_chin {below}");
        let order = "chest_rows.0 < chest_rows.1 ≤ legs_from < crop_below_chin";
        let down = top < bottom && bottom <= legs && legs < below;
        ordered("chest_rows", down, order, got)
    }

    /// The template's fill, placement limit and the box's coverage.
    fn validate_template(&self) -> Result<(), GhdError> {
        check("coverage", self.coverage, UNIT)?;
        check("template_fill", self.template_fill, SHARE)?;
        check(
            "template_max_below_chin",
            self.template_max_below_chin,
            POSITIVE,
        )
    }
}

/// How the cut learns its two colour models, and over which pixels it cuts.
///
/// Both start from k-means over the whole crop's seed labels, so the head above the chin
/// and the legs below `legs_from` teach the background model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CutModels {
    /// OpenCV's GrabCut over the whole crop for this many iterations (at least 1, else
    /// GrabCut returns the seeds uncut; [`CutConfig::validate`]): before
    /// every graph cut the models are re-learnt from the current labels, the first time
    /// from the seeds, then from the previous cut's own output. The photo's detector: 3.
    Relearnt(i32),
    /// The models from the seeds' k-means alone, frozen, and one graph cut over the rows
    /// that may be garment (from just above the chin to `legs_from`, one certain
    /// background row kept on each side so their edges to the garment stay). The live
    /// frames' detector ([`super::GhdConfig::cut_cnn_frames`]): on the frames, re-learning
    /// from the cut's own output acquired no more people, and with three iterations the cut
    /// was over half of a frame's GHD cost (docs/vision.md §4.1).
    Seeded,
}

/// The least upper body a person's head implies, in head units `u` about the
/// body axis and below the chin. Why: the cut's box misses what the garment
/// model cannot separate — sleeves and arms in the background's colour, a
/// long top whose lower half matches the legs' colour model — while the
/// labelled upper body still spans the shoulders and reaches the waist.
/// Both parts are needed (the shoulders' half-width φ²/2 and the waist 2φ
/// below the chin, the body model of vision.md §2.2); each alone raises
/// upper_hit_50 less than the two together. The template is placed before
/// this, so purity does not change.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MinExtent {
    /// Half-width about the body axis, head units (above 0).
    pub half_width: f64,
    /// Reach below the chin, head units (above 0).
    pub below_chin: f64,
}

impl MinExtent {
    /// Both lengths above 0 and finite, or [`GhdError::Config`] naming the field.
    pub fn validate(&self) -> Result<(), GhdError> {
        check("half_width", self.half_width, POSITIVE)?;
        check("below_chin", self.below_chin, POSITIVE)
    }

    /// The body model of vision.md §2.2–2.3: shoulders φ² head widths wide
    /// (table D, δ = φ²), the waist two head heights (head height = φ head
    /// widths, table C) below the chin.
    pub fn body_model() -> Self {
        Self {
            half_width: PHI * PHI / 2.0,
            below_chin: 2.0 * PHI,
        }
    }

    /// `upper` grown to this extent about anchor `a`, clipped to `iw × ih`.
    pub fn apply(&self, upper: &Region, a: &HeadAnchor, iw: f64, ih: f64) -> Region {
        let hw = self.half_width * a.unit;
        let x0 = upper.x.min(a.axis - hw);
        let x1 = upper.right().max(a.axis + hw);
        let y1 = upper.bottom().max(a.chin + self.below_chin * a.unit);
        Region::new(x0, upper.y, x1 - x0, y1 - upper.y).clipped(iw, ih)
    }
}

impl Default for CutConfig {
    fn default() -> Self {
        Self {
            crop_half_width: 3.0,
            crop_below_chin: 6.2,
            cut_height: 128,
            models: CutModels::Relearnt(3),
            chest_half_width: 0.35,
            chest_rows: (0.7, 1.8),
            torso_half_width: PHI * PHI / 2.0 + 0.4,
            legs_from: 4.6,
            coverage: 0.2,
            template_fill: 0.9,
            template_placement: Placement::Centroid,
            template_max_below_chin: 2.0,
            max_people: 2,
            template_avoids_skin: false,
            min_extent: None,
            max_side_ratio: None,
        }
    }
}

/// What the cut found, in working pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct CutResult {
    /// Upper-body (garment) box.
    pub upper_body: Region,
    /// The box before [`CutConfig::max_side_ratio`] (⊇ `upper_body`): what
    /// is joined beside the garment — a bag, an arm — is still the person's
    /// (CCP's person box holds accessories), so the person box spans it.
    pub reach: Region,
    /// Template square inside the garment.
    pub template: Region,
    /// Garment mask over the whole working image (255 = garment).
    pub garment: Mask,
}

/// The person's head as the cut sees it: body axis x, chin y and head unit u.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadAnchor {
    /// Body axis (x of the face or head centre).
    pub axis: f64,
    /// Chin row.
    pub chin: f64,
    /// Head unit in pixels.
    pub unit: f64,
}

impl HeadAnchor {
    /// From a face box (preferred: the cascade places it well) or else the head region.
    pub fn new(head: &Region, face: Option<&Region>) -> Self {
        match face {
            Some(f) => Self {
                axis: f.cx(),
                chin: f.bottom() + 0.1 * f.w,
                unit: f.w,
            },
            None => Self {
                axis: head.cx(),
                chin: head.y + head.w * PHI * 0.85,
                unit: head.w * 0.85,
            },
        }
    }
}

/// GrabCut seed labels for a crop of `w × h` cut pixels, with the body axis,
/// chin row and head unit `u` already in cut pixels.
fn seed_mask(w: usize, h: usize, axis: f64, chin: f64, u: f64, cfg: &CutConfig) -> Vec<u8> {
    let mut m = vec![imgproc::GC_PR_BGD as u8; w * h];
    let mut put = |x0: f64, x1: f64, y0: f64, y1: f64, v: i32| {
        let c = |v: f64, max: usize| (v.max(0.0) as usize).min(max);
        let (x0, x1, y0, y1) = (c(x0, w), c(x1.ceil(), w), c(y0, h), c(y1.ceil(), h));
        for y in y0..y1 {
            m[y * w + x0..y * w + x1].fill(v as u8);
        }
    };
    let th = cfg.torso_half_width * u;
    put(
        axis - th,
        axis + th,
        chin,
        chin + cfg.legs_from * u,
        imgproc::GC_PR_FGD,
    );
    // Head above the chin, the far sides and the feet band are not garment.
    put(0.0, 2.0, 0.0, h as f64, imgproc::GC_BGD);
    put(w as f64 - 2.0, w as f64, 0.0, h as f64, imgproc::GC_BGD);
    let (head_end, legs_start) = between_bands(h, chin, u, cfg);
    put(0.0, w as f64, 0.0, head_end as f64, imgproc::GC_BGD);
    put(0.0, w as f64, legs_start as f64, h as f64, imgproc::GC_BGD);
    let a = HeadAnchor {
        axis,
        chin,
        unit: u,
    };
    let c = chest_seed(&a, cfg);
    put(c.x, c.right(), c.y, c.bottom(), imgproc::GC_FGD);
    m
}

/// The rows `[head_end, legs_start)` between [`seed_mask`]'s two certain-background bands
/// of a crop `h` rows high: the head's, above just over the chin, and the legs', from
/// `legs_from` down.
fn between_bands(h: usize, chin: f64, u: f64, cfg: &CutConfig) -> (usize, usize) {
    let row = |v: f64| (v.max(0.0) as usize).min(h);
    (row((chin - 0.05 * u).ceil()), row(chin + cfg.legs_from * u))
}

/// The rows `[top, bottom)` of a `h`-row crop that [`CutModels::Seeded`] cuts: those
/// between [`seed_mask`]'s certain bands, plus one certain row on each side.
fn garment_rows(h: usize, chin: f64, u: f64, cfg: &CutConfig) -> (usize, usize) {
    let (head_end, legs_start) = between_bands(h, chin, u, cfg);
    let top = head_end.saturating_sub(1);
    let bottom = (legs_start + 1).min(h);
    (top, bottom.max(top + 1).min(h))
}

/// The component of `fg` (4-neighbour) holding pixel `seed`, as a 0/255 mask.
fn component(fg: &[bool], w: usize, h: usize, seed: (usize, usize)) -> Vec<u8> {
    let mut out = vec![0u8; w * h];
    let start = seed.1 * w + seed.0;
    if seed.0 >= w || seed.1 >= h || !fg[start] {
        return out;
    }
    let mut stack = vec![start];
    out[start] = 255;
    while let Some(i) = stack.pop() {
        let (x, y) = (i % w, i / w);
        let mut n = [None; 4];
        if x > 0 {
            n[0] = Some(i - 1);
        }
        if x + 1 < w {
            n[1] = Some(i + 1);
        }
        if y > 0 {
            n[2] = Some(i - w);
        }
        if y + 1 < h {
            n[3] = Some(i + w);
        }
        for j in n.into_iter().flatten() {
            if fg[j] && out[j] == 0 {
                out[j] = 255;
                stack.push(j);
            }
        }
    }
    out
}

/// The robust box of the non-zero pixels (exclusive ends): rows and columns
/// holding less than `coverage` of the fullest one's count are ignored at the ends.
pub fn robust_box(
    m: &[u8],
    w: usize,
    h: usize,
    coverage: f64,
) -> Option<(usize, usize, usize, usize)> {
    let rows: Vec<usize> = (0..h)
        .map(|y| m[y * w..(y + 1) * w].iter().filter(|&&v| v != 0).count())
        .collect();
    let cols: Vec<usize> = (0..w)
        .map(|x| (0..h).filter(|&y| m[y * w + x] != 0).count())
        .collect();
    let span = |v: &[usize]| {
        let max = *v.iter().max()? as f64;
        let keep = |c: &usize| *c > 0 && *c as f64 >= coverage * max;
        Some((v.iter().position(keep)?, v.iter().rposition(keep)? + 1))
    };
    let (x0, x1) = span(&cols)?;
    let (y0, y1) = span(&rows)?;
    Some((x0, y0, x1, y1))
}

/// `upper` with its wider side about `axis` cut to `ratio` (≥ 1) times the
/// narrower one ([`CutConfig::max_side_ratio`]); unchanged when the axis is
/// not inside it.
///
/// Why: what the cut joins to one side of a garment (a handbag, a coat over
/// an arm, a hand on the hip) is not symmetric, the garment is. A strict
/// mirror (ratio 1.0) cuts real garments; 1.3 sits in the middle of the
/// ratios that helped on either half of CCP. The face's axis is used, not
/// the garment's median column: it gave the wider range of good ratios. The
/// person box is left alone (it spans [`CutResult::reach`]: CCP's person
/// includes accessories). A head leaning off the body axis is the case this
/// rule gets wrong.
pub fn within_side_ratio(upper: &Region, axis: f64, ratio: f64) -> Region {
    let (left, right) = (axis - upper.x, upper.right() - axis);
    if left <= 0.0 || right <= 0.0 {
        return *upper;
    }
    let most = left.min(right) * ratio;
    let (left, right) = (left.min(most), right.min(most));
    Region::new(axis - left, upper.y, left + right, upper.h)
}

/// The certain-garment chest patch below anchor `a` (in `a`'s pixels).
fn chest_seed(a: &HeadAnchor, cfg: &CutConfig) -> Region {
    let (r0, r1) = cfg.chest_rows;
    let ch = cfg.chest_half_width * a.unit;
    Region::new(
        a.axis - ch,
        a.chin + r0 * a.unit,
        2.0 * ch,
        (r1 - r0) * a.unit,
    )
}

/// The garment mask `m` (`w` wide) without its skin-coloured pixels inside
/// `rect` — arms, a neckline and hands are not clothing — or None when most
/// of the `chest` is skin-coloured: then the garment itself is (reds, beiges,
/// browns fall in the skin box) and `m` stays as it is, since clearing would
/// leave no template (clearing a skin-coloured garment too drops red, beige
/// and brown garments' purity to almost nothing).
fn without_skin(
    bgr: &Mat,
    rect: Rect,
    m: &[u8],
    w: usize,
    chest: &Region,
) -> Result<Option<Vec<u8>>, GhdError> {
    let skin_mat = skin_in(bgr, rect)?;
    let skin = skin_mat.data_bytes()?;
    let (rx, ry, rw) = (rect.x as usize, rect.y as usize, rect.width as usize);
    let is_skin = |x: usize, y: usize| skin[(y - ry) * rw + (x - rx)] != 0;
    let (cx0, cy0, cx1, cy1) = chest.pixel_bounds(rx + rw, ry + rect.height as usize);
    let (cx0, cy0) = (cx0.max(rx), cy0.max(ry));
    let total = (cx1.saturating_sub(cx0) * cy1.saturating_sub(cy0)).max(1);
    let on = (cy0..cy1)
        .flat_map(|y| (cx0..cx1).map(move |x| (x, y)))
        .filter(|&(x, y)| is_skin(x, y))
        .count();
    if on * 2 > total {
        return Ok(None);
    }
    let mut out = m.to_vec();
    for y in ry..ry + rect.height as usize {
        for x in rx..rx + rw {
            if is_skin(x, y) {
                out[y * w + x] = 0;
            }
        }
    }
    Ok(Some(out))
}

/// Segment the upper garment of the person anchored at `a` in `bgr`
/// (working image) and return its box and template, or None when the crop
/// is degenerate (too small, off the image).
pub fn cut_upper_body(
    bgr: &Mat,
    a: &HeadAnchor,
    cfg: &CutConfig,
) -> Result<Option<CutResult>, GhdError> {
    let (iw, ih) = (bgr.cols().max(0) as usize, bgr.rows().max(0) as usize);
    let u = a.unit;
    let crop = Region::new(
        a.axis - cfg.crop_half_width * u,
        a.chin - 2.0 * u,
        2.0 * cfg.crop_half_width * u,
        (cfg.crop_below_chin + 2.0) * u,
    )
    .clipped(iw as f64, ih as f64);
    let (x0, y0, x1, y1) = crop.pixel_bounds(iw, ih);
    if x1 - x0 < 16 || y1 - y0 < 16 || u < 4.0 || a.chin >= ih as f64 {
        return Ok(None);
    }
    let crop_rect = Rect::new(x0 as i32, y0 as i32, (x1 - x0) as i32, (y1 - y0) as i32);
    let roi = Mat::roi(bgr, crop_rect)?;
    let q = (cfg.cut_height as f64 / (y1 - y0) as f64).min(1.0);
    let (cw, ch) = (
        (((x1 - x0) as f64 * q).round() as usize).max(8),
        (((y1 - y0) as f64 * q).round() as usize).max(8),
    );
    let mut small = Mat::default();
    imgproc::resize(
        &roi,
        &mut small,
        Size::new(cw as i32, ch as i32),
        0.0,
        0.0,
        imgproc::INTER_AREA,
    )?;
    let (axis, chin) = ((a.axis - x0 as f64) * q, (a.chin - y0 as f64) * q);
    let seeds = seed_mask(cw, ch, axis, chin, u * q, cfg);
    // GrabCut's mixture models need a few samples of each side.
    let count = |v: i32| seeds.iter().filter(|&&s| s as i32 == v).count();
    if count(imgproc::GC_FGD) < 10 || count(imgproc::GC_BGD) < 10 {
        return Ok(None);
    }
    let mut mask =
        Mat::new_rows_cols_with_default(ch as i32, cw as i32, CV_8UC1, Scalar::all(0.0))?;
    mask.data_bytes_mut()?.copy_from_slice(&seeds);
    let (mut bgd, mut fgd) = (Mat::default(), Mat::default());
    core::set_rng_seed(GRABCUT_SEED)?;
    // Both start from k-means over the whole crop; `Relearnt` goes on over it, `Seeded`
    // stops there and cuts the garment rows with the models frozen.
    let iterations = match cfg.models {
        CutModels::Relearnt(n) => n,
        CutModels::Seeded => 0,
    };
    imgproc::grab_cut(
        &small,
        &mut mask,
        Rect::default(),
        &mut bgd,
        &mut fgd,
        iterations,
        imgproc::GC_INIT_WITH_MASK,
    )?;
    if cfg.models == CutModels::Seeded {
        let (top, bottom) = garment_rows(ch, chin, u * q, cfg);
        let rows = Rect::new(0, top as i32, cw as i32, (bottom - top) as i32);
        let band = Mat::roi(&small, rows)?;
        let mut band_mask = Mat::roi_mut(&mut mask, rows)?;
        imgproc::grab_cut(
            &band,
            &mut band_mask,
            Rect::default(),
            &mut bgd,
            &mut fgd,
            1,
            imgproc::GC_EVAL_FREEZE_MODEL,
        )?;
    }
    let labels = mask.data_bytes()?;
    let fg: Vec<bool> = labels
        .iter()
        .map(|&v| v as i32 == imgproc::GC_FGD || v as i32 == imgproc::GC_PR_FGD)
        .collect();
    let seed = (
        axis.max(0.0) as usize,
        (chin + cfg.chest_rows.0 * u * q).max(0.0) as usize,
    );
    let garment_small = component(&fg, cw, ch, seed);
    let Some(b) = robust_box(&garment_small, cw, ch, cfg.coverage) else {
        return Ok(None);
    };
    // Back to working pixels: the mask at working size for the template and the caller.
    let mut garment = Mask::new(iw, ih);
    let inv = 1.0 / q;
    for y in y0..y1 {
        let sy = (((y - y0) as f64 + 0.5) * q) as usize;
        for x in x0..x1 {
            let sx = (((x - x0) as f64 + 0.5) * q) as usize;
            if garment_small[sy.min(ch - 1) * cw + sx.min(cw - 1)] != 0 {
                garment.data[y * iw + x] = 255;
            }
        }
    }
    let upper = Region::new(
        x0 as f64 + b.0 as f64 * inv,
        y0 as f64 + b.1 as f64 * inv,
        (b.2 - b.0) as f64 * inv,
        (b.3 - b.1) as f64 * inv,
    )
    .clipped(iw as f64, ih as f64);
    let ub = upper.pixel_bounds(iw, ih);
    let cleared = if cfg.template_avoids_skin {
        without_skin(bgr, crop_rect, &garment.data, iw, &chest_seed(a, cfg))?
    } else {
        None
    };
    let template = template_in(
        cleared.as_deref().unwrap_or(&garment.data),
        (iw, ih),
        ub,
        cfg.template_fill,
        cfg.template_placement,
        a.chin + cfg.template_max_below_chin * u,
    );
    let upper = match &cfg.min_extent {
        Some(m) => m.apply(&upper, a, iw as f64, ih as f64),
        None => upper,
    };
    let reach = upper;
    let upper = match cfg.max_side_ratio {
        Some(r) => within_side_ratio(&upper, a.axis, r),
        None => upper,
    };
    Ok(Some(CutResult {
        upper_body: upper,
        reach,
        template,
        garment,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ghd::GhdConfig;
    use opencv::core::CV_8UC3;

    #[test]
    fn min_extent_grows_a_narrow_short_box_and_keeps_a_large_one() {
        let a = HeadAnchor {
            axis: 100.0,
            chin: 50.0,
            unit: 20.0,
        };
        let m = MinExtent::body_model();
        let grown = m.apply(&Region::new(90.0, 55.0, 20.0, 45.0), &a, 400.0, 400.0);
        let hw = PHI * PHI / 2.0 * 20.0;
        assert!((grown.x - (100.0 - hw)).abs() < 1e-9, "{grown:?}");
        assert!((grown.right() - (100.0 + hw)).abs() < 1e-9, "{grown:?}");
        assert!((grown.bottom() - (50.0 + 2.0 * PHI * 20.0)).abs() < 1e-9);
        assert_eq!(grown.y, 55.0, "the top is the cut's");
        let large = Region::new(50.0, 55.0, 100.0, 145.0);
        assert_eq!(m.apply(&large, &a, 400.0, 400.0), large);
        let clipped = m.apply(&Region::new(90.0, 55.0, 20.0, 45.0), &a, 120.0, 100.0);
        assert_eq!((clipped.right(), clipped.bottom()), (120.0, 100.0));
    }

    /// BGR (120, 160, 220): Cr ≈ 161, Cb ≈ 98, inside the skin box.
    const SKIN: Scalar = Scalar::new(120.0, 160.0, 220.0, 0.0);

    #[test]
    fn skin_leaves_the_template_mask_unless_the_chest_is_skin_coloured() {
        let mut img =
            Mat::new_rows_cols_with_default(40, 40, CV_8UC3, Scalar::new(200.0, 60.0, 20.0, 0.0))
                .unwrap_or_default();
        let arm = Rect::new(0, 0, 10, 40);
        imgproc::rectangle(&mut img, arm, SKIN, -1, imgproc::LINE_8, 0).unwrap_or_default();
        let garment = vec![255u8; 40 * 40];
        let all = Rect::new(0, 0, 40, 40);
        let cloth_chest = Region::new(20.0, 10.0, 10.0, 10.0);
        let out = without_skin(&img, all, &garment, 40, &cloth_chest)
            .unwrap_or_else(|e| panic!("{e}"))
            .unwrap_or_else(|| panic!("a cloth chest clears the skin"));
        assert!(out
            .iter()
            .enumerate()
            .all(|(i, &v)| (v == 0) == (i % 40 < 10)));
        let skin_chest = Region::new(0.0, 10.0, 10.0, 10.0);
        let kept =
            without_skin(&img, all, &garment, 40, &skin_chest).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(kept, None, "a skin-coloured garment keeps its pixels");
    }

    #[test]
    fn side_ratio_trims_the_wider_side_only() {
        // Axis at 50: 20 px to the left, 50 px to the right (a bag).
        let b = Region::new(30.0, 10.0, 70.0, 40.0);
        let r = within_side_ratio(&b, 50.0, 1.3);
        assert_eq!((r.x, r.right(), r.y, r.h), (30.0, 76.0, 10.0, 40.0));
        // Mirrored: the left side is trimmed.
        let r = within_side_ratio(&Region::new(0.0, 10.0, 70.0, 40.0), 50.0, 1.3);
        assert_eq!((r.x, r.right()), (24.0, 70.0));
        // Within the ratio, or the axis outside the box: unchanged.
        let even = Region::new(30.0, 10.0, 45.0, 40.0);
        assert_eq!(within_side_ratio(&even, 50.0, 1.3), even);
        assert_eq!(within_side_ratio(&b, 20.0, 1.3), b);
    }

    #[test]
    fn robust_box_ignores_thin_leaks() {
        let (w, h) = (20, 20);
        let mut m = vec![0u8; w * h];
        for y in 5..15 {
            for x in 4..12 {
                m[y * w + x] = 1;
            }
        }
        m[19 * w + 19] = 1;
        assert_eq!(robust_box(&m, w, h, 0.2), Some((4, 5, 12, 15)));
        assert_eq!(robust_box(&[0; 4], 2, 2, 0.2), None);
    }

    #[test]
    fn component_keeps_only_the_seeded_part() {
        let fg = [true, true, false, true, true, false, false, false, true];
        let c = component(&fg, 3, 3, (0, 0));
        assert_eq!(c, vec![255, 255, 0, 255, 255, 0, 0, 0, 0]);
        assert!(component(&fg, 3, 3, (2, 0)).iter().all(|&v| v == 0));
    }

    /// A drawn person: skin-coloured face, a red shirt from the chin down to
    /// row 260, blue trousers below, on a grey background.
    fn drawn_person() -> Mat {
        let mut img = Mat::new_rows_cols_with_default(400, 240, CV_8UC3, Scalar::all(128.0))
            .unwrap_or_default();
        let mut fill = |r: Rect, c: Scalar| {
            imgproc::rectangle(&mut img, r, c, -1, imgproc::LINE_8, 0).unwrap_or_default()
        };
        fill(
            Rect::new(100, 40, 40, 50),
            Scalar::new(120.0, 160.0, 220.0, 0.0),
        );
        fill(
            Rect::new(70, 95, 100, 165),
            Scalar::new(30.0, 30.0, 200.0, 0.0),
        );
        fill(
            Rect::new(85, 260, 70, 140),
            Scalar::new(160.0, 60.0, 20.0, 0.0),
        );
        img
    }

    #[test]
    fn cut_finds_the_drawn_shirt_and_puts_the_template_on_it() {
        let img = drawn_person();
        let a = HeadAnchor {
            axis: 120.0,
            chin: 92.0,
            unit: 38.0,
        };
        // A photo's models and the live-frame detector's.
        let frames = GhdConfig::cut_cnn_frames().cut.unwrap_or_default();
        for models in [CutConfig::default().models, frames.models] {
            let cfg = CutConfig {
                models,
                ..CutConfig::default()
            };
            let r = cut_upper_body(&img, &a, &cfg)
                .unwrap_or_else(|e| panic!("{e}"))
                .unwrap_or_else(|| panic!("no cut"));
            let truth = Region::new(70.0, 95.0, 100.0, 165.0);
            assert!(
                r.upper_body.iou(&truth) > 0.8,
                "{models:?}: {:?}",
                r.upper_body
            );
            assert!(r.template.intersect(&truth).area() / r.template.area() > 0.95);
        }
    }

    #[test]
    fn the_seeded_cut_spans_the_garment_rows_and_one_certain_row_each_side() {
        let cfg = CutConfig::default();
        let (w, h, axis, chin, u) = (60, 128, 30.0, 31.2, 15.6);
        let seeds = seed_mask(w, h, axis, chin, u, &cfg);
        let certain = |y: usize| {
            seeds[y * w..(y + 1) * w]
                .iter()
                .all(|&s| s as i32 == imgproc::GC_BGD)
        };
        let (top, bottom) = garment_rows(h, chin, u, &cfg);
        assert!(certain(top) && certain(bottom - 1), "{top}..{bottom}");
        assert!(
            (top + 1..bottom - 1).all(|y| !certain(y)),
            "{top}..{bottom}"
        );
        assert!(top > 0 && bottom < h, "the head and the legs are left out");
        assert_eq!(garment_rows(h, -40.0, u, &cfg).0, 0);
        assert_eq!(garment_rows(h, 200.0, u, &cfg), (h - 1, h));
    }

    #[test]
    fn cut_config_rejects_out_of_range_and_out_of_order_settings() {
        assert!(CutConfig::default().validate().is_ok());
        let d = CutConfig::default;
        let cases = [
            (
                CutConfig {
                    models: CutModels::Relearnt(0),
                    ..d()
                },
                "models: Relearnt iterations must be ≥ 1, got 0",
            ),
            (
                CutConfig {
                    cut_height: 8,
                    ..d()
                },
                "cut_height: must be ≥ 16, got 8",
            ),
            (
                CutConfig {
                    max_people: 0,
                    ..d()
                },
                "max_people: must be ≥ 1, got 0",
            ),
            (
                CutConfig {
                    chest_rows: (1.8, 0.7),
                    ..d()
                },
                "chest_rows: must be chest_rows.0 < chest_rows.1 ≤ legs_from < crop_below_chin",
            ),
            (
                CutConfig {
                    legs_from: 7.0,
                    ..d()
                },
                "got chest_rows (0.7, 1.8), legs_from 7, crop_below_chin 6.2",
            ),
            (
                CutConfig {
                    torso_half_width: 3.5,
                    ..d()
                },
                "torso_half_width: must be chest_half_width ≤ torso_half_width ≤ crop_half_width",
            ),
            (
                CutConfig {
                    chest_half_width: f64::NAN,
                    ..d()
                },
                "chest_half_width: must be > 0 and finite, got NaN",
            ),
            (
                CutConfig {
                    coverage: 1.2,
                    ..d()
                },
                "coverage: must be in [0, 1], got 1.2",
            ),
            (
                CutConfig {
                    template_fill: 0.0,
                    ..d()
                },
                "template_fill: must be in (0, 1], got 0",
            ),
            (
                CutConfig {
                    max_side_ratio: Some(0.9),
                    ..d()
                },
                "max_side_ratio: must be ≥ 1 and finite, got 0.9",
            ),
            (
                CutConfig {
                    min_extent: Some(MinExtent {
                        half_width: 0.0,
                        below_chin: 1.0,
                    }),
                    ..d()
                },
                "min_extent.half_width: must be > 0 and finite, got 0",
            ),
        ];
        crate::ghd::check::assert_each_rejected(cases, CutConfig::validate);
        let seeded = CutConfig {
            models: CutModels::Seeded,
            ..d()
        };
        assert!(seeded.validate().is_ok(), "Seeded has no iteration count");
    }

    #[test]
    fn degenerate_anchor_gives_none() {
        let img = drawn_person();
        let off = HeadAnchor {
            axis: 120.0,
            chin: 1000.0,
            unit: 38.0,
        };
        assert!(cut_upper_body(&img, &off, &CutConfig::default())
            .unwrap_or_else(|e| panic!("{e}"))
            .is_none());
    }
}
