//! `pursuit detect PHOTO --out DIR`: run GHD on one photo and write a panel of
//! every stage like the source's figures (original, orientation map,
//! face/head/shoulder boxes, estimated regions, outlines, segmentation,
//! template), plus the detection as JSON.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context};
use opencv::core::{self, Mat, Point, Rect, Scalar, Size, Vec3b, Vector, CV_8UC3};
use opencv::imgcodecs;
use opencv::imgproc;
use opencv::prelude::*;
use pursuit_lab::eval::report::emit_json;
use pursuit_server::pursuit::PursuitConfig;
use pursuit_vision::ghd::{Candidate, Detection, Ghd, Mask, Plane, Region};
use serde_json::json;

/// Arguments of `pursuit detect`.
#[derive(clap::Args)]
pub struct Args {
    /// The photo of the person.
    photo: PathBuf,
    /// Output folder (created): panel.png and detection.json.
    #[arg(long)]
    out: PathBuf,
    /// GHD variant (default: the station's photo detector, `ghd-cut-cnn`; `ghd` = faithful).
    #[arg(long, conflicts_with = "ghd_config")]
    variant: Option<String>,
    /// A GHD config as JSON instead of a named variant (see `pursuit eval detect --print-config`).
    #[arg(long = "ghd-config")]
    ghd_config: Option<PathBuf>,
}

/// Run GHD on the photo and write the panel and the JSON.
pub fn run(args: Args) -> anyhow::Result<()> {
    let cfg = match (&args.variant, &args.ghd_config) {
        (Some(v), _) => super::ghd_variant(v)?,
        (None, Some(path)) => super::ghd_config_file(path)?,
        (None, None) => PursuitConfig::default().photo_ghd,
    };
    let ghd = Ghd::new(cfg)?;
    let name = args
        .photo
        .to_str()
        .ok_or_else(|| anyhow!("non-UTF-8 path"))?;
    let img = imgcodecs::imread(name, imgcodecs::IMREAD_COLOR)?;
    if img.empty() {
        return Err(anyhow!("cannot read image {}", args.photo.display()));
    }
    let det = ghd.detect(&img)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let panel = panel(&img, &det)?;
    let path = args.out.join("panel.png");
    write_png(&path, &panel)?;
    eprintln!("wrote {}", path.display());
    let summary = json!({
        "variant": ghd.config().name,
        "found": det.best.is_some(),
        "best": det.best.as_ref().map(|c| json!({"probability": c.probability, "case": c.case, "parts": c.parts})),
        "candidates": det.candidates.iter().map(|c| json!({"probability": c.probability, "case": c.case, "parts": c.parts})).collect::<Vec<_>>(),
        "omega": det.debug.blobs.omega,
        "blobs": det.debug.blobs.blobs.len(),
        "faces": det.debug.faces,
        "face_regions": det.debug.face_regions,
        "times": det.times,
    });
    emit_json(&summary, Some(&args.out.join("detection.json")))
}

fn write_png(path: &Path, m: &Mat) -> anyhow::Result<()> {
    let name = path.to_str().ok_or_else(|| anyhow!("non-UTF-8 path"))?;
    if !imgcodecs::imwrite(name, m, &Vector::new())? {
        return Err(anyhow!("cannot write {}", path.display()));
    }
    Ok(())
}

fn colour(b: f64, g: f64, r: f64) -> Scalar {
    Scalar::new(b, g, r, 0.0)
}

fn rect(r: &Region) -> Rect {
    Rect::new(
        r.x.round() as i32,
        r.y.round() as i32,
        r.w.round().max(1.0) as i32,
        r.h.round().max(1.0) as i32,
    )
}

fn draw(m: &mut Mat, r: &Region, c: Scalar, label: &str) -> anyhow::Result<()> {
    imgproc::rectangle(m, rect(r), c, 2, imgproc::LINE_8, 0)?;
    if !label.is_empty() {
        let p = Point::new(r.x.round() as i32 + 2, (r.y.round() as i32 + 12).max(12));
        imgproc::put_text(
            m,
            label,
            p,
            imgproc::FONT_HERSHEY_SIMPLEX,
            0.4,
            c,
            1,
            imgproc::LINE_AA,
            false,
        )?;
    }
    Ok(())
}

/// The orientation map as colour (hue = θ, value = magnitude).
fn orientation_image(mag: &Plane, ori: &Plane) -> anyhow::Result<Mat> {
    let mut hsv =
        Mat::new_rows_cols_with_default(ori.h as i32, ori.w as i32, CV_8UC3, Scalar::all(0.0))?;
    let max = mag.max().max(1e-6);
    for y in 0..ori.h {
        let row = hsv.at_row_mut::<Vec3b>(y as i32)?;
        for (x, px) in row.iter_mut().enumerate() {
            let v = (mag.at(x, y) / max * 4.0).min(1.0) * 255.0;
            *px = Vec3b::from([ori.at(x, y) as u8, 255, v as u8]);
        }
    }
    let mut bgr = Mat::default();
    imgproc::cvt_color_def(&hsv, &mut bgr, imgproc::COLOR_HSV2BGR)?;
    Ok(bgr)
}

