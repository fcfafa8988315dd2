//! GHD on real photos, read at run time from the shared data folder
//! (`$PURSUIT_SHARED` or `<workspace>/../shared`; each test fails, saying how to get the data,
//! when its data is absent):
//! - CCP: the best variant (`ghd-cut-cnn-pure`) puts the template on the upper body and
//!   beats the faithful `ghd` and the Haar upper-body baseline on
//!   upper_hit_50 (HOG gives no upper body, so it scores 0 there); its MTCNN
//!   faces find the subject's head where the Haar cascade's lose it;
//! - dlib_faces group photos: the multi-person candidates include the annotated
//!   people (recall printed; run with `--nocapture` to see it).

use std::path::{Path, PathBuf};

use opencv::core::{Mat, Rect, Size, Vector};
use opencv::imgcodecs;
use opencv::prelude::*;
use pursuit_vision::ghd::{face::load_cascade, Ghd, GhdConfig, Region};

mod data_support;

fn read(path: &Path) -> Mat {
    let m = imgcodecs::imread(path.to_str().unwrap_or_default(), imgcodecs::IMREAD_COLOR)
        .unwrap_or_default();
    assert!(!m.empty(), "cannot read {}", path.display());
    m
}

fn ghd_with(cfg: GhdConfig) -> Ghd {
    match Ghd::new(cfg) {
        Ok(g) => g,
        Err(e) => panic!("face cascade required: {e}"),
    }
}

/// The `upper_body_bbox` of image `id` in CCP's index.json (0-based inclusive → region).
fn upper_box(index: &serde_json::Value, id: &str) -> Option<Region> {
    let b = index["images"][id]["upper_body_bbox"].as_array()?;
    let v: Vec<f64> = b.iter().filter_map(|x| x.as_f64()).collect();
    (v.len() == 4).then(|| Region::new(v[0], v[1], v[2], v[3]))
}

/// The station's detector (the default config, `ghd-cut-cnn`).
fn ghd() -> Ghd {
    ghd_with(GhdConfig::default())
}

/// The best variant on CCP (`pursuit eval detect`), a photo detector.
fn best() -> Ghd {
    ghd_with(GhdConfig::cut_cnn_pure())
}

/// The `head_bbox` of image `id` in CCP's index.json.
fn head_box(index: &serde_json::Value, id: &str) -> Option<Region> {
    let b = index["images"][id]["head_bbox"].as_array()?;
    let v: Vec<f64> = b.iter().filter_map(|x| x.as_f64()).collect();
    (v.len() == 4).then(|| Region::new(v[0], v[1], v[2], v[3]))
}

