//! What the trajectory map shows (drone.md §4.3), as resolution-independent primitives.
//!
//! [`map_primitives`] is pure: it turns the map state into lines and circles in pixel
//! coordinates for an image of any size, so the layout is unit-tested without a raster library
//! and the OpenCV rasteriser (`render_png`, feature `runtime`) only paints.

use super::{MapConfig, MapPoint, Pose};
use crate::command::Waypoint;

/// The map's colours (§4.3), RGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colour {
    /// Background.
    Black,
    /// North line, intended position, target, field-of-view lines.
    White,
    /// The drone's path.
    Green,
    /// The drone's current position.
    Red,
    /// Waypoints.
    Magenta,
}

impl Colour {
    /// The colour as 8-bit RGB.
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Self::Black => [0, 0, 0],
            Self::White => [255, 255, 255],
            Self::Green => [0, 255, 0],
            Self::Red => [255, 0, 0],
            Self::Magenta => [255, 0, 255],
        }
    }
}

/// One thing to paint, in pixels (column `u` right, row `v` down).
#[derive(Debug, Clone, PartialEq)]
pub enum Primitive {
    /// A straight line.
    Line {
        /// Start (u, v).
        from: (f64, f64),
        /// End (u, v).
        to: (f64, f64),
        /// Colour.
        colour: Colour,
    },
    /// A connected path.
    Polyline {
        /// Vertices (u, v).
        points: Vec<(f64, f64)>,
        /// Colour.
        colour: Colour,
    },
    /// A circle outline or disc.
    Circle {
        /// Centre (u, v).
        centre: (f64, f64),
        /// Radius, px.
        radius: f64,
        /// Disc (`true`) or outline.
        filled: bool,
        /// Colour.
        colour: Colour,
    },
}

/// The map-to-pixel projection: the map centre in the image centre, north up, east right.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapView {
    /// Image side, px.
    pub side_px: u32,
    /// Map side, m.
    pub size_m: f64,
}

impl MapView {
    /// Pixels per metre.
    pub fn scale(&self) -> f64 {
        f64::from(self.side_px) / self.size_m
    }

    /// The pixel (u, v) of a map point.
    pub fn to_px(&self, p: MapPoint) -> (f64, f64) {
        let c = f64::from(self.side_px) / 2.0;
        (c + p.y * self.scale(), c - p.x * self.scale())
    }

    /// The map point under pixel (u, v) — for map clicks (`POST /api/goto` from a canvas).
    pub fn to_map(&self, u: f64, v: f64) -> MapPoint {
        let c = f64::from(self.side_px) / 2.0;
        MapPoint {
            x: (c - v) / self.scale(),
            y: (u - c) / self.scale(),
        }
    }

    /// Marker radius for positions, px: 4 px at the default 250 px, at least 2.
    fn marker_px(&self) -> f64 {
        (f64::from(self.side_px) / 62.5).max(2.0)
    }
}

/// Everything the map shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapScene<'a> {
    /// The flown path (e.g. [`super::Trajectory::decimated`]).
    pub path: &'a [MapPoint],
    /// The drone's current pose, if known.
    pub drone: Option<Pose>,
    /// Where the drone is commanded to go (map click, MOV, waypoint), if anywhere.
    pub intended: Option<MapPoint>,
    /// The target's estimated position, if tracked.
    pub target: Option<MapPoint>,
    /// The search route.
    pub waypoints: &'a [Waypoint],
    /// The camera's horizontal field of view ε_x, degrees (§4.0).
    pub fov_deg: f64,
}

#[cfg(test)]
impl MapScene<'static> {
    /// Nothing flown and nothing known: the scene of the map's edge-case tests.
    pub(crate) const EMPTY: Self = MapScene {
        path: &[],
        drone: None,
        intended: None,
        target: None,
        waypoints: &[],
        fov_deg: 60.0,
    };
}

/// The primitives of the §4.3 map, painter's order: north line (white, from the centre up),
/// waypoints (magenta circles of their radius), path (green), FOV lines (white), intended
/// position (white circle), target (white disc), drone (red circle).
pub fn map_primitives(cfg: &MapConfig, scene: &MapScene<'_>, side_px: u32) -> Vec<Primitive> {
    let view = MapView {
        side_px,
        size_m: cfg.size_m,
    };
    let marker = view.marker_px();
    let centre = view.to_px(MapPoint::ORIGIN);
    let mut out = vec![Primitive::Line {
        from: centre,
        to: (centre.0, 0.0),
        colour: Colour::White,
    }];
    out.extend(scene.waypoints.iter().map(|w| Primitive::Circle {
        centre: view.to_px(MapPoint::new(w.x, w.y)),
        radius: (w.r * view.scale()).max(1.0),
        filled: false,
        colour: Colour::Magenta,
    }));
    if scene.path.len() >= 2 {
        let points = scene.path.iter().map(|&p| view.to_px(p)).collect();
        out.push(Primitive::Polyline {
            points,
            colour: Colour::Green,
        });
    }
    if let Some(drone) = scene.drone {
        out.extend(fov_lines(cfg, &view, &drone, scene.fov_deg));
    }
    let circle = |p: MapPoint, filled: bool, colour: Colour| Primitive::Circle {
        centre: view.to_px(p),
        radius: marker,
        filled,
        colour,
    };
    out.extend(scene.intended.map(|p| circle(p, false, Colour::White)));
    out.extend(scene.target.map(|p| circle(p, true, Colour::White)));
    out.extend(scene.drone.map(|d| circle(d.point(), false, Colour::Red)));
    out
}

