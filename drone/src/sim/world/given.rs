//! People made from photos users have given: the station keeps the cut-out of
//! every placed target photo in its data folder (opt-out, `sim.keep_photos`), laid out like a
//! persons folder (`photos/<id>.jpg`, `masks/<id>.png`); a world built without a research
//! persons folder gives its own people those looks, newest first, so the default world's
//! people are real photographed persons the detector can find — the generated figures are
//! not (GHD proposed none of them: see docs/simulator.md).

use super::error::WorldError;
use super::scenario::Scenario;
use opencv::core::{Mat, Vector};
use opencv::imgcodecs;
use std::path::{Path, PathBuf};

/// Most photos kept; older ones are deleted.
pub const KEEP: usize = 8;

/// The kept photos of `dir`, newest first: (photo, mask) paths of ids with both files.
pub fn kept(dir: &Path) -> Vec<(PathBuf, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(dir.join("photos")) else {
        return Vec::new();
    };
    let mut ids: Vec<String> = entries
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            name.strip_suffix(".jpg").map(str::to_string)
        })
        .filter(|id| dir.join("masks").join(format!("{id}.png")).is_file())
        .collect();
    ids.sort_unstable();
    ids.reverse();
    ids.into_iter()
        .map(|id| {
            (
                dir.join("photos").join(format!("{id}.jpg")),
                dir.join("masks").join(format!("{id}.png")),
            )
        })
        .collect()
}

/// Keep `photo` and its cut-out `mask` in `dir` under `id` (ids sort by age: use a
/// timestamp), then delete all but the newest [`KEEP`].
pub fn keep(dir: &Path, id: &str, photo: &Mat, mask: &Mat) -> Result<(), WorldError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| WorldError::Io { path, source }
    };
    for sub in ["photos", "masks"] {
        let d = dir.join(sub);
        std::fs::create_dir_all(&d).map_err(io(&d))?;
    }
    let p = dir.join("photos").join(format!("{id}.jpg"));
    let m = dir.join("masks").join(format!("{id}.png"));
    let written =
        imgcodecs::imwrite_def(&p, photo)? && imgcodecs::imwrite(&m, mask, &Vector::new())?;
    if !written {
        return Err(WorldError::Photo {
            path: p,
            reason: "could not be written".into(),
        });
    }
    for (old_p, old_m) in kept(dir).into_iter().skip(KEEP) {
        let _ = std::fs::remove_file(old_p);
        let _ = std::fs::remove_file(old_m);
    }
    Ok(())
}

/// Give every person of `s` without a photo file a kept photo (newest first, round robin);
/// returns how many got one. Nothing changes when `dir` holds none.
pub fn use_kept(s: &mut Scenario, dir: &Path) -> usize {
    let photos = kept(dir);
    if photos.is_empty() {
        return 0;
    }
    let mut n = 0;
    for p in s.people.iter_mut().filter(|p| p.photo_file.is_none()) {
        let (photo, mask) = &photos[n % photos.len()];
        p.photo = None;
        p.photo_file = Some(photo.clone());
        p.mask_file = Some(mask.clone());
        n += 1;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Scalar, CV_8UC1, CV_8UC3};

    #[test]
    fn kept_photos_give_the_scenario_people_their_looks_newest_first() {
        let dir = std::env::temp_dir().join(format!("pursuit-given-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let photo = Mat::new_rows_cols_with_default(40, 20, CV_8UC3, Scalar::all(90.0)).unwrap();
        let mask = Mat::new_rows_cols_with_default(40, 20, CV_8UC1, Scalar::all(255.0)).unwrap();
        let mut s = Scenario::default_scene();
        assert_eq!(use_kept(&mut s, &dir), 0);
        for i in 0..(KEEP + 2) {
            keep(&dir, &format!("{i:03}"), &photo, &mask).unwrap();
        }
        let k = kept(&dir);
        assert_eq!(k.len(), KEEP, "the oldest are deleted");
        assert!(k[0].0.ends_with("009.jpg"));
        assert_eq!(use_kept(&mut s, &dir), s.people.len());
        assert!(s.people[0]
            .photo_file
            .as_ref()
            .unwrap()
            .ends_with("009.jpg"));
        s.validate().unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }
}