/// CCP's folder, index and sorted ids (panics, saying how to get them, when absent).
fn ccp() -> (PathBuf, serde_json::Value, Vec<String>) {
    let dir = data_support::shared_data("persons/ccp");
    let path = data_support::shared_data("persons/ccp/index.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let index: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let mut ids: Vec<String> = index["images"]
        .as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default();
    ids.sort();
    assert!(
        ids.len() >= 20,
        "CCP index under {} has too few images",
        dir.display()
    );
    (dir, index, ids)
}

/// The Haar upper-body baseline's most confident box (as `pursuit eval detect` runs it).
fn haar_upper(c: &mut opencv::objdetect::CascadeClassifier, img: &Mat) -> Option<Region> {
    let (mut rects, mut counts) = (Vector::<Rect>::new(), Vector::<i32>::new());
    c.detect_multi_scale2(
        img,
        &mut rects,
        &mut counts,
        1.1,
        3,
        0,
        Size::new(0, 0),
        Size::new(0, 0),
    )
    .ok()?;
    let best = rects.iter().zip(counts.iter()).max_by_key(|(_, n)| *n)?.0;
    Some(Region::new(
        best.x as f64,
        best.y as f64,
        best.width as f64,
        best.height as f64,
    ))
}

#[test]
fn best_variant_beats_faithful_ghd_and_baselines_on_the_upper_body() {
    let (dir, index, ids) = ccp();
    let faithful = ghd_with(GhdConfig::faithful());
    let best = best();
    let cascade = "/usr/share/opencv4/haarcascades/haarcascade_upperbody.xml";
    let mut haar = load_cascade(Path::new(cascade)).unwrap_or_else(|e| panic!("{e}"));
    let upper_of = |g: &Ghd, img: &Mat| g.detect(img).ok()?.best.map(|c| c.parts.upper_body);
    let mut hits = [0usize; 3]; // faithful, best, haar
    let n = 20;
    for id in ids.iter().take(n) {
        let img = read(&dir.join("photos").join(format!("{id}.jpg")));
        let truth = upper_box(&index, id).unwrap_or_default();
        let boxes = [
            upper_of(&faithful, &img),
            upper_of(&best, &img),
            haar_upper(&mut haar, &img),
        ];
        for (h, b) in hits.iter_mut().zip(boxes) {
            *h += usize::from(b.is_some_and(|b| b.iou(&truth) >= 0.5));
        }
    }
    println!(
        "upper_hit_50 on the first {n} CCP photos: ghd {}/{n}, {} {}/{n}, haar {}/{n}, hog 0/{n} (no upper box)",
        hits[0],
        best.config().name,
        hits[1],
        hits[2]
    );
    // The counts are printed above (the cut is seeded, so they repeat); the faithful `ghd` and
    // the Haar baseline get only a few of these 20. The margins leave room for another OpenCV
    // build but fail if the variant loses its lead.
    assert!(hits[1] >= hits[0] + 8, "best variant {hits:?}");
    assert!(hits[1] > hits[2] && hits[1] >= 12, "best variant {hits:?}");
}

#[test]
fn best_variant_puts_the_template_on_the_upper_body() {
    let (dir, index, ids) = ccp();
    let g = best();
    let picked: Vec<&String> = ids.iter().step_by(ids.len() / 10).take(10).collect();
    let mut hits = 0;
    for id in &picked {
        let img = read(&dir.join("photos").join(format!("{id}.jpg")));
        let d = g.detect(&img).unwrap_or_else(|e| panic!("{id}: {e}"));
        let truth = upper_box(&index, id).unwrap_or_default();
        let best = d.best.unwrap_or_else(|| panic!("{id}: no person found"));
        let iou = best.parts.upper_body.iou(&truth);
        // The template should sit mostly on the true upper body.
        let t = best.parts.template;
        let inside = t.intersect(&truth).area() / t.area().max(1.0);
        println!("{id}: upper IoU {iou:.3}, template inside the upper box {inside:.3}");
        hits += usize::from(inside > 0.5);
    }
    // The pure template is placed inside the garment, so nearly every template sits on the
    // upper body (the faithful `ghd` misses several of these 10).
    assert!(
        hits >= 9,
        "template mostly inside the upper body on only {hits} of {}",
        picked.len()
    );
}

/// Face boxes of every image in a dlib XML file: (file, boxes).
fn dlib_boxes(xml: &str) -> Vec<(String, Vec<Region>)> {
    let attr = |s: &str, name: &str| -> Option<f64> {
        let start = s.find(&format!("{name}='"))? + name.len() + 2;
        s[start..].split('\'').next()?.parse().ok()
    };
    let mut out: Vec<(String, Vec<Region>)> = Vec::new();
    for line in xml.lines().map(str::trim) {
        if let Some(rest) = line.strip_prefix("<image file='") {
            out.push((
                rest.split('\'').next().unwrap_or_default().to_string(),
                Vec::new(),
            ));
        } else if line.starts_with("<box ") {
            let r = (|| {
                Some(Region::new(
                    attr(line, "left")?,
                    attr(line, "top")?,
                    attr(line, "width")?,
                    attr(line, "height")?,
                ))
            })();
            if let (Some(r), Some(last)) = (r, out.last_mut()) {
                last.1.push(r);
            }
        }
    }
    out
}

#[test]
fn multi_person_candidates_cover_the_annotated_faces() {
    let dir = data_support::shared_data("persons/dlib_faces");
    let mut images = Vec::new();
    for f in ["training.xml", "testing.xml"] {
        let path = data_support::shared_data(&format!("persons/dlib_faces/{f}"));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        images.extend(dlib_boxes(&text));
    }
    assert!(
        !images.is_empty(),
        "no annotated images under {}",
        dir.display()
    );
    let g = ghd();
    let (mut found, mut total) = (0usize, 0usize);
    for (file, faces) in &images {
        let d = g
            .detect(&read(&dir.join(file)))
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        for face in faces {
            total += 1;
            // A person is covered when a candidate's head box holds the face centre.
            let covered = d.candidates.iter().any(|c| {
                let h = c.parts.head;
                (h.x..h.right()).contains(&face.cx()) && (h.y..h.bottom()).contains(&face.cy())
            });
            found += usize::from(covered);
        }
    }
    let recall = found as f64 / total.max(1) as f64;
    println!("dlib_faces multi-person recall: {found}/{total} = {recall:.3}");
    assert!(total > 30);
    // The recall is printed above; MTCNN's faces (the default variant) find clearly more of
    // these people than the Haar cascades did. Guard against regressions.
    assert!(recall >= 0.85, "recall {recall:.3}");
}

#[test]
fn acquisition_in_a_window_around_the_person_finds_what_the_whole_frame_finds() {
    use pursuit_vision::acquire::{acquire, acquire_in, AcquireConfig, PhotoTarget};
    let (dir, _, _) = ccp();
    // 0010: one person standing in the middle third of an empty street.
    let photo = read(&dir.join("photos/0010.jpg"));
    let (g, cfg) = (ghd(), AcquireConfig::default());
    let target = PhotoTarget::from_photo(&g, &photo, &cfg).unwrap_or_else(|e| panic!("{e}"));
    let whole = acquire(&g, &photo, &target, &cfg).unwrap_or_else(|e| panic!("{e}"));
    let m = whole
        .acquired()
        .unwrap_or_else(|| panic!("the whole photo: not acquired"))
        .score
        .matched;
    let s = m.width;
    let window = Rect::new(m.x - 2 * s, m.y - 2 * s, 5 * s, 6 * s);
    let near = acquire_in(&g, &photo, window, &target, &cfg).unwrap_or_else(|e| panic!("{e}"));
    let n = near
        .acquired()
        .unwrap_or_else(|| panic!("window {window:?}: not acquired"))
        .score
        .matched;
    let centre = |r: Rect| (r.x + r.width / 2, r.y + r.height / 2);
    let (a, b) = (centre(m), centre(n));
    assert!(
        (a.0 - b.0).abs() <= s / 4 && (a.1 - b.1).abs() <= s / 4,
        "whole {m:?} vs window {n:?}"
    );
    // A window beside the person holds nobody; one off the photo holds nothing.
    let beside = Rect::new(0, 0, photo.cols() / 4, photo.rows());
    let empty = acquire_in(&g, &photo, beside, &target, &cfg).unwrap_or_else(|e| panic!("{e}"));
    assert!(empty.acquired().is_none(), "{:?}", empty.acquired());
    let off = Rect::new(-500, -500, 100, 100);
    let none = acquire_in(&g, &photo, off, &target, &cfg).unwrap_or_else(|e| panic!("{e}"));
    assert!(none.candidates.is_empty());
}

#[test]
fn a_candidates_only_detection_keeps_every_candidate() {
    let (dir, _, ids) = ccp();
    // The same face search on photos and frames, so only the bodies differ.
    let mut cfg = GhdConfig::default();
    cfg.face.frames_around_heads = false;
    let (g, station) = (ghd_with(cfg), ghd());
    let mut around_heads = 0;
    for id in ids.iter().take(5) {
        let photo = read(&dir.join(format!("photos/{id}.jpg")));
        let all = g.detect(&photo).unwrap_or_else(|e| panic!("{id}: {e}"));
        let only = g
            .detect_candidates(&photo)
            .unwrap_or_else(|e| panic!("{id}: {e}"));
        assert_eq!(only.candidates, all.candidates, "{id}");
        assert_eq!(only.best, all.candidates.first().cloned(), "{id}");
        // The station's frames search for faces around the heads only, its photos whole.
        let whole = Region::new(
            0.0,
            0.0,
            all.working_size.0 as f64,
            all.working_size.1 as f64,
        );
        let frame = station
            .detect_candidates(&photo)
            .unwrap_or_else(|e| panic!("{id}: {e}"));
        // (The whole frame only when there is no head candidate, as in the spec.)
        let regions = &frame.debug.face_regions;
        if regions != &vec![whole] {
            assert!(!regions.contains(&whole), "{id}: {regions:?}");
            around_heads += 1;
        }
        let photo_search = station
            .detect(&photo)
            .unwrap_or_else(|e| panic!("{id}: {e}"));
        assert_eq!(photo_search.debug.face_regions, vec![whole], "{id}");
    }
    assert!(
        around_heads >= 2,
        "head candidates on only {around_heads} of 5 photos"
    );
}

#[test]
fn cnn_faces_find_the_subject_where_the_cascade_loses_them() {
    let (dir, index, ids) = ccp();
    let (cnn, haar) = (best(), ghd_with(GhdConfig::cut_skin_pure()));
    let on_head = |g: &Ghd, img: &Mat, truth: &Region| {
        let face = g.detect(img).ok()?.best?.parts.face?;
        let c = (face.cx(), face.cy());
        Some((truth.x..truth.right()).contains(&c.0) && (truth.y..truth.bottom()).contains(&c.1))
    };
    let mut hits = [0usize; 2]; // cnn, haar
    let n = 20;
    for id in ids.iter().take(n) {
        let img = read(&dir.join("photos").join(format!("{id}.jpg")));
        let truth = head_box(&index, id).unwrap_or_default();
        for (h, g) in hits.iter_mut().zip([&cnn, &haar]) {
            *h += usize::from(on_head(g, &img, &truth) == Some(true));
        }
    }
    println!(
        "best face on the true head, first {n} CCP photos: MTCNN {}, Haar {}",
        hits[0], hits[1]
    );
    // The Haar cascade loses the subject's face behind sunglasses or under a hat brim (0001
    // and 0016 among these 20); MTCNN finds it.
    assert!(hits[0] >= 19, "{hits:?}");
    assert!(hits[0] > hits[1], "{hits:?}");
}

#[test]
fn mtcnn_gives_a_face_box_with_its_landmarks_in_place() {
    use pursuit_vision::ghd::mtcnn::{Mtcnn, MtcnnConfig};
    let (dir, index, _) = ccp();
    // 0010: one person, facing the camera.
    let img = read(&dir.join("photos/0010.jpg"));
    let truth = head_box(&index, "0010").unwrap_or_default();
    let mut m = Mtcnn::new(&MtcnnConfig::default()).unwrap_or_else(|e| panic!("{e}"));
    let faces = m.detect(&img, None, 24.0).unwrap_or_else(|e| panic!("{e}"));
    let f = faces.first().unwrap_or_else(|| panic!("no face"));
    assert!(f.score > 0.9, "{f:?}");
    assert!(
        truth.intersect(&f.region).area() > 0.8 * f.region.area(),
        "{f:?} vs head {truth:?}"
    );
    let r = &f.region;
    let [le, re, nose, ml, mr] = f.landmarks;
    for (x, y) in f.landmarks {
        assert!(
            (r.x..r.right()).contains(&x) && (r.y..r.bottom()).contains(&y),
            "{f:?}"
        );
    }
    assert!(le.0 < re.0 && ml.0 < mr.0, "left before right: {f:?}");
    assert!(
        le.1.max(re.1) < nose.1 && nose.1 < ml.1.min(mr.1),
        "eyes, nose, mouth: {f:?}"
    );
    // The same face found in a window around it, in the image's pixels.
    let window = Region::centred(r.cx() + 7.0, r.cy() - 5.0, 3.0 * r.w, 3.0 * r.h);
    let near = m
        .detect(&img, Some(window), 24.0)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        near.first().is_some_and(|n| n.region.iou(r) > 0.7),
        "{near:?}"
    );
}

