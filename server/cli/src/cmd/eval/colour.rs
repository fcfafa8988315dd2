//! `pursuit eval colour --data DIR [--methods ...] [--json OUT] [--plot OUT.svg]`
//! (evaluation.md): F1 of every colour method on the red garments of a `persons/ccp`-like folder.

use std::path::PathBuf;

use pursuit_lab::eval::colour::evaluate;
use pursuit_lab::eval::report::{bar_chart, emit_json, progress, BarGroup};
use pursuit_vision::colour::{ColourConfig, Method};

/// Arguments of `pursuit eval colour`.
#[derive(clap::Args)]
pub struct Args {
    /// Folder laid out like persons/ccp (photos/, labels/, red_garments.json).
    #[arg(long)]
    data: PathBuf,
    /// Comma-separated methods (default: all): hue, hsv, hsl, hcv, hcl, amt, amt-hpb, cce,
    /// hpb-sphere1, hpb-sphere2, hpb-hemisphere1, hpb-hemisphere2, hpb-cylinder1, hpb-cylinder2.
    #[arg(long, value_delimiter = ',', value_parser = parse_method)]
    methods: Vec<Method>,
    /// Also write the JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write a bar chart of the mean F1 per method (SVG).
    #[arg(long)]
    plot: Option<PathBuf>,
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
        .map_err(|e: pursuit_vision::colour::ColourError| e.to_string())
}

/// Run the evaluation, print/write the JSON and the plot.
pub fn run(args: Args) -> anyhow::Result<()> {
    opencv::core::set_num_threads(1)?;
    let methods = if args.methods.is_empty() {
        Method::all()
    } else {
        args.methods
    };
    let images = pursuit_lab::eval::colour::load_cases(&args.data)?.len();
    let bar = progress((images * methods.len()) as u64, "colour");
    let report = evaluate(&args.data, &methods, &ColourConfig::default(), || {
        bar.inc(1)
    })?;
    bar.finish_and_clear();
    emit_json(&report, args.json.as_deref())?;
    if let Some(path) = &args.plot {
        let groups: Vec<BarGroup> = report
            .summary
            .iter()
            .map(|s| BarGroup {
                name: s.method.clone(),
                bars: vec![("mean F1".to_string(), s.f1_mean)],
            })
            .collect();
        bar_chart(
            path,
            "Red identification: mean F1 per colour method",
            &groups,
        )?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
