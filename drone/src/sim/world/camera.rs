//! Pinhole camera geometry: map frame → camera frame → pixels, plane homographies and
//! near-plane clipping (drone.md §3 camera, §4.0 conventions).
//!
//! Map frame: X north, Y east, Z up. Body frame (NED style): forward, right, down, with
//! R = Rz(ψ)·Ry(θ)·Rx(φ) taking body to north-east-down. The front camera looks forward
//! (image x = right, y = down); the bottom camera looks down with the image top pointing
//! forward, as on the AR.Drone 2.0.

use super::pose::CameraPose;
use nalgebra::{Matrix3, Vector3};

/// Points closer than this to the camera plane are clipped (m).
pub const NEAR_M: f64 = 0.05;

/// Which of the drone's two cameras.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mount {
    /// Forward-looking HD camera (640x360 in the stream).
    Front,
    /// Downward-looking QVGA camera (320x240).
    Bottom,
}

/// Intrinsics plus extrinsics of one camera for one pose.
#[derive(Debug, Clone)]
pub struct Camera {
    /// Focal length (px).
    pub f: f64,
    /// Principal point x (px, OpenCV pixel-centre convention).
    pub cx: f64,
    /// Principal point y (px).
    pub cy: f64,
    /// Image width (px).
    pub width: i32,
    /// Image height (px).
    pub height: i32,
    /// Rotation taking map-frame vectors to camera-frame vectors.
    pub rot: Matrix3<f64>,
    /// Camera centre in the map frame (m).
    pub centre: Vector3<f64>,
}

impl Camera {
    /// The camera of `mount` at `pose`, `width`x`height` px, focal `f`, principal point centred.
    pub fn new(mount: Mount, pose: &CameraPose, f: f64, width: i32, height: i32) -> Camera {
        let (ps, pc) = pose.yaw_deg.to_radians().sin_cos();
        let (ts, tc) = pose.pitch_deg.to_radians().sin_cos();
        let (rs, rc) = pose.roll_deg.to_radians().sin_cos();
        let rz = Matrix3::new(pc, -ps, 0.0, ps, pc, 0.0, 0.0, 0.0, 1.0);
        let ry = Matrix3::new(tc, 0.0, ts, 0.0, 1.0, 0.0, -ts, 0.0, tc);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, rc, -rs, 0.0, rs, rc);
        let ned_from_body = rz * ry * rx;
        let ned_from_map = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        // Rows: which body axis each camera axis is.
        let cam_from_body = match mount {
            Mount::Front => Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0),
            Mount::Bottom => Matrix3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        };
        Camera {
            f,
            cx: f64::from(width) / 2.0 - 0.5,
            cy: f64::from(height) / 2.0 - 0.5,
            width,
            height,
            rot: cam_from_body * ned_from_body.transpose() * ned_from_map,
            centre: Vector3::new(pose.x, pose.y, pose.z),
        }
    }

    /// Map-frame point → camera frame (x right, y down, z along the optical axis).
    pub fn to_cam(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * (p - self.centre)
    }

    /// Camera-frame point → pixel (no check that it is in front).
    pub fn pixel(&self, c: &Vector3<f64>) -> (f64, f64) {
        (self.cx + self.f * c.x / c.z, self.cy + self.f * c.y / c.z)
    }

    /// Map-frame point → pixel, `None` when behind the near plane.
    pub fn project(&self, p: &Vector3<f64>) -> Option<(f64, f64)> {
        let c = self.to_cam(p);
        (c.z > NEAR_M).then(|| self.pixel(&c))
    }

    /// Intrinsic matrix K.
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.f, 0.0, self.cx, 0.0, self.f, self.cy, 0.0, 0.0, 1.0)
    }

    /// Homography from texture pixels to image pixels for the plane textured so that texel
    /// (s, t) sits at `origin + s·ax + t·ay` (map frame): H = K [R·ax | R·ay | R·(origin − C)].
    pub fn plane_homography(
        &self,
        origin: &Vector3<f64>,
        ax: &Vector3<f64>,
        ay: &Vector3<f64>,
    ) -> Matrix3<f64> {
        let m = Matrix3::from_columns(&[self.rot * ax, self.rot * ay, self.to_cam(origin)]);
        self.k() * m
    }

    /// Inverse depth over the image of the plane through `point` with normal `normal`:
    /// 1/z = α·u + β·v + γ (affine in pixels, so a z-buffer can be filled with one
    /// `addWeighted`). `None` when the camera lies in the plane.
    pub fn plane_inv_depth(
        &self,
        point: &Vector3<f64>,
        normal: &Vector3<f64>,
    ) -> Option<(f64, f64, f64)> {
        let n = self.rot * normal;
        let d = n.dot(&self.to_cam(point));
        if d.abs() < 1e-9 {
            return None;
        }
        let a = n.x / (self.f * d);
        let b = n.y / (self.f * d);
        let g = (n.z - n.x * self.cx / self.f - n.y * self.cy / self.f) / d;
        Some((a, b, g))
    }
}

