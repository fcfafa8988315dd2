//! Cut a person out of any photo with OpenCV GrabCut (drone.md §3 "cut out
//! with the GHD mask refined by OpenCV GrabCut"): [`refined_mask`] starts GrabCut from the
//! station's segmentation of the photo when there is one, [`grabcut_mask`] from a
//! centred rectangle when there is none.

use super::error::WorldError;
use super::sprite::{read, Sprite};
use opencv::core::{self, Mat, Rect, Scalar, Size, CV_8UC1};
use opencv::imgproc;
use opencv::prelude::*;
use std::path::Path;

/// GrabCut works on a copy at most this many pixels on its long side (speed).
const WORK_SIDE_PX: f64 = 320.0;
/// Margins of the initial "probably person" rectangle (share of width, of height): a
/// full-body photo has the person roughly centred and nearly full height.
const MARGINS: (f64, f64) = (0.12, 0.02);
/// GrabCut iterations.
const ITERATIONS: i32 = 5;

/// The photo as GrabCut works on it, at most [`WORK_SIDE_PX`] on its long side (GrabCut's
/// cost grows with the pixels, and a cut-out needs no more), and the scale from photo to it.
fn working_copy(photo: &Mat) -> Result<(Mat, f64), WorldError> {
    let s = (WORK_SIDE_PX / f64::from(photo.cols().max(photo.rows()))).min(1.0);
    let mut small = Mat::default();
    imgproc::resize(
        photo,
        &mut small,
        Size::new(0, 0),
        s,
        s,
        imgproc::INTER_AREA,
    )?;
    Ok((small, s))
}

/// Person mask (255 = person) of a full-body photo, the largest GrabCut foreground blob.
pub fn grabcut_mask(photo: &Mat) -> Result<Mat, WorldError> {
    let (small, _) = working_copy(photo)?;
    let (w, h) = (small.cols(), small.rows());
    let (mx, my) = (
        (f64::from(w) * MARGINS.0) as i32,
        (f64::from(h) * MARGINS.1) as i32,
    );
    let rect = Rect::new(mx, my, w - 2 * mx, h - 2 * my);
    let mut gc = Mat::new_rows_cols_with_default(h, w, CV_8UC1, Scalar::all(0.0))?;
    let (mut bgd, mut fgd) = (Mat::default(), Mat::default());
    imgproc::grab_cut(
        &small,
        &mut gc,
        rect,
        &mut bgd,
        &mut fgd,
        ITERATIONS,
        imgproc::GC_INIT_WITH_RECT,
    )?;
    // GC_FGD = 1 and GC_PR_FGD = 3 have bit 0 set.
    full_size_blob(&gc, photo)
}

/// The seed is grown by this share of its bounding box's width into "probably background"
/// before everything farther out counts as sure background: GHD's blocky mask can miss an
/// arm or a hand, GrabCut decides there.
const SEED_GROW: f64 = 0.25;

/// Person mask (255 = person) of `photo`, by GrabCut started from `seed` (non-zero = person,
/// photo-sized, e.g. GHD's segmentation): the seed is "probably person", a band around it
/// "probably background", the rest background, and two parts the station found surely
/// person:
/// - the middle of `face` (photo pixels, e.g. the face GHD found): GrabCut's person colours
///   are learned mostly from the clothes, and without it skin and hair can go to the
///   background, leaving a headless figure no detector takes for a person;
/// - the inside of `garment` (photo-sized, non-zero = the upper garment GHD's graph cut
///   found, where the station's template comes from): GHD's person mask can be striped
///   with holes across a dark garment, GrabCut then gives the garment to a dark background,
///   and the figure walks the simulated world without the garment the station looks for
///   (a black blouse before a street in `pursuit eval acquire`: C ≈ 0.005 in every view).
///
/// Without a usable seed: [`grabcut_mask`].
pub fn refined_mask(
    photo: &Mat,
    seed: Option<&Mat>,
    face: Option<Rect>,
    garment: Option<&Mat>,
) -> Result<Mat, WorldError> {
    // A seed GrabCut cannot start from (e.g. one covering the whole photo) is no seed.
    seeded(photo, seed, face, garment).or_else(|_| grabcut_mask(photo))
}

/// The share of the face box (centred) marked surely person: its inner half, which holds
/// skin and features whatever background the box's corners catch.
const SURE_FACE_SHARE: f64 = 0.5;