/// A mask as an image: each value gets a colour from `palette` (index = value, 0 black).
fn mask_image(m: &Mask, palette: &[[u8; 3]]) -> anyhow::Result<Mat> {
    let mut out =
        Mat::new_rows_cols_with_default(m.h as i32, m.w as i32, CV_8UC3, Scalar::all(0.0))?;
    for y in 0..m.h {
        let row = out.at_row_mut::<Vec3b>(y as i32)?;
        for (x, px) in row.iter_mut().enumerate() {
            let v = m.data[y * m.w + x] as usize;
            if v > 0 {
                *px = Vec3b::from(palette[v.min(palette.len() - 1)]);
            }
        }
    }
    Ok(out)
}

fn boxes_tile(base: &Mat, det: &Detection) -> anyhow::Result<Mat> {
    let mut m = base.try_clone()?;
    for b in &det.debug.blobs.blobs {
        imgproc::rectangle(
            &mut m,
            rect(&b.region),
            colour(120.0, 120.0, 120.0),
            1,
            imgproc::LINE_8,
            0,
        )?;
    }
    for f in &det.debug.faces {
        draw(
            &mut m,
            &f.region,
            colour(0.0, 255.0, 255.0),
            &format!("face {}", f.confidence),
        )?;
    }
    if let Some(c) = &det.best {
        draw(
            &mut m,
            &c.hypothesis.head.region,
            colour(0.0, 0.0, 255.0),
            "head",
        )?;
        draw(
            &mut m,
            &c.hypothesis.shoulder.region,
            colour(255.0, 0.0, 0.0),
            "shoulder",
        )?;
    }
    Ok(m)
}

fn regions_tile(base: &Mat, c: Option<&Candidate>) -> anyhow::Result<Mat> {
    let mut m = base.try_clone()?;
    if let Some(c) = c {
        for (i, b) in c.person.layout.blocks.iter().enumerate() {
            let col = colour(
                ((i * 70) % 256) as f64,
                ((i * 140 + 80) % 256) as f64,
                ((i * 40 + 160) % 256) as f64,
            );
            draw(&mut m, b, col, &(i + 1).to_string())?;
        }
        for g in &c.person.gaps.regions {
            imgproc::rectangle(
                &mut m,
                rect(g),
                colour(255.0, 0.0, 255.0),
                1,
                imgproc::LINE_8,
                0,
            )?;
        }
    }
    Ok(m)
}

fn template_tile(base: &Mat, c: Option<&Candidate>, scale: f64) -> anyhow::Result<Mat> {
    let mut m = base.try_clone()?;
    if let Some(c) = c {
        let p = c.parts.scaled(1.0 / scale);
        draw(&mut m, &p.head, colour(0.0, 0.0, 255.0), "head")?;
        draw(&mut m, &p.upper_body, colour(0.0, 200.0, 0.0), "upper")?;
        draw(&mut m, &p.lower_body, colour(255.0, 0.0, 0.0), "lower")?;
        draw(&mut m, &p.person, colour(255.0, 255.0, 255.0), "")?;
        draw(
            &mut m,
            &p.template,
            colour(0.0, 255.0, 255.0),
            &format!("template p={:.2}", c.probability),
        )?;
    }
    Ok(m)
}

fn panel(img: &Mat, det: &Detection) -> anyhow::Result<Mat> {
    let (w, h) = det.working_size;
    let mut base = Mat::default();
    imgproc::resize(
        img,
        &mut base,
        Size::new(w as i32, h as i32),
        0.0,
        0.0,
        imgproc::INTER_AREA,
    )?;
    let best = det.best.as_ref();
    let empty = Mask::new(w, h);
    let (outline, labels) = best
        .map(|c| (&c.person.figure.outline, &c.mask))
        .unwrap_or((&empty, &empty));
    let g = &det.debug.gradients;
    let tiles = [
        base.try_clone()?,
        orientation_image(&g.magnitude, &g.orientation())?,
        boxes_tile(&base, det)?,
        regions_tile(&base, best)?,
        mask_image(outline, &[[0, 0, 0], [255, 255, 255]])?,
        mask_image(
            labels,
            &[[0, 0, 0], [60, 60, 230], [60, 200, 60], [230, 120, 40]],
        )?,
        template_tile(&base, best, det.scale)?,
    ];
    let mut row1 = Mat::default();
    let mut row2 = Mat::default();
    let blank = Mat::new_rows_cols_with_default(h as i32, w as i32, CV_8UC3, Scalar::all(0.0))?;
    core::hconcat(
        &Vector::<Mat>::from_iter(tiles[..4].iter().cloned()),
        &mut row1,
    )?;
    let mut second: Vec<Mat> = tiles[4..].to_vec();
    match best.and_then(|c| c.garment.as_ref()) {
        Some(g) => second.push(mask_image(g, &[[0, 0, 0], [60, 200, 60]])?),
        None => second.push(blank),
    }
    core::hconcat(&Vector::<Mat>::from_iter(second), &mut row2)?;
    let mut out = Mat::default();
    core::vconcat2(&row1, &row2, &mut out)?;
    Ok(out)
}
