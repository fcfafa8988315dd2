//! `pursuit eval colour` harness (evaluation.md): for every image listed in a folder's
//! `red_garments.json`, find red (H_d = 0°) with each colour method and score the mask against
//! the union of that image's listed red-garment regions — F1, precision and recall over all
//! pixels of the image. Works on any folder laid out like `persons/ccp` (`photos/`, `labels/`,
//! `red_garments.json`); file names come only from the JSON.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::report::read_image;
use anyhow::Context;
use opencv::core::{Mat, CV_8UC1};
use opencv::imgcodecs;
use opencv::prelude::*;
use pursuit_vision::colour::{ColourConfig, Method};
use serde::{Deserialize, Serialize};

/// The hue the evaluation looks for: red (evaluation.md).
pub const RED_HUE: f64 = 0.0;

/// One method's score on one image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImageResult {
    /// Method name (`hue`, `amt`, `hpb-cylinder1`, …).
    pub method: String,
    /// Image name as listed in `red_garments.json`.
    pub image: String,
    /// F1 over all pixels.
    pub f1: f64,
    /// Identified pixels that are red-garment pixels.
    pub precision: f64,
    /// Red-garment pixels that were identified.
    pub recall: f64,
}

/// One method's mean over images.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodSummary {
    /// Method name.
    pub method: String,
    /// Images scored.
    pub images: usize,
    /// Mean F1 over those images.
    pub f1_mean: f64,
}

/// The JSON of `pursuit eval colour` (evaluation.md; field names are a stable interface).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColourReport {
    /// Per method and image.
    pub results: Vec<ImageResult>,
    /// Per method.
    pub summary: Vec<MethodSummary>,
}

/// One image to score: its name and the label ids whose union is the ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Image name (`photos/<image>.*`, `labels/<image>.png`).
    pub image: String,
    /// Label ids of the red regions.
    pub label_ids: Vec<u8>,
}

#[derive(Deserialize)]
struct RedGarments {
    regions: Vec<Region>,
}

#[derive(Deserialize)]
struct Region {
    image: String,
    label_id: u8,
}

/// Parse `red_garments.json` text into cases, one per image (sorted by image name).
pub fn parse_cases(json: &str) -> anyhow::Result<Vec<Case>> {
    let list: RedGarments = serde_json::from_str(json).context("red_garments.json")?;
    let mut by_image: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    for r in list.regions {
        by_image.entry(r.image).or_default().push(r.label_id);
    }
    Ok(by_image
        .into_iter()
        .map(|(image, label_ids)| Case { image, label_ids })
        .collect())
}

