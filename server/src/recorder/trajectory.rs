//! The trajectory CSV of gcs.md §4: one row per loop tick.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use super::events::TickRecord;

/// Trajectory file name inside a recording.
pub const FILE: &str = "trajectory.csv";

/// The header row (gcs.md §4 columns, in this order).
pub const HEADER: &str =
    "t,x,y,z,yaw,vx,vy,vz,battery,mode,target_x,target_y,box_x,box_y,box_w,box_h";

/// The CSV being written.
pub struct TrajectoryCsv {
    out: BufWriter<File>,
    rows: u64,
}

impl TrajectoryCsv {
    /// Creates `path` with its header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{HEADER}")?;
        Ok(Self { out, rows: 0 })
    }

    /// Rows written.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// One row; `t` is seconds since the recording started.
    pub fn row(&mut self, t: f64, tick: &TickRecord) -> std::io::Result<()> {
        writeln!(self.out, "{}", row(t, tick))?;
        self.rows += 1;
        Ok(())
    }

    /// Pushes buffered rows to the file.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Flushes, syncs and closes.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_all()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.3}")).unwrap_or_default()
}

/// The CSV line of a tick (no newline).
pub fn row(t: f64, k: &TickRecord) -> String {
    let [x, y, z, yaw] = k.pose;
    let target = k.target_xy;
    let bbox = k.tracked.map(|b| b.bbox);
    let b = |i: usize| bbox.map(|b| b[i].to_string()).unwrap_or_default();
    format!(
        "{t:.3},{x:.3},{y:.3},{z:.3},{yaw:.2},{:.3},{:.3},{:.3},{},{},{},{},{},{},{},{}",
        k.inputs.vx_mps,
        k.inputs.vy_mps,
        k.vz_mps,
        k.inputs.battery_pct,
        k.mode,
        opt(target.map(|p| p[0])),
        opt(target.map(|p| p[1])),
        b(0),
        b(1),
        b(2),
        b(3),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recorder::events::BoxRecord;
    use pursuit_drone::link::LinkCommand;

    #[test]
    fn a_row_has_every_column_and_empty_cells_when_unseen() {
        let mut k = TickRecord {
            tick: 1,
            frame: Some(3),
            inputs: Default::default(),
            vz_mps: 0.5,
            pose: [1.0, 2.0, 1.5, 90.0],
            mode: "standby".into(),
            order: LinkCommand::Hover,
            tracked: None,
            distance_m: None,
            target_xy: None,
            landed: 0,
        };
        let cols = HEADER.split(',').count();
        let unseen = row(0.5, &k);
        assert_eq!(unseen.split(',').count(), cols);
        assert!(unseen.ends_with(",standby,,,,,,"), "{unseen}");
        k.tracked = Some(BoxRecord {
            bbox: [10, 20, 30, 40],
            tier: Some(1),
            p: 0.9,
            found: true,
        });
        k.target_xy = Some([4.0, -1.0]);
        let seen = row(0.5, &k);
        assert_eq!(seen.split(',').count(), cols);
        assert!(
            seen.ends_with(",standby,4.000,-1.000,10,20,30,40"),
            "{seen}"
        );
        assert!(seen.starts_with("0.500,1.000,2.000,1.500,90.00,"), "{seen}");
    }
}