/// Sutherland–Hodgman clip of a camera-frame polygon against z > [`NEAR_M`].
pub fn clip_near(poly: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    for (i, a) in poly.iter().enumerate() {
        let b = &poly[(i + 1) % poly.len()];
        let (ina, inb) = (a.z > NEAR_M, b.z > NEAR_M);
        if ina {
            out.push(*a);
        }
        if ina != inb {
            let s = (NEAR_M - a.z) / (b.z - a.z);
            out.push(a + (b - a) * s);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(pose: CameraPose) -> Camera {
        Camera::new(Mount::Front, &pose, 560.0, 640, 360)
    }

    #[test]
    fn level_camera_looking_north_sees_north_point_at_centre() {
        let c = cam(CameraPose::level(0.0, 0.0, 1.0, 0.0));
        let (u, v) = c.project(&Vector3::new(5.0, 0.0, 1.0)).unwrap();
        assert!((u - 319.5).abs() < 1e-9 && (v - 179.5).abs() < 1e-9);
        // East is to the right, up is up.
        let (u, v) = c.project(&Vector3::new(5.0, 1.0, 2.0)).unwrap();
        assert!((u - (319.5 + 112.0)).abs() < 1e-9 && (v - (179.5 - 112.0)).abs() < 1e-9);
    }

    #[test]
    fn yaw_is_clockwise_and_pitch_nose_up_and_roll_right_wing_down() {
        // Heading east: a point to the east is centred.
        let c = cam(CameraPose::level(0.0, 0.0, 1.0, 90.0));
        let (u, _) = c.project(&Vector3::new(0.0, 5.0, 1.0)).unwrap();
        assert!((u - 319.5).abs() < 1e-6);
        // Nose up: a level point appears below the centre.
        let mut p = CameraPose::level(0.0, 0.0, 1.0, 0.0);
        p.pitch_deg = 10.0;
        let (_, v) = cam(p).project(&Vector3::new(5.0, 0.0, 1.0)).unwrap();
        assert!(v > 179.5 + 50.0);
        // Right wing down: a point to the right-front appears higher in the image.
        let mut p = CameraPose::level(0.0, 0.0, 1.0, 0.0);
        p.roll_deg = 10.0;
        let (_, v) = cam(p).project(&Vector3::new(5.0, 2.0, 1.0)).unwrap();
        assert!(v < 179.5);
        assert!(cam(p).project(&Vector3::new(-5.0, 0.0, 1.0)).is_none());
    }

    #[test]
    fn bottom_camera_top_of_image_is_forward() {
        let c = Camera::new(
            Mount::Bottom,
            &CameraPose::level(0.0, 0.0, 2.0, 0.0),
            320.0,
            320,
            240,
        );
        let (u, v) = c.project(&Vector3::new(0.5, 0.0, 0.0)).unwrap();
        assert!((u - 159.5).abs() < 1e-9 && v < 119.5);
        let (u, _) = c.project(&Vector3::new(0.0, 0.5, 0.0)).unwrap();
        assert!(u > 159.5);
    }

    #[test]
    fn homography_and_inverse_depth_agree_with_projection() {
        let mut p = CameraPose::level(0.3, -0.2, 1.4, 20.0);
        p.pitch_deg = -7.0;
        p.roll_deg = 3.0;
        let c = cam(p);
        let o = Vector3::new(6.0, 1.0, 0.0);
        let ax = Vector3::new(0.01, 0.0, 0.0);
        let ay = Vector3::new(0.0, 0.01, 0.0);
        let h = c.plane_homography(&o, &ax, &ay);
        let world = o + ax * 40.0 + ay * 25.0;
        let q = h * Vector3::new(40.0, 25.0, 1.0);
        let (u, v) = c.project(&world).unwrap();
        assert!((q.x / q.z - u).abs() < 1e-6 && (q.y / q.z - v).abs() < 1e-6);
        let (a, b, g) = c.plane_inv_depth(&o, &Vector3::new(0.0, 0.0, 1.0)).unwrap();
        let z = c.to_cam(&world).z;
        assert!((1.0 / (a * u + b * v + g) - z).abs() < 1e-6);
    }

    #[test]
    fn clipping_keeps_front_part() {
        let poly = [
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::new(1.0, 0.0, 1.0),
            Vector3::new(0.0, 1.0, 1.0),
        ];
        let out = clip_near(&poly);
        assert_eq!(out.len(), 4);
        assert!(out.iter().all(|p| p.z >= NEAR_M - 1e-12));
    }
}
