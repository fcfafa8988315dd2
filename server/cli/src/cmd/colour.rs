//! `pursuit colour PHOTO --method M [--hue H | --roi x,y,w,h] --out DIR`: run one colour
//! method (vision.md §1) on a photo and write the images people look at — the mask, the mask
//! over the photo, the CCE-enhanced image with its 8-colour segmentation, and the channel maps
//! (hue, purity, brightness) of the space the method works in — plus a JSON summary on stdout.

use std::path::{Path, PathBuf};

use anyhow::Context;
use opencv::core::{Mat, Rect, Scalar, Vec3b, Vec3f, Vector, CV_8UC1, CV_8UC3};
use opencv::imgcodecs;
use opencv::prelude::*;
use pursuit_lab::eval::report::emit_json;
use pursuit_vision::colour::amt::{amt, roi_hue, Selection};
use pursuit_vision::colour::segment::{paint, segment};
use pursuit_vision::colour::{cce, ClassicSpace, ColourConfig, Method, Space};
use serde_json::json;

/// Arguments of `pursuit colour`.
#[derive(clap::Args)]
pub struct Args {
    /// The photo (any format OpenCV reads).
    photo: PathBuf,
    /// Method: hue, hsv, hsl, hcv, hcl, amt, amt-hpb, cce, hpb-sphere1 … hpb-cylinder2.
    #[arg(long, default_value = "amt")]
    method: String,
    /// Desired hue in degrees (0 = red, 120 = green, 240 = blue).
    #[arg(long, conflicts_with = "roi")]
    hue: Option<f64>,
    /// Take the desired hue from this region: x,y,w,h in pixels.
    #[arg(long, value_delimiter = ',', num_args = 4)]
    roi: Option<Vec<i32>>,
    /// Output folder (created if needed).
    #[arg(long)]
    out: PathBuf,
}

/// Run the method and write the images.
pub fn run(args: Args) -> anyhow::Result<()> {
    let method: Method = args.method.parse()?;
    let path = args.photo.to_str().context("non-UTF-8 photo path")?;
    let img = imgcodecs::imread(path, imgcodecs::IMREAD_COLOR)?;
    anyhow::ensure!(!img.empty(), "cannot read image {}", args.photo.display());
    let cfg = ColourConfig::default();
    let hue = match (&args.hue, &args.roi) {
        (Some(h), _) => *h,
        (None, Some(r)) => roi_hue(&img, Rect::new(r[0], r[1], r[2], r[3]), &cfg)?,
        (None, None) => 0.0,
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let mask = method.find(&img, hue, &cfg)?;
    let enhanced = cce::enhance(&img, &cfg)?;
    let (space, analysis) = space_of(method, &img, hue, &cfg)?;
    let mut written = vec![];
    let mut save = |name: &str, m: &Mat| -> anyhow::Result<()> {
        let p = args.out.join(name);
        write(&p, m)?;
        written.push(p.display().to_string());
        Ok(())
    };
    save("mask.png", &mask)?;
    save("overlay.png", &overlay(&img, &mask)?)?;
    save("enhanced.png", &enhanced)?;
    save("segmented.png", &paint(&segment(&enhanced)?)?)?;
    let channels = space.channels(if method == Method::Cce {
        &enhanced
    } else {
        &img
    })?;
    for (k, name) in [
        "channel_hue.png",
        "channel_purity.png",
        "channel_brightness.png",
    ]
    .iter()
    .enumerate()
    {
        save(name, &channel_map(&channels, k)?)?;
    }
    let found = opencv::core::count_non_zero(&mask)?;
    let summary = json!({
        "method": method.name(), "hue": hue, "space": space.name(),
        "pixels": img.rows() * img.cols(), "identified": found,
        "analysis": analysis, "files": written,
    });
    emit_json(&summary, None)
}

/// The space whose channels are shown, and the AMT analysis when the method is an AMT one.
fn space_of(
    method: Method,
    img: &Mat,
    hue: f64,
    cfg: &ColourConfig,
) -> anyhow::Result<(Space, Option<serde_json::Value>)> {
    let selection = match method {
        Method::Hue | Method::Cce => return Ok((Space::Classic(ClassicSpace::Hsv), None)),
        Method::Amt => Selection::Adaptive,
        Method::Fixed(s) => Selection::Fixed(Space::Classic(s)),
        Method::AmtHpb => Selection::Fixed(Space::Hpb(cfg.hpb_variant)),
        Method::Hpb(v) => Selection::Fixed(Space::Hpb(v)),
    };
    let r = amt(img, hue, selection, cfg)?;
    let info = json!({ "analysis": r.analysis, "limits": r.limits });
    Ok((r.space, Some(info)))
}

fn write(path: &Path, img: &Mat) -> anyhow::Result<()> {
    let name = path.to_str().context("non-UTF-8 output path")?;
    anyhow::ensure!(
        imgcodecs::imwrite(name, img, &Vector::new())?,
        "cannot write {name}"
    );
    Ok(())
}

/// The photo darkened to a third outside the mask.
fn overlay(img: &Mat, mask: &Mat) -> anyhow::Result<Mat> {
    let mut out =
        Mat::new_rows_cols_with_default(img.rows(), img.cols(), CV_8UC3, Scalar::all(0.0))?;
    for y in 0..img.rows() {
        let (src, m) = (img.at_row::<Vec3b>(y)?, mask.at_row::<u8>(y)?);
        for ((o, p), &k) in out.at_row_mut::<Vec3b>(y)?.iter_mut().zip(src).zip(m) {
            *o = if k > 0 {
                *p
            } else {
                Vec3b::from([p[0] / 3, p[1] / 3, p[2] / 3])
            };
        }
    }
    Ok(out)
}

/// Channel `k` of a (hue °, purity, brightness) `CV_32FC3` image as 8-bit grey (hue / 360).
fn channel_map(channels: &Mat, k: usize) -> anyhow::Result<Mat> {
    let scale = if k == 0 { 255.0 / 360.0 } else { 255.0 };
    let mut out = Mat::new_rows_cols_with_default(
        channels.rows(),
        channels.cols(),
        CV_8UC1,
        Scalar::all(0.0),
    )?;
    for y in 0..channels.rows() {
        for (o, p) in out
            .at_row_mut::<u8>(y)?
            .iter_mut()
            .zip(channels.at_row::<Vec3f>(y)?)
        {
            *o = (p[k] * scale).round().clamp(0.0, 255.0) as u8;
        }
    }
    Ok(out)
}
