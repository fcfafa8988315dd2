//! Scenarios: TOML descriptions of a simulated world (issue 4 item 1, drone.md §3).
//!
//! Every section is optional except what a scene needs; unknown keys are rejected and
//! values are validated on load, so a typo or a negative height is a clear
//! [`WorldError`] naming the field. `drone/scenarios/*.toml` are documented examples;
//! `default.toml` is compiled in as [`Scenario::default_scene`].

mod check;
mod faults;
mod flight;
mod people;
mod scene;

pub use faults::{Fault, FaultEvent, FaultState, Faults};
pub use flight::{interpolate, CalibrationFlight, CalibrationSpec, CameraPath, PoseKey};
pub use people::{AfterEnd, PersonSpec, Role, Waypoint};
pub use scene::{
    BackdropKind, CameraConfig, DroneStart, GroundKind, LightKey, LightRegion, LightingSpec,
    Material, MissionSpec, OccluderKind, OccluderSpec, WorldSpec,
};

use super::error::WorldError;
use super::pose::CameraPose;
use check::{finite, in_range, non_negative, positive};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The built-in default scenario (a target walking in view of a hovering drone).
const DEFAULT_TOML: &str = include_str!("../../../../scenarios/default.toml");

/// Hover altitude after take-off (drone.md §3: "take-off climbs to ~1 m").
pub const HOVER_ALTITUDE_M: f64 = 1.0;

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (used in recordings' `meta.json`).
    pub name: String,
    /// What the scenario exercises.
    #[serde(default)]
    pub description: String,
    /// Seed of everything random (textures, generated looks, noise).
    #[serde(default)]
    pub seed: u64,
    /// Simulated seconds per wall-clock second (the simulator core applies it).
    #[serde(default = "one")]
    pub time_scale: f64,
    /// Suggested mission length (s).
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Extent and looks.
    #[serde(default)]
    pub world: WorldSpec,
    /// Drone start pose.
    #[serde(default)]
    pub drone: DroneStart,
    /// Camera realism.
    #[serde(default)]
    pub camera: CameraConfig,
    /// Lighting.
    #[serde(default)]
    pub lighting: LightingSpec,
    /// People (the target and distractors).
    #[serde(default)]
    pub people: Vec<PersonSpec>,
    /// Walls, pillars and boxes.
    #[serde(default)]
    pub occluders: Vec<OccluderSpec>,
    /// The depth-calibration template and flight.
    #[serde(default)]
    pub calibration: Option<CalibrationSpec>,
    /// Camera path for recordings.
    #[serde(default)]
    pub camera_path: CameraPath,
    /// Link and vehicle faults.
    #[serde(default)]
    pub faults: Faults,
    /// Mission data (patrol waypoints).
    #[serde(default)]
    pub mission: MissionSpec,
}

fn one() -> f64 {
    1.0
}

impl Scenario {
    /// Read, parse and validate a scenario file; relative photo paths are resolved against
    /// the file's folder.
    pub fn load(path: &Path) -> Result<Scenario, WorldError> {
        let text = std::fs::read_to_string(path).map_err(|source| WorldError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Scenario::from_toml(&text, path, base)
    }

    /// Parse and validate TOML text; `origin` names it in errors, `base` resolves paths.
    pub fn from_toml(text: &str, origin: &Path, base: &Path) -> Result<Scenario, WorldError> {
        let mut s: Scenario = toml::from_str(text).map_err(|e| WorldError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string(),
        })?;
        for p in &mut s.people {
            p.photo_file = p.photo_file.take().map(|f| resolve(base, f));
            p.mask_file = p.mask_file.take().map(|f| resolve(base, f));
        }
        s.validate()?;
        Ok(s)
    }

    /// The default scene (`drone/scenarios/default.toml`, compiled in).
    pub fn default_scene() -> Scenario {
        Scenario::from_toml(DEFAULT_TOML, Path::new("default.toml"), Path::new("."))
            .expect("the compiled-in default.toml is valid (unit-tested)")
    }

    /// Index of the person with role `target`.
    pub fn target_index(&self) -> Option<usize> {
        self.people.iter().position(|p| p.role == Role::Target)
    }