/// Read the cases of a data folder.
pub fn load_cases(data: &Path) -> anyhow::Result<Vec<Case>> {
    let path = data.join("red_garments.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    parse_cases(&text)
}

/// The photo of `image` under `data/photos/` (any of the usual extensions).
fn photo_path(data: &Path, image: &str) -> anyhow::Result<PathBuf> {
    ["jpg", "jpeg", "png"]
        .iter()
        .map(|ext| data.join("photos").join(format!("{image}.{ext}")))
        .find(|p| p.is_file())
        .with_context(|| {
            format!(
                "no photo for image {image} in {}",
                data.join("photos").display()
            )
        })
}

/// Ground-truth mask (`CV_8UC1`, 255) = label map pixels equal to any of `ids`.
pub fn ground_truth(labels: &Mat, ids: &[u8]) -> anyhow::Result<Mat> {
    anyhow::ensure!(
        labels.typ() == CV_8UC1,
        "label map must be 8-bit single channel"
    );
    let mut out =
        Mat::new_rows_cols_with_default(labels.rows(), labels.cols(), CV_8UC1, 0.0.into())?;
    for y in 0..labels.rows() {
        let src = labels.at_row::<u8>(y)?;
        let dst = out.at_row_mut::<u8>(y)?;
        for (o, l) in dst.iter_mut().zip(src) {
            *o = if ids.contains(l) { 255 } else { 0 };
        }
    }
    Ok(out)
}

/// (precision, recall, F1) of a predicted mask against the truth, over all pixels; 0 where
/// a ratio has nothing to count.
pub fn score(predicted: &Mat, truth: &Mat) -> anyhow::Result<(f64, f64, f64)> {
    anyhow::ensure!(
        predicted.size()? == truth.size()? && predicted.typ() == CV_8UC1 && truth.typ() == CV_8UC1,
        "masks differ in size or type"
    );
    let (mut tp, mut fp, mut fna) = (0u64, 0u64, 0u64);
    for y in 0..truth.rows() {
        for (&p, &t) in predicted
            .at_row::<u8>(y)?
            .iter()
            .zip(truth.at_row::<u8>(y)?)
        {
            match (p > 0, t > 0) {
                (true, true) => tp += 1,
                (true, false) => fp += 1,
                (false, true) => fna += 1,
                _ => {}
            }
        }
    }
    let ratio = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Ok((
        ratio(tp, tp + fp),
        ratio(tp, tp + fna),
        ratio(2 * tp, 2 * tp + fp + fna),
    ))
}

/// Score every method on every case of `data`; `tick` is called after each (image, method).
pub fn evaluate(
    data: &Path,
    methods: &[Method],
    cfg: &ColourConfig,
    mut tick: impl FnMut(),
) -> anyhow::Result<ColourReport> {
    let cases = load_cases(data)?;
    let mut results = Vec::new();
    for case in &cases {
        let photo = read_image(&photo_path(data, &case.image)?, imgcodecs::IMREAD_COLOR)?;
        let label_path = data.join("labels").join(format!("{}.png", case.image));
        let labels = read_image(&label_path, imgcodecs::IMREAD_GRAYSCALE)?;
        anyhow::ensure!(
            labels.size()? == photo.size()?,
            "{} and its photo differ in size",
            label_path.display()
        );
        let truth = ground_truth(&labels, &case.label_ids)?;
        for &m in methods {
            let mask = m.find(&photo, RED_HUE, cfg)?;
            let (precision, recall, f1) = score(&mask, &truth)?;
            results.push(ImageResult {
                method: m.name().to_string(),
                image: case.image.clone(),
                f1,
                precision,
                recall,
            });
            tick();
        }
    }
    Ok(ColourReport {
        summary: summarise(methods, &results),
        results,
    })
}

/// Mean F1 per method, in the order of `methods`.
pub fn summarise(methods: &[Method], results: &[ImageResult]) -> Vec<MethodSummary> {
    methods
        .iter()
        .map(|m| {
            let f1: Vec<f64> = results
                .iter()
                .filter(|r| r.method == m.name())
                .map(|r| r.f1)
                .collect();
            MethodSummary {
                method: m.name().to_string(),
                images: f1.len(),
                f1_mean: if f1.is_empty() {
                    0.0
                } else {
                    f1.iter().sum::<f64>() / f1.len() as f64
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(rows: &[&[u8]]) -> Mat {
        let mut m = Mat::new_rows_cols_with_default(
            rows.len() as i32,
            rows[0].len() as i32,
            CV_8UC1,
            0.0.into(),
        )
        .expect("mat");
        for (y, r) in rows.iter().enumerate() {
            m.at_row_mut::<u8>(y as i32)
                .expect("row")
                .copy_from_slice(r);
        }
        m
    }

    #[test]
    fn scores_count_every_pixel() {
        let truth = mask(&[&[255, 255, 0], &[0, 0, 0]]);
        let pred = mask(&[&[255, 0, 255], &[255, 0, 0]]);
        let (p, r, f1) = score(&pred, &truth).expect("score");
        assert!((p - 1.0 / 3.0).abs() < 1e-12 && (r - 0.5).abs() < 1e-12);
        assert!((f1 - 2.0 / 5.0).abs() < 1e-12);
        let none = mask(&[&[0, 0, 0], &[0, 0, 0]]);
        assert_eq!(score(&none, &truth).expect("score"), (0.0, 0.0, 0.0));
        assert!(score(&mask(&[&[0]]), &truth).is_err());
    }

    #[test]
    fn regions_are_grouped_per_image_and_truth_is_their_union() {
        let json = r#"{"regions":[{"image":"b","label_id":5,"pixels":3},
            {"image":"a","label_id":2},{"image":"b","label_id":7}]}"#;
        let cases = parse_cases(json).expect("parse");
        assert_eq!(
            cases,
            vec![
                Case {
                    image: "a".into(),
                    label_ids: vec![2]
                },
                Case {
                    image: "b".into(),
                    label_ids: vec![5, 7]
                },
            ]
        );
        let labels = mask(&[&[5, 7, 2], &[0, 5, 9]]);
        let t = ground_truth(&labels, &cases[1].label_ids).expect("truth");
        assert_eq!(t.at_row::<u8>(0).expect("row"), &[255, 255, 0]);
        assert_eq!(t.at_row::<u8>(1).expect("row"), &[0, 255, 0]);
        assert!(parse_cases("{}").is_err());
    }

    fn shared_ccp() -> PathBuf {
        let shared = std::env::var_os("PURSUIT_SHARED")
            .map(PathBuf::from)
            .unwrap_or_else(|| {
                PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared"))
            });
        shared.join("data/persons/ccp")
    }

    #[test]
    fn evaluates_the_ccp_red_garments() {
        let data = shared_ccp();
        let methods = [Method::Hue, Method::Amt];
        let mut ticks = 0;
        let report =
            evaluate(&data, &methods, &ColourConfig::default(), || ticks += 1).expect("eval");
        let images = load_cases(&data).expect("cases").len();
        assert!(images > 0);
        assert_eq!(ticks, 2 * images);
        assert_eq!(report.results.len(), 2 * images);
        assert!(report.results.iter().all(|r| (0.0..=1.0).contains(&r.f1)));
        assert_eq!(
            report.summary.iter().map(|s| s.images).collect::<Vec<_>>(),
            vec![images; 2]
        );
        // The plain hue filter takes every grey for red; AMT must do better.
        assert!(
            report.summary[1].f1_mean > report.summary[0].f1_mean,
            "{:?}",
            report.summary
        );
    }
}
