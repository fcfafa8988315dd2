//! The success plot (SVG, OTB style) of a report.

use std::path::Path;

use plotters::prelude::*;

use super::attributes::{Attribute, AttributeRow};
use super::{Report, THRESHOLDS};

/// One curve of a success plot: label, AUC, curve.
type Curve<'a> = (&'a str, f64, &'a [f64; THRESHOLDS]);

/// Draw the success plot (OTB style): one curve per tracker, legend "name \[AUC\]"; with an
/// attribute breakdown in `report`, one more panel per attribute (frames of that attribute).
pub fn plot_success(path: &Path, report: &Report) -> anyhow::Result<()> {
    let overall: Vec<Curve> = report
        .summary
        .iter()
        .map(|r| (r.tracker.as_str(), r.auc, &r.curve))
        .collect();
    if report.attributes.is_empty() {
        let root = SVGBackend::new(path, (720, 540)).into_drawing_area();
        draw_curves(&root, "Success plots of OPE", overall, 22)?;
        root.present()?;
        return Ok(());
    }
    let root = SVGBackend::new(path, (1440, 810)).into_drawing_area();
    let panels = root.split_evenly((2, 3));
    draw_curves(&panels[0], "Success plots of OPE", overall, 18)?;
    for (a, area) in Attribute::ALL.iter().zip(&panels[1..]) {
        let rows: Vec<&AttributeRow> = report
            .attributes
            .iter()
            .filter(|r| r.attribute == *a)
            .collect();
        let frames = rows.first().map_or(0, |r| r.frames);
        let curves = rows
            .iter()
            .map(|r| (r.tracker.as_str(), r.auc, &r.curve))
            .collect();
        let title = format!("{} ({frames} frames)", a.name());
        draw_curves(area, &title, curves, 18)?;
    }
    root.present()?;
    Ok(())
}

/// Success curves on one drawing area, sorted by AUC, legend "name \[AUC\]".
fn draw_curves<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    mut rows: Vec<Curve>,
    font: u32,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", font))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_desc("Overlap threshold")
        .y_desc("Success rate")
        .draw()?;
    rows.sort_by(|a, b| b.1.total_cmp(&a.1));
    for (k, (name, auc, curve)) in rows.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        let points = curve
            .iter()
            .enumerate()
            .map(|(j, &v)| (j as f64 / (THRESHOLDS - 1) as f64, v));
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))?
            .label(format!("{name} [{auc:.3}]"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .border_style(BLACK)
        .background_style(WHITE)
        .draw()?;
    Ok(())
}
