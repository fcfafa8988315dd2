//! Generated people (used when no photo folder is present): a front-view
//! figure with varied skin, hair, clothing colours and patterns, proportioned by the body
//! model of drone.md §4.0 (waist at 0.553 H, shoulders at 0.829 H, head 0.171 H).

use super::noise::Stream;
use super::{bgr_scalar, Rgb};
use opencv::core::{Mat, Point, Scalar, Vector, CV_8UC1, CV_8UC3};
use opencv::imgproc::{self, LINE_8, LINE_AA};

/// Generated sprite height (px); the figure spans it exactly (head top to soles).
const H: i32 = 400;
/// Generated sprite width (px), enough for the arms.
const W: i32 = 150;

const TOPS: [Rgb; 12] = [
    [196.0, 30.0, 36.0],
    [30.0, 40.0, 92.0],
    [232.0, 232.0, 228.0],
    [28.0, 28.0, 30.0],
    [128.0, 128.0, 132.0],
    [40.0, 110.0, 60.0],
    [226.0, 190.0, 40.0],
    [120.0, 170.0, 220.0],
    [110.0, 30.0, 44.0],
    [230.0, 120.0, 40.0],
    [226.0, 140.0, 170.0],
    [200.0, 180.0, 150.0],
];
const BOTTOMS: [Rgb; 7] = [
    [52.0, 76.0, 120.0],
    [26.0, 26.0, 30.0],
    [100.0, 100.0, 104.0],
    [170.0, 150.0, 110.0],
    [96.0, 66.0, 46.0],
    [34.0, 40.0, 70.0],
    [220.0, 218.0, 210.0],
];
const SKIN: [Rgb; 5] = [
    [236.0, 200.0, 172.0],
    [214.0, 168.0, 132.0],
    [180.0, 130.0, 96.0],
    [132.0, 90.0, 62.0],
    [92.0, 62.0, 44.0],
];
const HAIR: [Rgb; 5] = [
    [20.0, 18.0, 18.0],
    [60.0, 40.0, 28.0],
    [110.0, 76.0, 44.0],
    [200.0, 170.0, 110.0],
    [150.0, 150.0, 150.0],
];

/// Draws every shape both in colour and into the mask.
struct Painter {
    bgr: Mat,
    mask: Mat,
}

impl Painter {
    fn poly(&mut self, pts: &[(f64, f64)], c: Rgb) -> opencv::Result<()> {
        let v: Vector<Point> = pts.iter().map(|&(x, y)| px(x, y)).collect();
        let vv: Vector<Vector<Point>> = std::iter::once(v).collect();
        imgproc::fill_poly(
            &mut self.bgr,
            &vv,
            bgr_scalar(c),
            LINE_AA,
            0,
            Point::default(),
        )?;
        imgproc::fill_poly(
            &mut self.mask,
            &vv,
            Scalar::all(255.0),
            LINE_8,
            0,
            Point::default(),
        )
    }

    fn ellipse(&mut self, cx: f64, cy: f64, ax: f64, ay: f64, c: Rgb) -> opencv::Result<()> {
        let (centre, axes) = (px(cx, cy), opencv::core::Size::new(sc(ax), sc(ay)));
        imgproc::ellipse(
            &mut self.bgr,
            centre,
            axes,
            0.0,
            0.0,
            360.0,
            bgr_scalar(c),
            -1,
            LINE_AA,
            0,
        )?;
        imgproc::ellipse(
            &mut self.mask,
            centre,
            axes,
            0.0,
            0.0,
            360.0,
            Scalar::all(255.0),
            -1,
            LINE_8,
            0,
        )
    }
}

/// Figure coordinates: x in units of H from the centre line, y in units of H from the top.
fn px(x: f64, y: f64) -> Point {
    Point::new(
        (f64::from(W) / 2.0 + x * f64::from(H)).round() as i32,
        (y * f64::from(H)).round() as i32,
    )
}