/// The garment mask's inside: eroded by this share of its bounding box's width, so a cut
/// that leaked a little onto the background at its edge marks none of it surely person
/// (docs/simulator.md, "Cut-out").
const SURE_GARMENT_INSET: f64 = 0.15;

fn seeded(
    photo: &Mat,
    seed: Option<&Mat>,
    face: Option<Rect>,
    garment: Option<&Mat>,
) -> Result<Mat, WorldError> {
    let Some(seed) = seed.filter(|m| m.size().ok() == photo.size().ok()) else {
        return grabcut_mask(photo);
    };
    let mut bin = Mat::default();
    imgproc::threshold(seed, &mut bin, 0.0, 255.0, imgproc::THRESH_BINARY)?;
    let b = imgproc::bounding_rect(&bin)?;
    if b.width < 4 || b.height < 8 {
        return grabcut_mask(photo);
    }
    let (small, s) = working_copy(photo)?;
    let mut small_seed = Mat::default();
    imgproc::resize(
        &bin,
        &mut small_seed,
        small.size()?,
        0.0,
        0.0,
        imgproc::INTER_NEAREST,
    )?;
    let grow = ((f64::from(b.width) * s * SEED_GROW).round() as i32).max(3);
    let grown = by_disc(&small_seed, imgproc::MORPH_DILATE, grow)?;
    let mut gc =
        Mat::new_rows_cols_with_default(small.rows(), small.cols(), CV_8UC1, Scalar::all(0.0))?;
    gc.set_to(&Scalar::all(f64::from(imgproc::GC_PR_BGD)), &grown)?;
    gc.set_to(&Scalar::all(f64::from(imgproc::GC_PR_FGD)), &small_seed)?;
    if let Some(f) = face {
        sure_face(&mut gc, f, s)?;
    }
    if let Some(g) = garment.filter(|m| m.size().ok() == photo.size().ok()) {
        let inside = garment_inside(g, small.size()?)?;
        gc.set_to(&Scalar::all(f64::from(imgproc::GC_FGD)), &inside)?;
    }
    let (mut bgd, mut fgd) = (Mat::default(), Mat::default());
    imgproc::grab_cut(
        &small,
        &mut gc,
        Rect::default(),
        &mut bgd,
        &mut fgd,
        ITERATIONS,
        imgproc::GC_INIT_WITH_MASK,
    )?;
    at_photo_size(&seeded_blobs(&foreground(&gc)?, &small_seed)?, photo)
}

/// Marks the inner [`SURE_FACE_SHARE`] of `face` (photo pixels; `s` = working / photo
/// scale) surely person in the GrabCut labels `gc`.
fn sure_face(gc: &mut Mat, face: Rect, s: f64) -> Result<(), WorldError> {
    let (w, h) = (f64::from(face.width) * s, f64::from(face.height) * s);
    let (cx, cy) = (
        f64::from(face.x) * s + w / 2.0,
        f64::from(face.y) * s + h / 2.0,
    );
    let (iw, ih) = (w * SURE_FACE_SHARE, h * SURE_FACE_SHARE);
    let inner = Rect::new(
        (cx - iw / 2.0).round() as i32,
        (cy - ih / 2.0).round() as i32,
        iw.round().max(1.0) as i32,
        ih.round().max(1.0) as i32,
    ) & Rect::new(0, 0, gc.cols(), gc.rows());
    if inner.area() > 0 {
        Mat::roi_mut(gc, inner)?
            .set_to(&Scalar::all(f64::from(imgproc::GC_FGD)), &core::no_array())?;
    }
    Ok(())
}

/// The inside of the photo-sized `garment` mask at the working `size`: eroded by
/// [`SURE_GARMENT_INSET`] of its width (255 = inside). Not intersected with the seed: GHD's
/// person mask can be striped with holes across a dark garment (the figure's gradients are
/// weak there), and the eroded intersection is then empty.
fn garment_inside(garment: &Mat, size: Size) -> Result<Mat, WorldError> {
    let (mut small, mut bin) = (Mat::default(), Mat::default());
    imgproc::resize(garment, &mut small, size, 0.0, 0.0, imgproc::INTER_NEAREST)?;
    imgproc::threshold(&small, &mut bin, 0.0, 255.0, imgproc::THRESH_BINARY)?;
    let width = f64::from(imgproc::bounding_rect(&bin)?.width);
    let inset = ((width * SURE_GARMENT_INSET).round() as i32).max(1);
    by_disc(&bin, imgproc::MORPH_ERODE, inset)
}