    /// `pursuit sim --person PHOTO`: give the target the look of any photo (cut out by
    /// GrabCut when the world is built); without a target, add one walking across the
    /// view 6 m in front of the drone start.
    pub fn set_target_photo(&mut self, photo: &Path) {
        let i = match self.target_index() {
            Some(i) => i,
            None => {
                let ahead = |d: f64, side: f64| {
                    let (s, c) = self.drone.yaw_deg.to_radians().sin_cos();
                    Waypoint::at(
                        self.drone.x + c * d - s * side,
                        self.drone.y + s * d + c * side,
                    )
                };
                let mut p = PersonSpec::walking(
                    "target",
                    Role::Target,
                    vec![ahead(6.0, -2.5), ahead(6.0, 2.5)],
                );
                p.speed_mps = 0.8;
                p.loop_path = true;
                self.people.push(p);
                self.people.len() - 1
            }
        };
        let p = &mut self.people[i];
        p.photo = None;
        p.mask_file = None;
        p.photo_file = Some(photo.to_path_buf());
    }

    /// Where the camera hovers after take-off from the drone start.
    pub fn hover_pose(&self) -> CameraPose {
        CameraPose::level(
            self.drone.x,
            self.drone.y,
            self.drone.z + HOVER_ALTITUDE_M,
            self.drone.yaw_deg,
        )
    }

    /// Check every value; the error names the first bad field.
    pub fn validate(&self) -> Result<(), WorldError> {
        if self.name.trim().is_empty() {
            return Err(WorldError::invalid("name", "must not be empty"));
        }
        in_range("time_scale", self.time_scale, 1e-3, 1e3)?;
        if let Some(d) = self.duration_s {
            positive("duration_s", d)?;
        }
        self.validate_world()?;
        self.validate_camera()?;
        self.validate_lighting()?;
        self.validate_people()?;
        self.validate_occluders()?;
        self.validate_calibration()?;
        self.validate_camera_path()?;
        for (i, w) in self.mission.patrol.iter().enumerate() {
            self.inside(&format!("mission.patrol[{i}]"), w[0], w[1])?;
        }
        if let Some(a) = self.mission.altitude_m {
            in_range("mission.altitude_m", a, 0.2, 50.0)?;
        }
        self.faults.validate()
    }

    fn inside(&self, field: &str, x: f64, y: f64) -> Result<(), WorldError> {
        finite(&format!("{field}.x"), x)?;
        finite(&format!("{field}.y"), y)?;
        let [n, e] = self.world.size_m;
        if x.abs() > n / 2.0 || y.abs() > e / 2.0 {
            return Err(WorldError::invalid(
                field,
                format!("({x}, {y}) is outside the {n} m × {e} m world"),
            ));
        }
        Ok(())
    }

    fn validate_world(&self) -> Result<(), WorldError> {
        in_range("world.size_m[0]", self.world.size_m[0], 2.0, 1000.0)?;
        in_range("world.size_m[1]", self.world.size_m[1], 2.0, 1000.0)?;
        in_range(
            "world.backdrop_height_m",
            self.world.backdrop_height_m,
            0.5,
            100.0,
        )?;
        self.inside("drone", self.drone.x, self.drone.y)?;
        in_range("drone.z", self.drone.z, 0.0, 50.0)?;
        finite("drone.yaw_deg", self.drone.yaw_deg)
    }

    fn validate_camera(&self) -> Result<(), WorldError> {
        let c = &self.camera;
        in_range("camera.focal_px", c.focal_px, 50.0, 5000.0)?;
        in_range("camera.bottom_focal_px", c.bottom_focal_px, 50.0, 5000.0)?;
        in_range("camera.noise_sigma", c.noise_sigma, 0.0, 50.0)?;
        in_range("camera.exposure_ms", c.exposure_ms, 0.0, 100.0)?;
        in_range("camera.auto_exposure", c.auto_exposure, 0.0, 1.0)?;
        in_range("camera.exposure_target", c.exposure_target, 1.0, 255.0)?;
        in_range("camera.k1", c.k1, -1.0, 1.0)?;
        in_range("camera.k2", c.k2, -1.0, 1.0)?;
        in_range(
            "camera.bitrate_kbps",
            f64::from(c.bitrate_kbps),
            100.0,
            20000.0,
        )
    }

