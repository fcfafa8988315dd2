//! Paints the map primitives with OpenCV and encodes a PNG (gcs.md `GET /api/map.png`).

use opencv::core::{Mat, Point, Scalar, Vector, CV_8UC3};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc};

use super::{map_primitives, Colour, MapConfig, MapScene, Primitive};

/// Why a map could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The requested side is outside [`MIN_SIDE_PX`, `MAX_SIDE_PX`].
    #[error("map size {0} px is outside {MIN_SIDE_PX}..={MAX_SIDE_PX}")]
    Size(u32),
    /// OpenCV failed to allocate, paint or encode.
    #[error("map drawing failed: {0}")]
    OpenCv(#[from] opencv::Error),
}

/// Smallest map image side, px.
pub const MIN_SIDE_PX: u32 = 16;
/// Largest map image side, px (bounds the memory a `?size=` request can ask for: 4096² · 3 B).
pub const MAX_SIDE_PX: u32 = 4096;

/// The map of `scene` as a `side_px` × `side_px` PNG.
pub fn render_png(
    cfg: &MapConfig,
    scene: &MapScene<'_>,
    side_px: u32,
) -> Result<Vec<u8>, MapError> {
    if !(MIN_SIDE_PX..=MAX_SIDE_PX).contains(&side_px) {
        return Err(MapError::Size(side_px));
    }
    let side = side_px as i32;
    let mut img = Mat::new_rows_cols_with_default(side, side, CV_8UC3, bgr(Colour::Black))?;
    for p in map_primitives(cfg, scene, side_px) {
        paint(&mut img, &p)?;
    }
    let mut png = Vector::<u8>::new();
    imgcodecs::imencode(".png", &img, &mut png, &Vector::new())?;
    Ok(png.to_vec())
}

fn bgr(c: Colour) -> Scalar {
    let [r, g, b] = c.rgb();
    Scalar::new(f64::from(b), f64::from(g), f64::from(r), 0.0)
}

fn px((u, v): (f64, f64)) -> Point {
    // Clamp far-off points (a path leaving the map) to what OpenCV's clipping handles.
    let c = |x: f64| x.round().clamp(-1e6, 1e6) as i32;
    Point::new(c(u), c(v))
}

fn paint(img: &mut Mat, p: &Primitive) -> opencv::Result<()> {
    // 8-connected, not anti-aliased: the markers keep their exact colours at any size.
    let line_type = imgproc::LINE_8;
    match p {
        Primitive::Line { from, to, colour } => {
            imgproc::line(img, px(*from), px(*to), bgr(*colour), 1, line_type, 0)
        }
        Primitive::Polyline { points, colour } => {
            let path: Vector<Point> = points.iter().map(|&q| px(q)).collect();
            let paths = Vector::<Vector<Point>>::from_iter([path]);
            imgproc::polylines(img, &paths, false, bgr(*colour), 1, line_type, 0)
        }
        Primitive::Circle {
            centre,
            radius,
            filled,
            colour,
        } => {
            let thickness = if *filled { imgproc::FILLED } else { 1 };
            let r = radius.round().clamp(1.0, 1e6) as i32;
            imgproc::circle(img, px(*centre), r, bgr(*colour), thickness, line_type, 0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::command::Waypoint;
    use crate::mapping::{MapPoint, Pose};
    use opencv::core::Vec3b;

    fn decode(png: &[u8]) -> Mat {
        let buf = Vector::<u8>::from_slice(png);
        imgcodecs::imdecode(&buf, imgcodecs::IMREAD_COLOR).unwrap()
    }

    fn rgb_at(img: &Mat, u: i32, v: i32) -> [u8; 3] {
        let p = img.at_2d::<Vec3b>(v, u).unwrap();
        [p[2], p[1], p[0]]
    }

    #[test]
    fn draws_the_markers_in_their_colours_at_any_size() {
        let cfg = MapConfig::default();
        let path = [MapPoint::ORIGIN, MapPoint::new(0.0, -4.0)];
        let waypoints = [Waypoint {
            x: -3.0,
            y: -3.0,
            r: 0.5,
        }];
        let scene = MapScene {
            path: &path,
            drone: Some(Pose {
                x: 0.0,
                y: -4.0,
                z: 1.0,
                psi_deg: 180.0,
            }),
            intended: None,
            target: Some(MapPoint::new(3.0, 3.0)),
            waypoints: &waypoints,
            fov_deg: 60.0,
        };
        for side in [250u32, 500] {
            let img = decode(&render_png(&cfg, &scene, side).unwrap());
            assert_eq!((img.cols(), img.rows()), (side as i32, side as i32));
            let k = side as f64 / 10.0; // px per metre
            let at = |x: f64, y: f64| {
                let c = side as f64 / 2.0;
                ((c + y * k).round() as i32, (c - x * k).round() as i32)
            };
            let (u, v) = at(3.0, 3.0);
            assert_eq!(
                rgb_at(&img, u, v),
                [255, 255, 255],
                "target disc, {side} px"
            );
            let (u, v) = at(0.0, -2.0);
            assert_eq!(rgb_at(&img, u, v), [0, 255, 0], "path, {side} px");
            let (u, v) = at(-3.0, -3.0 + 0.5);
            assert_eq!(
                rgb_at(&img, u, v),
                [255, 0, 255],
                "waypoint circle, {side} px"
            );
            let (u, v) = at(2.0, 0.0);
            assert_eq!(rgb_at(&img, u, v), [255, 255, 255], "north line, {side} px");
            let (u, v) = at(-2.0, 2.0);
            assert_eq!(rgb_at(&img, u, v), [0, 0, 0], "background, {side} px");
            let marker = (side as f64 / 62.5).round() as i32;
            let (u, v) = at(0.0, -4.0);
            assert_eq!(
                rgb_at(&img, u, v + marker),
                [255, 0, 0],
                "drone circle, {side} px"
            );
        }
    }

    #[test]
    fn absurd_sizes_are_refused() {
        let scene = MapScene::EMPTY;
        assert!(matches!(
            render_png(&MapConfig::default(), &scene, 0),
            Err(MapError::Size(0))
        ));
        assert!(matches!(
            render_png(&MapConfig::default(), &scene, 100_000),
            Err(MapError::Size(_))
        ));
        let png = render_png(&MapConfig::default(), &scene, MIN_SIDE_PX).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
