//! What every evaluation and benchmark command shares: a progress bar on
//! stderr, JSON written to a file and/or stdout, and simple bar-chart plots.

use std::path::Path;

use anyhow::Context;
use opencv::imgcodecs;
use opencv::prelude::*;

use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;
use serde::Serialize;

/// A progress bar on stderr for `len` steps of long-running work, labelled `what`.
/// Hidden automatically when stderr is not a terminal.
pub fn progress(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    let style = ProgressStyle::with_template(
        "{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar())
    .progress_chars("=> ");
    bar.set_style(style);
    bar.set_message(what.to_string());
    bar
}

/// Pretty-print `value` as JSON to stdout and, when `path` is given, to that file.
pub fn emit_json<T: Serialize>(value: &T, path: Option<&Path>) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    if let Some(path) = path {
        std::fs::write(path, format!("{text}\n"))
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    println!("{text}");
    Ok(())
}

/// One named group of bars in a [`bar_chart`] (e.g. one detector), each bar a
/// (metric name, value in [0, 1]) pair.
pub struct BarGroup {
    /// Label under the group (method, detector, tracker).
    pub name: String,
    /// The bars of this group, in the same metric order for every group.
    pub bars: Vec<(String, f64)>,
}

/// Draw grouped bars of values in [0, 1] to an SVG file (the extension is not checked).
pub fn bar_chart(path: &Path, title: &str, groups: &[BarGroup]) -> anyhow::Result<()> {
    let metrics = groups.first().map(|g| g.bars.len()).unwrap_or(0).max(1);
    let width = (groups.len() * (metrics * 18 + 24) + 120).max(480) as u32;
    let root = SVGBackend::new(path, (width, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let slots = (groups.len() * (metrics + 1)).max(1);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(44)
        .build_cartesian_2d(0..slots, 0.0..1.0)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(groups.len().max(1))
        .x_label_formatter(&|i| {
            let g = i / (metrics + 1);
            if i % (metrics + 1) == metrics / 2 {
                groups.get(g).map(|g| g.name.clone()).unwrap_or_default()
            } else {
                String::new()
            }
        })
        .draw()?;
    for m in 0..metrics {
        let colour = Palette99::pick(m).to_rgba();
        let bars = groups.iter().enumerate().filter_map(|(g, group)| {
            let value = group.bars.get(m)?.1.clamp(0.0, 1.0);
            let x = g * (metrics + 1) + m;
            Some(Rectangle::new([(x, 0.0), (x + 1, value)], colour.filled()))
        });
        let label = groups
            .first()
            .and_then(|g| g.bars.get(m))
            .map(|b| b.0.clone())
            .unwrap_or_default();
        chart
            .draw_series(bars)?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour.filled()));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE)
        .draw()?;
    root.present()?;
    Ok(())
}

/// Read an image file with OpenCV's `flags` (e.g. `IMREAD_COLOR`); an unreadable or empty
/// image is an error naming the file.
pub fn read_image(path: &Path, flags: i32) -> anyhow::Result<opencv::core::Mat> {
    let name = path.to_str().context("non-UTF-8 path")?;
    let img = imgcodecs::imread(name, flags)?;
    anyhow::ensure!(!img.empty(), "cannot read image {}", path.display());
    Ok(img)
}