/// `mask` dilated or eroded (`op`: `MORPH_DILATE` / `MORPH_ERODE`) by a disc of `radius`
/// pixels, the image's outside counting as neither.
fn by_disc(mask: &Mat, op: i32, radius: i32) -> Result<Mat, WorldError> {
    let kernel = imgproc::get_structuring_element(
        imgproc::MORPH_ELLIPSE,
        Size::new(2 * radius + 1, 2 * radius + 1),
        core::Point::new(-1, -1),
    )?;
    let mut out = Mat::default();
    imgproc::morphology_ex(
        mask,
        &mut out,
        op,
        &kernel,
        core::Point::new(-1, -1),
        1,
        core::BORDER_CONSTANT,
        imgproc::morphology_default_border_value()?,
    )?;
    Ok(out)
}

/// The largest foreground blob of a GrabCut label image, at the photo's size.
fn full_size_blob(gc: &Mat, photo: &Mat) -> Result<Mat, WorldError> {
    at_photo_size(&largest_blob(&foreground(gc)?)?, photo)
}

/// GrabCut's sure and probable foreground as 255 (GC_FGD = 1 and GC_PR_FGD = 3 have bit 0
/// set).
fn foreground(gc: &Mat) -> Result<Mat, WorldError> {
    let (mut fg, mut fg255) = (Mat::default(), Mat::default());
    core::bitwise_and(gc, &Scalar::all(1.0), &mut fg, &core::no_array())?;
    fg.convert_to(&mut fg255, CV_8UC1, 255.0, 0.0)?;
    Ok(fg255)
}

/// A blob smaller than this share of the largest seeded one is a speck, not a body part.
const MIN_PART_SHARE: f64 = 0.01;

/// The foreground components that overlap the seed: GHD's head and body regions are one
/// person even where GrabCut gives the neck or a dark collar between them to the
/// background. The largest blob alone then loses the head, and no detector finds a person in
/// the rendered frame (`pursuit eval acquire` counts such a photo as never proposed).
fn seeded_blobs(fg: &Mat, seed: &Mat) -> Result<Mat, WorldError> {
    let (mut labels, mut stats, mut cents) = (Mat::default(), Mat::default(), Mat::default());
    let n = imgproc::connected_components_with_stats(
        fg,
        &mut labels,
        &mut stats,
        &mut cents,
        8,
        core::CV_32S,
    )?;
    let n = usize::try_from(n).unwrap_or(0);
    let mut touches = vec![false; n];
    for y in 0..labels.rows() {
        let (l, s) = (labels.at_row::<i32>(y)?, seed.at_row::<u8>(y)?);
        for (&id, &v) in l.iter().zip(s) {
            if v != 0 {
                if let Some(t) = usize::try_from(id).ok().and_then(|i| touches.get_mut(i)) {
                    *t = true;
                }
            }
        }
    }
    let area = |i: usize| {
        stats
            .at_2d::<i32>(i as i32, imgproc::CC_STAT_AREA)
            .copied()
            .unwrap_or(0)
    };
    let largest = (1..n).filter(|&i| touches[i]).map(area).max().unwrap_or(0);
    let mut out = Mat::new_rows_cols_with_default(fg.rows(), fg.cols(), CV_8UC1, Scalar::all(0.0))?;
    for i in (1..n).filter(|&i| touches[i]) {
        if f64::from(area(i)) >= MIN_PART_SHARE * f64::from(largest) {
            let mut this = Mat::default();
            core::compare(&labels, &Scalar::all(i as f64), &mut this, core::CMP_EQ)?;
            out.set_to(&Scalar::all(255.0), &this)?;
        }
    }
    Ok(out)
}

/// A working-size mask at the photo's size (255 = person).
fn at_photo_size(blob: &Mat, photo: &Mat) -> Result<Mat, WorldError> {
    let (mut full, mut bin) = (Mat::default(), Mat::default());
    imgproc::resize(
        blob,
        &mut full,
        photo.size()?,
        0.0,
        0.0,
        imgproc::INTER_LINEAR,
    )?;
    imgproc::threshold(&full, &mut bin, 127.0, 255.0, imgproc::THRESH_BINARY)?;
    Ok(bin)
}