fn sc(v: f64) -> i32 {
    (v * f64::from(H)).round() as i32
}

/// A generated person (BGR, mask) for `seed`.
pub fn generated_person(seed: u64) -> opencv::Result<(Mat, Mat)> {
    let mut rng = Stream::new(seed ^ 0x5EED_0F9E_0F1E);
    let top = *rng.pick(&TOPS);
    let second = *rng.pick(&TOPS);
    let bottom = *rng.pick(&BOTTOMS);
    let skin = *rng.pick(&SKIN);
    let hair = *rng.pick(&HAIR);
    let long_sleeves = rng.next_f64() < 0.5;
    let skirt = rng.next_f64() < 0.2;
    let long_hair = rng.next_f64() < 0.3;
    let pattern = (rng.next_f64() * 4.0) as u32;
    let mut p = Painter {
        bgr: Mat::new_rows_cols_with_default(H, W, CV_8UC3, Scalar::all(0.0))?,
        mask: Mat::new_rows_cols_with_default(H, W, CV_8UC1, Scalar::all(0.0))?,
    };
    if long_hair {
        p.poly(
            &[(-0.06, 0.06), (0.06, 0.06), (0.07, 0.25), (-0.07, 0.25)],
            hair,
        )?;
    }
    // Legs (or skirt and bare legs), shoes.
    let leg_colour = if skirt { skin } else { bottom };
    p.poly(
        &[
            (-0.095, 0.50),
            (-0.005, 0.50),
            (-0.025, 0.965),
            (-0.07, 0.965),
        ],
        leg_colour,
    )?;
    p.poly(
        &[(0.005, 0.50), (0.095, 0.50), (0.07, 0.965), (0.025, 0.965)],
        leg_colour,
    )?;
    if skirt {
        p.poly(
            &[(-0.1, 0.46), (0.1, 0.46), (0.13, 0.68), (-0.13, 0.68)],
            bottom,
        )?;
    } else {
        p.poly(
            &[(-0.097, 0.46), (0.097, 0.46), (0.095, 0.53), (-0.095, 0.53)],
            bottom,
        )?;
    }
    p.ellipse(-0.05, 0.978, 0.035, 0.022, [30.0, 28.0, 28.0])?;
    p.ellipse(0.05, 0.978, 0.035, 0.022, [30.0, 28.0, 28.0])?;
    // Arms: sleeve then forearm skin, hands.
    for s in [-1.0, 1.0] {
        let arm = [
            (s * 0.115, 0.175),
            (s * 0.165, 0.19),
            (s * 0.175, 0.47),
            (s * 0.135, 0.47),
        ];
        p.poly(&arm, skin)?;
        let cuff = if long_sleeves { 0.45 } else { 0.29 };
        p.poly(&[arm[0], arm[1], (s * 0.172, cuff), (s * 0.133, cuff)], top)?;
        p.ellipse(s * 0.155, 0.49, 0.022, 0.028, skin)?;
    }
    // Torso with pattern, neck, head.
    let torso = [(-0.13, 0.175), (0.13, 0.175), (0.1, 0.48), (-0.1, 0.48)];
    p.poly(&torso, top)?;
    pattern_over(&mut p, &torso, pattern, second)?;
    p.poly(
        &[(-0.022, 0.12), (0.022, 0.12), (0.022, 0.18), (-0.022, 0.18)],
        skin,
    )?;
    p.ellipse(0.0, 0.058, 0.052, 0.058, hair)?;
    p.ellipse(0.0, 0.075, 0.045, 0.056, skin)?;
    face(&mut p, skin, hair)?;
    Ok((p.bgr, p.mask))
}