    fn validate_lighting(&self) -> Result<(), WorldError> {
        let l = &self.lighting;
        if l.keys.is_empty() {
            return Err(WorldError::invalid(
                "lighting.keys",
                "needs at least one key",
            ));
        }
        for (i, k) in l.keys.iter().enumerate() {
            non_negative(&format!("lighting.keys[{i}].t_s"), k.t_s)?;
            if i > 0 && k.t_s <= l.keys[i - 1].t_s {
                return Err(WorldError::invalid(
                    format!("lighting.keys[{i}].t_s"),
                    "keys must be in increasing time",
                ));
            }
            in_range(
                &format!("lighting.keys[{i}].brightness"),
                k.brightness,
                0.05,
                4.0,
            )?;
            for (c, v) in k.cast.iter().enumerate() {
                in_range(&format!("lighting.keys[{i}].cast[{c}]"), *v, 0.05, 4.0)?;
            }
        }
        finite("lighting.sun_azimuth_deg", l.sun_azimuth_deg)?;
        for (i, r) in l.regions.iter().enumerate() {
            let f = format!("lighting.regions[{i}]");
            self.inside(&f, r.x, r.y)?;
            positive(&format!("{f}.size_m[0]"), r.size_m[0])?;
            positive(&format!("{f}.size_m[1]"), r.size_m[1])?;
            finite(&format!("{f}.yaw_deg"), r.yaw_deg)?;
            in_range(&format!("{f}.factor"), r.factor, 0.05, 4.0)?;
        }
        Ok(())
    }

    fn validate_people(&self) -> Result<(), WorldError> {
        if self.people.len() > 254 {
            return Err(WorldError::invalid("people", "at most 254 people"));
        }
        let targets = self
            .people
            .iter()
            .filter(|p| p.role == Role::Target)
            .count();
        if targets > 1 {
            return Err(WorldError::invalid(
                "people",
                "at most one person may have role = \"target\"",
            ));
        }
        for (i, p) in self.people.iter().enumerate() {
            let f = |n: &str| format!("people[{i}].{n}");
            if p.name.trim().is_empty() {
                return Err(WorldError::invalid(f("name"), "must not be empty"));
            }
            if let Some(id) = &p.photo {
                let ok = !id.is_empty()
                    && id
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
                if !ok {
                    return Err(WorldError::invalid(
                        f("photo"),
                        "an id is letters, digits, - and _",
                    ));
                }
            }
            if p.mask_file.is_some() && p.photo_file.is_none() {
                return Err(WorldError::invalid(f("mask_file"), "needs photo_file"));
            }
            in_range(&f("height_m"), p.height_m, 0.5, 2.5)?;
            in_range(&f("speed_mps"), p.speed_mps, 0.01, 10.0)?;
            non_negative(&f("start_s"), p.start_s)?;
            if p.path.is_empty() {
                return Err(WorldError::invalid(
                    f("path"),
                    "needs at least one waypoint",
                ));
            }
            for (j, w) in p.path.iter().enumerate() {
                let wf = format!("people[{i}].path[{j}]");
                self.inside(&wf, w.x, w.y)?;
                non_negative(&format!("{wf}.pause_s"), w.pause_s)?;
                if let Some(v) = w.speed_mps {
                    in_range(&format!("{wf}.speed_mps"), v, 0.01, 10.0)?;
                }
            }
        }
        Ok(())
    }

    fn validate_occluders(&self) -> Result<(), WorldError> {
        for (i, o) in self.occluders.iter().enumerate() {
            let f = format!("occluders[{i}]");
            self.inside(&f, o.x, o.y)?;
            for (k, v) in o.size_m.iter().enumerate() {
                in_range(&format!("{f}.size_m[{k}]"), *v, 0.01, 100.0)?;
            }
            finite(&format!("{f}.yaw_deg"), o.yaw_deg)?;
        }
        Ok(())
    }

    fn validate_calibration(&self) -> Result<(), WorldError> {
        let Some(c) = &self.calibration else {
            return Ok(());
        };
        self.inside("calibration", c.x, c.y)?;
        in_range("calibration.z", c.z, 0.2, 10.0)?;
        finite("calibration.facing_deg", c.facing_deg)?;
        let fl = &c.flight;
        in_range("calibration.flight.start_m", fl.start_m, 0.1, 20.0)?;
        in_range("calibration.flight.step_m", fl.step_m, 0.001, 5.0)?;
        in_range("calibration.flight.steps", f64::from(fl.steps), 1.0, 1000.0)?;
        positive("calibration.flight.hold_s", fl.hold_s)?;
        non_negative("calibration.flight.move_s", fl.move_s)?;
        let far = c.pose_at_distance(fl.distance(fl.steps));
        self.inside("calibration.flight (farthest pose)", far.x, far.y)
    }

