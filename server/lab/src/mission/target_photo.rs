//! `pursuit mission --target-photo ID` (evaluation.md §2.5): fly a scenario with another target
//! photo in the target's role, so that acquisition is measured on photos a scenario was not
//! written for (a user's photo is not chosen either).

use std::path::Path;

use pursuit_drone::sim::world::Scenario;

use super::runner::MissionError;

/// Gives the scenario's target the photo `id` of the persons folder `persons` (laid out like
/// `shared/data/persons/ccp`), in place of its own photo or photo file. Refused, with the
/// scenario unchanged, when the id is not a plain name or the folder has no such photo: the
/// simulator would otherwise give the target a generated look without a word.
pub fn set_target_photo(
    scenario: &mut Scenario,
    persons: Option<&Path>,
    id: &str,
) -> Result<(), MissionError> {
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_alphanumeric()) {
        return Err(MissionError::Option(format!(
            "--target-photo {id:?}: a photo id is letters and digits (e.g. 0003)"
        )));
    }
    let dir = persons.ok_or_else(|| {
        MissionError::Option(
            "--target-photo needs a persons folder (--persons-dir or $PURSUIT_SHARED)".into(),
        )
    })?;
    let file = dir.join("photos").join(format!("{id}.jpg"));
    if !file.is_file() {
        return Err(MissionError::Option(format!(
            "--target-photo {id}: {} does not exist",
            file.display()
        )));
    }
    let i = scenario.target_index().ok_or(MissionError::NoTarget)?;
    let target = &mut scenario.people[i];
    target.photo = Some(id.to_owned());
    target.photo_file = None;
    target.mask_file = None;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_drone::sim::world::scenario::{PersonSpec, Role};

    fn sentry() -> Scenario {
        let file = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../drone/scenarios/sentry.toml"
        );
        Scenario::load(Path::new(file)).unwrap_or_else(|e| panic!("{e}"))
    }

    fn target(s: &Scenario) -> Option<String> {
        s.target_index().and_then(|i| s.people[i].photo.clone())
    }

    fn distractors(s: &Scenario) -> Vec<PersonSpec> {
        s.people
            .iter()
            .filter(|p| p.role != Role::Target)
            .cloned()
            .collect()
    }

    /// A persons folder holding `photos/0003.jpg` (only its existence is checked here).
    fn persons() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        std::fs::create_dir(dir.path().join("photos")).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.path().join("photos/0003.jpg"), b"jpeg")
            .unwrap_or_else(|e| panic!("{e}"));
        dir
    }

    #[test]
    fn the_target_takes_the_photo_and_the_distractors_keep_theirs() {
        let dir = persons();
        let mut s = sentry();
        let others = distractors(&s);
        set_target_photo(&mut s, Some(dir.path()), "0003").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(target(&s).as_deref(), Some("0003"));
        assert_eq!(distractors(&s), others);
    }

    #[test]
    fn a_missing_photo_a_path_or_no_folder_is_refused_and_changes_nothing() {
        let dir = persons();
        let before = target(&sentry());
        for (persons, id) in [
            (Some(dir.path()), "0004"),
            (Some(dir.path()), "../0003"),
            (Some(dir.path()), ""),
            (None, "0003"),
        ] {
            let mut s = sentry();
            let err = set_target_photo(&mut s, persons, id);
            assert!(
                matches!(err, Err(MissionError::Option(_))),
                "{id:?}: {err:?}"
            );
            assert_eq!(target(&s), before, "{id:?}");
        }
    }
}