#[test]
fn the_side_ratio_narrows_the_upper_box_and_nothing_else() {
    let (dir, _, ids) = ccp();
    let with = best();
    let mut cfg = GhdConfig::cut_cnn_pure();
    let ratio = cfg.cut.as_ref().and_then(|c| c.max_side_ratio);
    let Some(ratio) = ratio else {
        panic!("the best variant keeps the upper box within a side ratio")
    };
    if let Some(c) = cfg.cut.as_mut() {
        c.max_side_ratio = None;
    }
    let without = ghd_with(cfg);
    let mut narrowed = 0;
    for id in ids.iter().take(20) {
        let img = read(&dir.join("photos").join(format!("{id}.jpg")));
        let best_of = |g: &Ghd| g.detect(&img).ok().and_then(|d| d.best).map(|c| c.parts);
        let (Some(a), Some(b)) = (best_of(&with), best_of(&without)) else {
            panic!("{id}: no person found")
        };
        assert_eq!(a.template, b.template, "{id}: the template moved");
        assert_eq!(a.person, b.person, "{id}: the person box moved");
        assert_eq!(
            (a.upper_body.y, a.upper_body.h),
            (b.upper_body.y, b.upper_body.h)
        );
        let u = (a.upper_body, b.upper_body);
        assert!(
            u.0.x >= u.1.x - 1e-6 && u.0.right() <= u.1.right() + 1e-6,
            "{id}: {u:?}"
        );
        let axis = a.face.unwrap_or(a.head).cx();
        let (l, r) = (axis - u.0.x, u.0.right() - axis);
        assert!(
            l.max(r) <= ratio * l.min(r) + 1.0,
            "{id}: sides {l:.1} / {r:.1}"
        );
        narrowed += usize::from(u.0.w < u.1.w - 1.0);
    }
    // Several of these 20 photos have a side past 1.3 times the other (0016's, for one, is a
    // head leaning off the body axis); the count is printed.
    println!("upper box narrowed on {narrowed} of 20 CCP photos");
    assert!(narrowed >= 2, "narrowed on {narrowed}");
}