    fn validate_camera_path(&self) -> Result<(), WorldError> {
        let check_pose = |field: &str, p: &CameraPose| -> Result<(), WorldError> {
            self.inside(field, p.x, p.y)?;
            in_range(&format!("{field}.z"), p.z, 0.01, 100.0)?;
            for (n, v) in [
                ("yaw_deg", p.yaw_deg),
                ("pitch_deg", p.pitch_deg),
                ("roll_deg", p.roll_deg),
            ] {
                finite(&format!("{field}.{n}"), v)?;
            }
            Ok(())
        };
        match &self.camera_path {
            CameraPath::Hold { pose: Some(p) } | CameraPath::Track { pose: Some(p) } => {
                check_pose("camera_path.pose", p)
            }
            CameraPath::Hold { pose: None } | CameraPath::Track { pose: None } => Ok(()),
            CameraPath::Keyframes { keys } => {
                if keys.is_empty() {
                    return Err(WorldError::invalid(
                        "camera_path.keys",
                        "needs at least one key",
                    ));
                }
                for (i, k) in keys.iter().enumerate() {
                    non_negative(&format!("camera_path.keys[{i}].t_s"), k.t_s)?;
                    if i > 0 && k.t_s <= keys[i - 1].t_s {
                        return Err(WorldError::invalid(
                            format!("camera_path.keys[{i}].t_s"),
                            "keys must be in increasing time",
                        ));
                    }
                    check_pose(&format!("camera_path.keys[{i}].pose"), &k.pose)?;
                }
                Ok(())
            }
            CameraPath::Calibration if self.calibration.is_none() => Err(WorldError::invalid(
                "camera_path.kind",
                "\"calibration\" needs a [calibration] table",
            )),
            CameraPath::Calibration => Ok(()),
        }
    }
}

fn resolve(base: &Path, f: PathBuf) -> PathBuf {
    if f.is_absolute() {
        f
    } else {
        base.join(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Scenario, WorldError> {
        Scenario::from_toml(text, Path::new("t.toml"), Path::new("/base"))
    }

    const MINIMAL: &str = "name = \"t\"\n[[people]]\nname = \"a\"\npath = [{ x = 5.0, y = 0.0 }]\n";

    #[test]
    fn default_scene_parses_and_has_a_target() {
        let s = Scenario::default_scene();
        assert!(s.target_index().is_some());
        assert_eq!(s.camera.focal_px, 560.0);
    }

    #[test]
    fn minimal_scenario_gets_defaults() {
        let s = parse(MINIMAL).unwrap();
        assert_eq!(s.people[0].height_m, 1.75);
        assert_eq!(s.time_scale, 1.0);
        assert!(!s.camera.distortion);
        assert!(s.camera.noise_sigma > 0.0);
    }

    #[test]
    fn errors_name_the_bad_field() {
        let bad = MINIMAL.replace("path = ", "height_m = -1.0\npath = ");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(e.contains("people[0].height_m"), "{e}");
        let e = parse(&MINIMAL.replace("x = 5.0", "x = 500.0"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("people[0].path[0]"), "{e}");
        let e = parse(&format!("{MINIMAL}hieght_m = 2\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("hieght_m"), "{e}");
        let e = parse(&format!("{MINIMAL}[camera]\nnoise_sigma = \"lots\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("noise_sigma"), "{e}");
        let two = format!("{MINIMAL}role = \"target\"\n[[people]]\nname = \"b\"\nrole = \"target\"\npath = [{{ x = 1.0, y = 1.0 }}]\n");
        assert!(parse(&two).unwrap_err().to_string().contains("people"));
        let e = parse(&format!("{MINIMAL}[camera_path]\nkind = \"calibration\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("camera_path.kind"), "{e}");
        let e = parse(&MINIMAL.replace("name = \"a\"", "name = \"a\"\nphoto = \"../etc\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("people[0].photo"), "{e}");
    }

    #[test]
    fn relative_photo_paths_resolve_against_the_file() {
        let s = parse(&MINIMAL.replace("name = \"a\"", "name = \"a\"\nphoto_file = \"me.jpg\""))
            .unwrap();
        assert_eq!(
            s.people[0].photo_file.as_deref(),
            Some(Path::new("/base/me.jpg"))
        );
    }

    #[test]
    fn target_photo_replaces_the_look_or_adds_a_target() {
        let mut s = Scenario::default_scene();
        let n = s.people.len();
        s.set_target_photo(Path::new("/photos/me.jpg"));
        assert_eq!(s.people.len(), n);
        let t = &s.people[s.target_index().unwrap()];
        assert_eq!(t.photo_file.as_deref(), Some(Path::new("/photos/me.jpg")));
        let mut e = parse(MINIMAL).unwrap();
        e.set_target_photo(Path::new("me.jpg"));
        assert_eq!(e.people.len(), 2);
        e.validate().unwrap();
    }

    #[test]
    fn load_reports_missing_file() {
        let e = Scenario::load(Path::new("/nonexistent/x.toml")).unwrap_err();
        assert!(matches!(e, WorldError::Io { .. }));
    }
}