/// The two edges of the camera's horizontal view, `cfg.fov_line_m` long.
fn fov_lines(cfg: &MapConfig, view: &MapView, drone: &Pose, fov_deg: f64) -> [Primitive; 2] {
    let from = drone.point();
    [-0.5, 0.5].map(|side| {
        let b = (drone.psi_deg + side * fov_deg).to_radians();
        let end = MapPoint::new(
            from.x + cfg.fov_line_m * b.cos(),
            from.y + cfg.fov_line_m * b.sin(),
        );
        Primitive::Line {
            from: view.to_px(from),
            to: view.to_px(end),
            colour: Colour::White,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: (f64, f64), b: (f64, f64)) -> bool {
        (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9
    }

    #[test]
    fn projection_is_north_up_east_right_at_any_size() {
        let v = MapView {
            side_px: 250,
            size_m: 10.0,
        };
        assert!(close(v.to_px(MapPoint::ORIGIN), (125.0, 125.0)));
        assert!(
            close(v.to_px(MapPoint::new(5.0, 0.0)), (125.0, 0.0)),
            "north edge is the top"
        );
        assert!(
            close(v.to_px(MapPoint::new(0.0, 5.0)), (250.0, 125.0)),
            "east is right"
        );
        let big = MapView {
            side_px: 1000,
            size_m: 10.0,
        };
        assert!(close(big.to_px(MapPoint::new(-2.5, -2.5)), (250.0, 750.0)));
        let back = big.to_map(250.0, 750.0);
        assert!((back.x + 2.5).abs() < 1e-9 && (back.y + 2.5).abs() < 1e-9);
    }

    #[test]
    fn scene_has_every_marker_in_order() {
        let cfg = MapConfig::default();
        let path = [
            MapPoint::ORIGIN,
            MapPoint::new(1.0, 0.0),
            MapPoint::new(1.0, 1.0),
        ];
        let waypoints = [Waypoint {
            x: 2.0,
            y: 2.0,
            r: 0.5,
        }];
        let scene = MapScene {
            path: &path,
            drone: Some(Pose {
                x: 1.0,
                y: 1.0,
                z: 1.0,
                psi_deg: 90.0,
            }),
            intended: Some(MapPoint::new(3.0, 0.0)),
            target: Some(MapPoint::new(1.0, 3.0)),
            waypoints: &waypoints,
            fov_deg: 60.0,
        };
        let p = map_primitives(&cfg, &scene, 250);
        assert_eq!(p.len(), 8);
        assert_eq!(
            p[0],
            Primitive::Line {
                from: (125.0, 125.0),
                to: (125.0, 0.0),
                colour: Colour::White
            }
        );
        assert_eq!(
            p[1],
            Primitive::Circle {
                centre: (175.0, 75.0),
                radius: 12.5,
                filled: false,
                colour: Colour::Magenta
            }
        );
        assert!(
            matches!(&p[2], Primitive::Polyline { points, colour: Colour::Green } if points.len() == 3)
        );
        // FOV lines from the drone at heading 90° ± 30°: ends 2 m away at bearings 60° and 120°.
        let Primitive::Line { from, to, .. } = &p[3] else {
            panic!("{:?}", p[3])
        };
        assert!(close(*from, (150.0, 100.0)));
        let b = 60f64.to_radians();
        assert!(
            close(*to, (150.0 + 50.0 * b.sin(), 100.0 - 50.0 * b.cos())),
            "{to:?}"
        );
        assert!(matches!(
            p[5],
            Primitive::Circle {
                filled: false,
                colour: Colour::White,
                ..
            }
        ));
        assert!(
            matches!(p[6], Primitive::Circle { filled: true, colour: Colour::White, centre, .. } if close(centre, (200.0, 100.0)))
        );
        assert!(
            matches!(p[7], Primitive::Circle { colour: Colour::Red, centre, radius, .. } if close(centre, (150.0, 100.0)) && radius == 4.0)
        );
    }

    #[test]
    fn empty_scene_is_just_the_north_line() {
        let scene = MapScene::EMPTY;
        assert_eq!(map_primitives(&MapConfig::default(), &scene, 64).len(), 1);
    }
}