/// The largest 8-connected component of a binary mask.
fn largest_blob(mask: &Mat) -> Result<Mat, WorldError> {
    let (mut labels, mut stats, mut cents) = (Mat::default(), Mat::default(), Mat::default());
    let n = imgproc::connected_components_with_stats(
        mask,
        &mut labels,
        &mut stats,
        &mut cents,
        8,
        core::CV_32S,
    )?;
    let best = (1..n)
        .max_by_key(|&i| {
            stats
                .at_2d::<i32>(i, imgproc::CC_STAT_AREA)
                .copied()
                .unwrap_or(0)
        })
        .unwrap_or(0);
    let mut out = Mat::default();
    core::compare(
        &labels,
        &Scalar::all(f64::from(best)),
        &mut out,
        core::CMP_EQ,
    )?;
    if best == 0 {
        out.set_to(&Scalar::all(0.0), &core::no_array())?;
    }
    Ok(out)
}

/// A sprite from any photo file: cut out by `mask_file` when given, else by GrabCut.
pub fn sprite_from_photo_file(
    photo: &Path,
    mask_file: Option<&Path>,
) -> Result<Sprite, WorldError> {
    let img = read(photo, opencv::imgcodecs::IMREAD_COLOR)?;
    let mask = match mask_file {
        Some(m) => read(m, opencv::imgcodecs::IMREAD_GRAYSCALE)?,
        None => grabcut_mask(&img)?,
    };
    if mask.size()? != img.size()? {
        return Err(WorldError::Photo {
            path: photo.to_path_buf(),
            reason: "mask and photo sizes differ".into(),
        });
    }
    Sprite::from_cutout(&img, &mask, img.clone()).map_err(|e| match e {
        WorldError::Photo { reason, .. } => WorldError::Photo {
            path: photo.to_path_buf(),
            reason,
        },
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The light backdrop of the test pictures, against which a dark figure stands out.
    fn backdrop() -> Scalar {
        Scalar::new(200.0, 210.0, 220.0, 0.0)
    }

    /// The dark colour of the test figures' bodies.
    fn dark() -> Scalar {
        Scalar::new(40.0, 30.0, 140.0, 0.0)
    }

    /// A 300 × 200 test picture of the backdrop colour.
    fn backdrop_image() -> Mat {
        Mat::new_rows_cols_with_default(300, 200, core::CV_8UC3, backdrop()).unwrap()
    }

    /// A 300 × 200 mask of the test pictures' size, all background.
    fn empty_mask() -> Mat {
        Mat::new_rows_cols_with_default(300, 200, CV_8UC1, Scalar::all(0.0)).unwrap()
    }

    /// Fills `r` of `m` with `c`.
    fn fill(m: &mut Mat, r: Rect, c: Scalar) {
        imgproc::rectangle(m, r, c, -1, imgproc::LINE_8, 0).unwrap();
    }

    #[test]
    fn grabcut_finds_a_figure_on_a_plain_background() {
        // A dark upright figure on a light, textured-free backdrop.
        let mut img = backdrop_image();
        fill(&mut img, Rect::new(80, 30, 40, 240), dark());
        let m = grabcut_mask(&img).unwrap();
        let r = imgproc::bounding_rect(&m).unwrap();
        assert!((r.x - 80).abs() <= 4 && (r.width - 40).abs() <= 8, "{r:?}");
        assert!((r.height - 240).abs() <= 10, "{r:?}");
    }

    #[test]
    fn a_seed_mask_is_refined_to_the_figure() {
        let mut img = backdrop_image();
        let fig = Rect::new(60, 30, 40, 240);
        fill(&mut img, fig, dark());
        // A blocky seed like GHD's: too wide and too short.
        let mut seed = empty_mask();
        fill(&mut seed, Rect::new(50, 60, 60, 180), Scalar::all(3.0));
        let m = refined_mask(&img, Some(&seed), None, None).unwrap();
        let r = imgproc::bounding_rect(&m).unwrap();
        // Trimmed to the figure's width, grown beyond the seed's height, never past the figure.
        assert!(
            (r.x - fig.x).abs() <= 4 && (r.width - fig.width).abs() <= 8,
            "{r:?}"
        );
        assert!(r.height > 180, "grown past the seed: {r:?}");
        assert!(
            r.y >= fig.y - 4 && r.y + r.height <= fig.y + fig.height + 4,
            "{r:?}"
        );
        // A seed of the wrong size falls back to the rectangle start.
        let small = Mat::new_rows_cols_with_default(10, 10, CV_8UC1, Scalar::all(255.0)).unwrap();
        let m = refined_mask(&img, Some(&small), None, None).unwrap();
        assert!(core::count_non_zero(&m).unwrap() > 0);
    }

    /// A light backdrop with a dark body at (60, 110, 80 × 170) and a head at (80, 30,
    /// 40 × 60) of `head` colour, a backdrop-coloured neck gap of 20 rows between them, and
    /// a blocky seed over head, gap and body, as GHD gives one.
    fn figure_with_a_head(head: Scalar) -> (Mat, Mat) {
        let mut img = backdrop_image();
        fill(&mut img, Rect::new(60, 110, 80, 170), dark());
        fill(&mut img, Rect::new(80, 30, 40, 60), head);
        let mut seed = empty_mask();
        fill(&mut seed, Rect::new(75, 25, 50, 90), Scalar::all(255.0));
        fill(&mut seed, Rect::new(55, 105, 90, 180), Scalar::all(255.0));
        (img, seed)
    }

    fn person_pixels_in(m: &Mat, r: Rect) -> i32 {
        core::count_non_zero(&Mat::roi(m, r).unwrap()).unwrap()
    }

    #[test]
    fn a_head_cut_off_by_the_neck_stays_with_the_body() {
        let (img, seed) = figure_with_a_head(Scalar::new(90.0, 140.0, 200.0, 0.0));
        let m = refined_mask(&img, Some(&seed), None, None).unwrap();
        let head = Rect::new(85, 35, 30, 50);
        assert!(
            person_pixels_in(&m, head) > head.area() / 2,
            "the head is kept though the gap separates it from the body"
        );
        assert_eq!(
            person_pixels_in(&m, Rect::new(80, 95, 40, 10)),
            0,
            "the gap is not"
        );
        assert!(
            person_pixels_in(&m, Rect::new(70, 150, 60, 100)) > 5000,
            "the body is"
        );
    }

    #[test]
    fn the_face_is_surely_person_even_in_the_backdrop_colour() {
        let (img, seed) = figure_with_a_head(backdrop());
        let inner = Rect::new(92, 47, 16, 26);
        let without = refined_mask(&img, Some(&seed), None, None).unwrap();
        assert_eq!(
            person_pixels_in(&without, inner),
            0,
            "GrabCut alone drops it"
        );
        let face = Some(Rect::new(80, 30, 40, 60));
        let with = refined_mask(&img, Some(&seed), face, None).unwrap();
        assert_eq!(person_pixels_in(&with, inner), inner.area());
    }

    #[test]
    fn the_garment_the_station_found_is_surely_person_before_a_backdrop_of_its_colour() {
        let (mut img, seed) = figure_with_a_head(Scalar::new(90.0, 140.0, 200.0, 0.0));
        // The body's upper half in the backdrop's colour: a top before a wall of its colour.
        fill(&mut img, Rect::new(60, 110, 80, 80), backdrop());
        let top = Rect::new(75, 125, 50, 50);
        let without = refined_mask(&img, Some(&seed), None, None).unwrap();
        assert!(
            person_pixels_in(&without, top) < top.area() / 2,
            "GrabCut alone gives most of the top to the backdrop: {}",
            person_pixels_in(&without, top)
        );
        let mut garment = empty_mask();
        fill(&mut garment, Rect::new(58, 108, 84, 84), Scalar::all(255.0));
        let with = refined_mask(&img, Some(&seed), None, Some(&garment)).unwrap();
        assert_eq!(person_pixels_in(&with, top), top.area());
        assert_eq!(
            person_pixels_in(&with, Rect::new(0, 0, 40, 300)),
            0,
            "the backdrop beside the figure stays out"
        );
    }

    #[test]
    fn missing_photo_is_a_typed_error() {
        let e = sprite_from_photo_file(Path::new("/nonexistent.jpg"), None)
            .err()
            .unwrap();
        assert!(matches!(e, WorldError::Photo { .. }));
    }
}
