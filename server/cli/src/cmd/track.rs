//! `pursuit track SEQ_DIR --out video.avi`: run one tracker over a sequence and
//! write an MJPG video with the ground truth (white) and the tracked box in its
//! tier's colour (the station's one table, `pursuit::annotate::tier_colour`), and with
//! `--boxes` a CSV of every frame's box beside the truth's, for plotting or diffing runs.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use opencv::core::{Mat, Point, Rect, Scalar};
use opencv::prelude::*;
use opencv::{imgproc, videoio};
use pursuit_lab::eval::{playback, report, track};
use pursuit_server::pursuit::annotate::tier_colour;
use pursuit_vision::tracker::TrackOutput;

/// Arguments of `pursuit track`.
#[derive(clap::Args)]
pub struct Args {
    /// Sequence folder (`img/` + `groundtruth_rect.txt`).
    seq_dir: PathBuf,
    /// Tracker name (`pursuit eval track --help` lists them; e.g. ttt, ttt111, kcf, csrt, mil).
    #[arg(long, default_value = "ttt")]
    tracker: String,
    /// Output video (MJPG in AVI).
    #[arg(long)]
    out: PathBuf,
    /// Scale frames down to this width when wider.
    #[arg(long, default_value_t = 640)]
    width: i32,
    /// Shrink or grow the scene over the sequence to ZOOM times its start size, as
    /// `pursuit eval track --zoom` does.
    #[arg(long)]
    zoom: Option<f64>,
    /// Frame rate written into the video.
    #[arg(long, default_value_t = 15.0)]
    fps: f64,
    /// Also write every frame's box here as CSV: `frame,x,y,w,h,found,confidence,tier`,
    /// then the truth's `gt_x,gt_y,gt_w,gt_h` and their `iou` (empty where the target is
    /// not visible). Frames count from the first visible one, where the tracker starts;
    /// boxes are 0-based pixels of the scaled frame.
    #[arg(long)]
    boxes: Option<PathBuf>,
}

/// The `--boxes` CSV: its header, then one row a frame.
struct BoxesCsv(BufWriter<File>);

impl BoxesCsv {
    fn create(path: &Path) -> anyhow::Result<Self> {
        let file = File::create(path)
            .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", path.display()))?;
        let mut out = BufWriter::new(file);
        writeln!(
            out,
            "frame,x,y,w,h,found,confidence,tier,gt_x,gt_y,gt_w,gt_h,iou"
        )?;
        Ok(Self(out))
    }

    fn row(&mut self, k: usize, o: &TrackOutput, gt: Option<track::BoxF>) -> anyhow::Result<()> {
        let b = o.bbox;
        let tier = o.tier.map(|t| t.to_string()).unwrap_or_default();
        write!(
            self.0,
            "{k},{},{},{},{},{},{:.4},{tier}",
            b.x, b.y, b.width, b.height, o.found, o.confidence
        )?;
        match gt {
            Some(g) => {
                let iou = track::iou(track::BoxF::from_rect(b), g);
                writeln!(
                    self.0,
                    ",{:.2},{:.2},{:.2},{:.2},{iou:.4}",
                    g.x, g.y, g.w, g.h
                )?;
            }
            None => writeln!(self.0, ",,,,,")?,
        }
        Ok(())
    }
}

fn draw(frame: &mut Mat, rect: Rect, colour: Scalar) -> opencv::Result<()> {
    imgproc::rectangle(frame, rect, colour, 2, imgproc::LINE_8, 0)
}

/// Track and write the annotated video.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.width > 0 && args.fps > 0.0,
        "--width and --fps must be positive"
    );
    opencv::core::set_num_threads(1)?;
    let seq = track::Sequence::load(&args.seq_dir)?;
    let start = seq
        .start()
        .ok_or_else(|| anyhow::anyhow!("no visible ground truth in {}", seq.name))?;
    let loaded = playback::load_frames(&seq, start, Some(args.width), args.zoom)?;
    let mut tracker = track::make_tracker(&args.tracker)?;
    // Before the video: a CSV that cannot be written leaves no video behind.
    let mut csv = args.boxes.as_deref().map(BoxesCsv::create).transpose()?;
    let size = loaded.frames[0].size()?;
    let fourcc = videoio::VideoWriter::fourcc('M', 'J', 'P', 'G')?;
    let out = args.out.to_string_lossy();
    let mut writer = videoio::VideoWriter::new(&args.out, fourcc, args.fps, size, true)?;
    anyhow::ensure!(writer.is_opened()?, "cannot open {out} for writing");
    let bar = report::progress(loaded.frames.len() as u64, &args.tracker);
    let truth = |k: usize| loaded.truth[k];
    let init = truth(0).ok_or_else(|| anyhow::anyhow!("no start box"))?;
    let (mut lost, white) = (0usize, Scalar::all(255.0));
    for (k, frame) in loaded.frames.iter().enumerate() {
        let output = if k == 0 {
            tracker.init(frame, init.to_rect())?;
            TrackOutput {
                bbox: init.to_rect(),
                confidence: 1.0,
                tier: Some(1),
                found: true,
            }
        } else {
            tracker.update(frame)?
        };
        lost += usize::from(!output.found);
        let gt = truth(k);
        if let Some(csv) = csv.as_mut() {
            csv.row(k, &output, gt)?;
        }
        let mut canvas = frame.try_clone()?;
        if let Some(gt) = gt {
            draw(&mut canvas, gt.to_rect(), white)?;
        }
        draw(
            &mut canvas,
            output.bbox,
            tier_colour(output.found, output.tier),
        )?;
        let label = format!(
            "{} #{k} tier {:?} p {:.2}",
            tracker.name(),
            output.tier,
            output.confidence
        );
        imgproc::put_text(
            &mut canvas,
            &label,
            Point::new(6, 18),
            imgproc::FONT_HERSHEY_SIMPLEX,
            0.5,
            white,
            1,
            imgproc::LINE_AA,
            false,
        )?;
        writer.write(&canvas)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    writer.release()?;
    if let Some(mut csv) = csv {
        csv.0.flush()?;
    }
    eprintln!(
        "wrote {out}: {} frames, lost in {lost}",
        loaded.frames.len()
    );
    Ok(())
}
