//! The pinhole camera and the classic per-pixel ray construction.

use super::Aabb;
use glam::Vec3;

/// Where the camera is and how wide it sees.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view in radians.
    pub yfov: f32,
    /// Width / height the scene asks for (glTF aspectRatio), if any.
    pub aspect: Option<f32>,
    /// Orthographic: the half height of the view (glTF ymag); rays are
    /// parallel to the view direction, from a rectangle around the eye.
    /// `yfov` is then unused. None: perspective.
    pub ortho: Option<f32>,
}

/// The orthonormal frame the shaders use (mirrors GpuFrame's camera rows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraFrame {
    pub eye: Vec3,
    pub towards: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    pub tan_half_fov: f32,
    pub aspect: f32,
    /// Orthographic half height (0: perspective).
    pub ortho: f32,
}

impl Camera {
    /// A camera that looks at the bounds from the front (+z) and a little above,
    /// far enough back that the bounding sphere fits the 45-degree view.
    pub fn framing(bounds: &Aabb) -> Camera {
        let yfov = 45f32.to_radians();
        if bounds.is_empty() {
            return Camera {
                eye: Vec3::new(0.0, 0.0, 5.0),
                target: Vec3::ZERO,
                up: Vec3::Y,
                yfov,
                aspect: None,
                ortho: None,
            };
        }
        let c = bounds.center();
        let r = ((bounds.max - bounds.min).length() * 0.5).max(1e-3);
        let dist = r / (yfov * 0.5).sin() * 1.05;
        let dir = Vec3::new(0.0, 0.25, 1.0).normalize();
        Camera {
            eye: c + dir * dist,
            target: c,
            up: Vec3::Y,
            yfov,
            aspect: None,
            ortho: None,
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        if !self.eye.is_finite() || !self.target.is_finite() || !self.up.is_finite() {
            return Err("camera has a non-finite position, target or up vector".into());
        }
        if let Some(h) = self.ortho {
            if !(h.is_finite() && h > 0.0) {
                return Err(format!(
                    "orthographic camera half height {h} is not positive"
                ));
            }
        } else if !(self.yfov > 1e-4 && self.yfov < std::f32::consts::PI - 1e-3) {
            return Err(format!(
                "camera field of view {} rad is outside (0, pi)",
                self.yfov
            ));
        }
        let towards = self.target - self.eye;
        if towards.length_squared() < 1e-12 {
            return Err("camera eye and target coincide".into());
        }
        if towards
            .normalize()
            .cross(self.up.normalize_or_zero())
            .length_squared()
            < 1e-10
        {
            return Err("camera up vector is parallel to the view direction".into());
        }
        Ok(())
    }

    /// The frame for an image of `aspect` = width / height.
    pub fn frame(&self, aspect: f32) -> CameraFrame {
        let towards = (self.target - self.eye).normalize();
        let right = towards.cross(self.up).normalize();
        let up = right.cross(towards);
        CameraFrame {
            eye: self.eye,
            towards,
            right,
            up,
            tan_half_fov: (self.yfov * 0.5).tan(),
            aspect,
            ortho: self.ortho.unwrap_or(0.0),
        }
    }
}

impl CameraFrame {
    /// Origin and direction of the ray through film position (`x`, `y`) in
    /// pixels from the top-left corner of a `width` x `height` image (CPU twin
    /// of camera.glsl: camera_ray_at).
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32) -> (Vec3, Vec3) {
        let nx = 2.0 * x / width as f32 - 1.0;
        let ny = 1.0 - 2.0 * y / height as f32;
        if self.ortho > 0.0 {
            let o = self.eye
                + (nx * self.ortho * self.aspect) * self.right
                + (ny * self.ortho) * self.up;
            return (o, self.towards);
        }
        let sx = nx * self.tan_half_fov * self.aspect;
        let sy = ny * self.tan_half_fov;
        (
            self.eye,
            (self.towards + sx * self.right + sy * self.up).normalize(),
        )
    }

    /// The direction of [`CameraFrame::ray`].
    pub fn ray_dir(&self, x: f32, y: f32, width: u32, height: u32) -> Vec3 {
        self.ray(x, y, width, height).1
    }
}