/// Eyes, brows, nose and mouth: a face detector looks for these (MTCNN, Haar), so a
/// figure without them is never explained by a face (generated people were never
/// proposed as persons). Proportions of an adult face seen from the front.
fn face(p: &mut Painter, skin: Rgb, hair: Rgb) -> opencv::Result<()> {
    let shade = |k: f64| [skin[0] * k, skin[1] * k, skin[2] * k];
    for s in [-1.0, 1.0] {
        p.ellipse(s * 0.017, 0.071, 0.009, 0.0045, [236.0, 236.0, 230.0])?;
        p.ellipse(s * 0.017, 0.071, 0.0045, 0.0045, [40.0, 30.0, 26.0])?;
        p.poly(
            &[
                (s * 0.008, 0.0615),
                (s * 0.027, 0.0605),
                (s * 0.027, 0.0635),
                (s * 0.008, 0.0645),
            ],
            hair,
        )?;
    }
    p.poly(
        &[
            (-0.004, 0.075),
            (0.004, 0.075),
            (0.007, 0.092),
            (-0.007, 0.092),
        ],
        shade(0.82),
    )?;
    p.ellipse(0.0, 0.106, 0.014, 0.0045, [150.0, 60.0, 60.0])?;
    Ok(())
}

/// Stripes (1), checks (2) or a colour block (3) in `second` over the torso; 0 = plain.
fn pattern_over(
    p: &mut Painter,
    torso: &[(f64, f64)],
    pattern: u32,
    second: Rgb,
) -> opencv::Result<()> {
    let (y0, y1) = (torso[0].1, torso[2].1);
    match pattern {
        1 => {
            let mut y = y0 + 0.02;
            while y < y1 {
                let band = [(-0.14, y), (0.14, y), (0.14, y + 0.015), (-0.14, y + 0.015)];
                clip_band(p, torso, &band, second)?;
                y += 0.035;
            }
        }
        2 => {
            for i in 0..8 {
                for j in 0..10 {
                    if (i + j) % 2 == 0 {
                        let (x, y) = (-0.14 + f64::from(i) * 0.035, y0 + f64::from(j) * 0.031);
                        clip_band(
                            p,
                            torso,
                            &[
                                (x, y),
                                (x + 0.035, y),
                                (x + 0.035, y + 0.031),
                                (x, y + 0.031),
                            ],
                            second,
                        )?;
                    }
                }
            }
        }
        3 => clip_band(
            p,
            torso,
            &[(-0.14, 0.33), (0.14, 0.33), (0.14, y1), (-0.14, y1)],
            second,
        )?,
        _ => {}
    }
    Ok(())
}

/// Fill the intersection of a rectangle `band` with the (trapezoid) torso.
fn clip_band(
    p: &mut Painter,
    torso: &[(f64, f64)],
    band: &[(f64, f64)],
    c: Rgb,
) -> opencv::Result<()> {
    let (ya, yb) = (band[0].1.max(torso[0].1), band[2].1.min(torso[2].1));
    if yb <= ya {
        return Ok(());
    }
    // Torso half-width at height y (linear between shoulders and waist).
    let half = |y: f64| {
        let t = (y - torso[0].1) / (torso[2].1 - torso[0].1);
        torso[1].0 + (torso[2].0 - torso[1].0) * t
    };
    let (xa, xb) = (band[0].0, band[1].0);
    let clamp = |x: f64, y: f64| x.clamp(-half(y), half(y));
    p.poly(
        &[
            (clamp(xa, ya), ya),
            (clamp(xb, ya), ya),
            (clamp(xb, yb), yb),
            (clamp(xa, yb), yb),
        ],
        c,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_people_span_the_sprite_and_differ_by_seed() {
        let (a, ma) = generated_person(1).unwrap();
        let (b, _) = generated_person(2).unwrap();
        let r = imgproc::bounding_rect(&ma).unwrap();
        assert!(r.y <= 1 && r.y + r.height >= H - 2, "{r:?}");
        let mut diff = Mat::default();
        opencv::core::absdiff(&a, &b, &mut diff).unwrap();
        assert!(opencv::core::sum_elems(&diff).unwrap()[0] > 1e5);
    }
}
