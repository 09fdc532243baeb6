//! What the page may change, as typed values: the settings (`Knobs`, and a
//! `Patch` of them as the page sends it, checked into a `Change`) and the
//! camera moves (`CameraMove`, applied by the pure [`apply`]).

use clap::ValueEnum;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use vkwave::accel::AccelKind;
use vkwave::film::Tonemap;
use vkwave::gpu_types::MAX_DEPTH_LIMIT;
use vkwave::render::{Arch, DenoiseMethod, Integrator};
use vkwave::scene::Camera;

/// What the page shows of the render.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum View {
    /// The image (denoised when a denoiser is chosen), tonemapped.
    Beauty,
    /// First-hit base colour (sRGB).
    Albedo,
    /// First-hit shading normal, n * 0.5 + 0.5.
    Normal,
    /// Distance to the first hit: near is bright, a miss black.
    Depth,
    /// Camera rays' traversal cost (nodes + primitives), false colour.
    Cost,
    /// Samples each pixel has taken, false colour over the most.
    Spp,
}

/// Every setting the page can change.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Knobs {
    pub integrator: Integrator,
    pub arch: Arch,
    pub max_depth: u32,
    pub accel: AccelKind,
    /// None: the raw image.
    pub denoise: Option<DenoiseMethod>,
    pub tonemap: Tonemap,
    pub exposure: f32,
    pub view: View,
    /// A glTF camera's index or name (None: the file's default).
    pub camera: Option<String>,
    /// A material variant's name (None: the default materials).
    pub variant: Option<String>,
}

/// What the scene offers to choose from (glTF cameras and variants).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Choices {
    /// (value for `camera`, label) of each of the file's cameras.
    pub cameras: Vec<(String, String)>,
    pub variants: Vec<String>,
    /// Each camera's name in the file, if any (what --camera may give).
    #[serde(skip)]
    pub camera_names: Vec<Option<String>>,
}

impl Choices {
    /// `k` with its camera as an index and its variant as a name, the
    /// values the page's choosers use (--camera and --variant take either).
    pub fn canonical(&self, mut k: Knobs) -> Knobs {
        if let Some(c) = &k.camera {
            if let Some(i) = self.camera_names.iter().position(|n| n.as_ref() == Some(c)) {
                k.camera = Some(i.to_string());
            }
        }
        if let Some(v) = &k.variant {
            if let Some(name) = v.parse::<usize>().ok().and_then(|i| self.variants.get(i)) {
                if !self.variants.contains(v) {
                    k.variant = Some(name.clone());
                }
            }
        }
        k
    }
}

/// A settings message from the page: any subset of the settings, by name.
/// An unknown field is refused, so a typo is not silently ignored.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Patch {
    pub integrator: Option<String>,
    pub arch: Option<String>,
    pub max_depth: Option<u32>,
    pub accel: Option<String>,
    /// "none" or a denoiser.
    pub denoise: Option<String>,
    pub tonemap: Option<String>,
    pub exposure: Option<f32>,
    pub view: Option<String>,
    /// "" for the file's default.
    pub camera: Option<String>,
    /// "" for the default materials.
    pub variant: Option<String>,
}

/// Parses one of a value enum's names, or says which names there are.
fn pick<T: ValueEnum>(field: &str, value: &str) -> Result<T, String> {
    T::from_str(value, true).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value())
            .map(|p| p.get_name().to_string())
            .collect();
        format!("{field}: '{value}' is not one of {}", names.join(", "))
    })
}

/// The most stops the exposure may move either way.
pub const MAX_EXPOSURE: f32 = 20.0;

impl Patch {
    /// The settings after this patch, or what is wrong with it (naming the
    /// field and the allowed values).
    pub fn apply_to(&self, k: &Knobs, choices: &Choices) -> Result<Knobs, String> {
        let mut n = k.clone();
        if let Some(v) = &self.integrator {
            n.integrator = pick("integrator", v)?;
            if n.integrator == Integrator::Radiosity {
                return Err(
                    "integrator: radiosity solves the scene once before it renders; `vkwave render --integrator radiosity` renders it, the viewer does not"
                        .into(),
                );
            }
        }
        if let Some(v) = &self.arch {
            n.arch = pick("arch", v)?;
        }
        if let Some(d) = self.max_depth {
            if d == 0 || d > MAX_DEPTH_LIMIT {
                return Err(format!("max_depth: {d} is not in 1..={MAX_DEPTH_LIMIT}"));
            }
            n.max_depth = d;
        }
        if let Some(v) = &self.accel {
            n.accel = pick("accel", v)?;
        }
        if let Some(v) = &self.denoise {
            n.denoise = match v.as_str() {
                "none" | "" => None,
                _ => Some(pick("denoise", v)?),
            };
        }
        if let Some(v) = &self.tonemap {
            n.tonemap = pick("tonemap", v)?;
        }
        if let Some(e) = self.exposure {
            if !(e.is_finite() && e.abs() <= MAX_EXPOSURE) {
                return Err(format!(
                    "exposure: {e} is not a number of stops in -{MAX_EXPOSURE}..={MAX_EXPOSURE}"
                ));
            }
            n.exposure = e;
        }
        if let Some(v) = &self.view {
            n.view = pick("view", v)?;
        }
        if let Some(c) = &self.camera {
            n.camera = match c.as_str() {
                "" => None,
                _ if choices.cameras.iter().any(|(v, _)| v == c) => Some(c.clone()),
                _ => return Err(format!("camera: the scene has no camera '{c}'")),
            };
        }
        if let Some(v) = &self.variant {
            n.variant = match v.as_str() {
                "" => None,
                _ if choices.variants.contains(v) => Some(v.clone()),
                _ => return Err(format!("variant: the scene has no variant '{v}'")),
            };
        }
        Ok(n)
    }
}

/// How much of the render a change of settings redoes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Redo {
    /// Only how the image is shown (tonemap, exposure, view, denoiser).
    Show,
    /// Start the samples again (integrator, architecture, depth).
    Restart,
    /// Load and upload the scene again (structure, camera, variant).
    Reload,
}

impl Knobs {
    /// What going from `self` to `next` redoes.
    pub fn redo(&self, next: &Knobs) -> Redo {
        if self.accel != next.accel || self.camera != next.camera || self.variant != next.variant {
            Redo::Reload
        } else if self.integrator != next.integrator
            || self.arch != next.arch
            || self.max_depth != next.max_depth
        {
            Redo::Restart
        } else {
            Redo::Show
        }
    }
}

/// A camera message from the page.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum CameraMove {
    /// Turn around the target: [right, up] in radians (a drag).
    Orbit([f32; 2]),
    /// Move eye and target together: [right, up] in view heights at the
    /// target's distance (1: the picture's height).
    Pan([f32; 2]),
    /// Scale the eye's distance to the target (below 1: closer).
    Zoom(f32),
    /// Back to the scene's camera.
    Reset,
    /// An explicit camera.
    Set(SetCamera),
}

/// An explicit camera from the page (`{"set": {...}}`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetCamera {
    eye: [f32; 3],
    target: [f32; 3],
    #[serde(default = "y_up")]
    up: [f32; 3],
    /// Vertical field of view, degrees (default: unchanged).
    yfov_deg: Option<f32>,
}

impl SetCamera {
    fn check(&self) -> Result<(), String> {
        let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
        if !finite(&self.eye) || !finite(&self.target) || !finite(&self.up) {
            return Err("set: eye, target and up must be finite".into());
        }
        let (e, t, u) = self.vectors();
        if (t - e).length() < 1e-6 {
            return Err("set: eye and target are the same point".into());
        }
        if u.cross(t - e).length() < 1e-6 * u.length() * (t - e).length() {
            return Err("set: up is zero or along the view direction".into());
        }
        match self.yfov_deg {
            Some(f) if !(f.is_finite() && f > 0.1 && f < 179.0) => {
                Err(format!("set: yfov_deg {f} must be in 0.1..179"))
            }
            _ => Ok(()),
        }
    }

    fn vectors(&self) -> (Vec3, Vec3, Vec3) {
        (self.eye.into(), self.target.into(), self.up.into())
    }
}

fn y_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}

/// How far a polar angle stays from the up axis (radians), so the view
/// never looks straight along it (where "right" is undefined).
const POLE: f32 = 0.01;

impl CameraMove {
    /// Checks the numbers (finite, in range) before the move is applied.
    pub fn check(&self) -> Result<(), String> {
        let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
        match self {
            CameraMove::Orbit(d) if !finite(d) || d.iter().any(|x| x.abs() > 10.0) => Err(format!(
                "orbit: {d:?} must be two finite angles of at most 10 radians"
            )),
            CameraMove::Pan(d) if !finite(d) || d.iter().any(|x| x.abs() > 100.0) => Err(format!(
                "pan: {d:?} must be two finite offsets of at most 100 view heights"
            )),
            CameraMove::Zoom(f) if !(f.is_finite() && (1e-3..=1e3).contains(f)) => {
                Err(format!("zoom: {f} must be a factor in 0.001..=1000"))
            }
            CameraMove::Set(set) => set.check(),
            _ => Ok(()),
        }
    }
}

/// The camera after `m` (checked), from `cam`; `home` is the scene's camera
/// for Reset. Orbit and zoom keep the target; the eye moves on a sphere
/// around it, never past the poles of the up axis.
pub fn apply(cam: &Camera, home: &Camera, m: &CameraMove) -> Camera {
    let mut c = cam.clone();
    let up = cam.up.try_normalize().unwrap_or(Vec3::Y);
    let offset = cam.eye - cam.target;
    let dist = offset.length().max(1e-6);
    match m {
        CameraMove::Reset => return home.clone(),
        CameraMove::Orbit([dx, dy]) => {
            // Spherical coordinates about `up`: theta from up, phi around it.
            let dir = offset / dist;
            let reference = if up.cross(Vec3::Z).length() > 1e-3 {
                Vec3::Z
            } else {
                Vec3::X
            };
            let e1 = (reference - up * up.dot(reference)).normalize();
            let e2 = up.cross(e1);
            let theta = dir.dot(up).clamp(-1.0, 1.0).acos();
            let phi = dir.dot(e2).atan2(dir.dot(e1));
            // Dragging right turns the camera to the right of the target:
            // the eye moves left around it.
            let phi = phi - dx;
            let theta = (theta - dy).clamp(POLE, std::f32::consts::PI - POLE);
            let d = up * theta.cos() + (e1 * phi.cos() + e2 * phi.sin()) * theta.sin();
            c.eye = cam.target + d * dist;
        }
        CameraMove::Pan([dx, dy]) => {
            let towards = -offset / dist;
            let right = towards.cross(up).try_normalize().unwrap_or(Vec3::X);
            let true_up = right.cross(towards);
            let height = match cam.ortho {
                Some(h) => 2.0 * h,
                None => 2.0 * dist * (cam.yfov * 0.5).tan(),
            };
            let shift = (right * *dx + true_up * *dy) * height;
            c.eye += shift;
            c.target += shift;
        }
        CameraMove::Zoom(f) => {
            match &mut c.ortho {
                Some(h) => *h *= f,
                None => c.eye = cam.target + offset * *f,
            };
        }
        CameraMove::Set(set) => {
            (c.eye, c.target, c.up) = set.vectors();
            if let Some(f) = set.yfov_deg {
                c.yfov = f.to_radians();
            }
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera {
            eye: Vec3::new(0.0, 1.0, 5.0),
            target: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::Y,
            yfov: 40f32.to_radians(),
            aspect: None,
            ortho: None,
        }
    }

    fn knobs() -> Knobs {
        Knobs {
            integrator: Integrator::Path,
            arch: Arch::Wavefront,
            max_depth: 8,
            accel: AccelKind::Bvh,
            denoise: None,
            tonemap: Tonemap::Clamp,
            exposure: 0.0,
            view: View::Beauty,
            camera: None,
            variant: None,
        }
    }

    #[test]
    fn orbit_keeps_the_distance_and_turns_the_eye_around_the_target() {
        let c = camera();
        let o = apply(&c, &c, &CameraMove::Orbit([0.5, 0.0]));
        assert!(((o.eye - o.target).length() - 5.0).abs() < 1e-4);
        assert_eq!(o.target, c.target);
        assert!((o.eye.y - c.eye.y).abs() < 1e-4, "a level drag stays level");
        // Dragging right moves the eye to -x (the camera turns right around
        // the target): the angle moved is the drag's.
        assert!(o.eye.x < -1.0, "{:?}", o.eye);
        let angle = (c.eye - c.target).angle_between(o.eye - o.target);
        assert!((angle - 0.5).abs() < 1e-4, "{angle}");
    }

    #[test]
    fn orbit_stops_short_of_the_poles() {
        let c = camera();
        let o = apply(&c, &c, &CameraMove::Orbit([0.0, 10.0]));
        let d = (o.eye - o.target).normalize();
        assert!(d.dot(Vec3::Y) < (POLE * 0.5).cos(), "{d:?}");
        assert!(d.dot(Vec3::Y) > 0.99, "{d:?}");
        assert!(o.eye.is_finite());
    }

    #[test]
    fn pan_moves_eye_and_target_together_and_zoom_keeps_the_target() {
        let c = camera();
        let p = apply(&c, &c, &CameraMove::Pan([0.5, 0.0]));
        assert_eq!(p.eye - p.target, c.eye - c.target);
        let height = 2.0 * 5.0 * (20f32.to_radians()).tan();
        assert!((p.target.x - 0.5 * height).abs() < 1e-4, "{:?}", p.target);
        let z = apply(&c, &c, &CameraMove::Zoom(0.5));
        assert_eq!(z.target, c.target);
        assert!(((z.eye - z.target).length() - 2.5).abs() < 1e-5);
        let r = apply(&z, &c, &CameraMove::Reset);
        assert_eq!(r, c);
    }

    #[test]
    fn bad_moves_are_refused_with_what_is_wrong() {
        for (m, what) in [
            (CameraMove::Orbit([f32::NAN, 0.0]), "orbit"),
            (CameraMove::Zoom(0.0), "zoom"),
            (CameraMove::Pan([1e9, 0.0]), "pan"),
            (
                CameraMove::Set(SetCamera {
                    eye: [0.0; 3],
                    target: [0.0; 3],
                    up: [0.0, 1.0, 0.0],
                    yfov_deg: None,
                }),
                "same point",
            ),
        ] {
            let e = m.check().unwrap_err();
            assert!(e.contains(what), "{e}");
        }
        let m: CameraMove = serde_json::from_str(r#"{"orbit":[0.1,0.2]}"#).unwrap();
        assert_eq!(m, CameraMove::Orbit([0.1, 0.2]));
        assert!(serde_json::from_str::<CameraMove>(r#"{"spin":1}"#).is_err());
        let m: CameraMove =
            serde_json::from_str(r#"{"set":{"eye":[0,1,5],"target":[0,1,0],"yfov_deg":30}}"#)
                .unwrap();
        m.check().unwrap();
        let c = apply(&camera(), &camera(), &m);
        assert_eq!((c.eye, c.up), (Vec3::new(0.0, 1.0, 5.0), Vec3::Y));
        assert!((c.yfov - 30f32.to_radians()).abs() < 1e-6);
    }

    #[test]
    fn patches_are_checked_and_say_what_redoes() {
        let k = knobs();
        let choices = Choices {
            cameras: vec![("0".into(), "0: front".into())],
            variants: vec!["red".into()],
            camera_names: vec![Some("front".into())],
        };
        let named = Knobs {
            camera: Some("front".into()),
            variant: Some("0".into()),
            ..k.clone()
        };
        let c = choices.canonical(named);
        assert_eq!(
            (c.camera.as_deref(), c.variant.as_deref()),
            (Some("0"), Some("red"))
        );
        let p: Patch = serde_json::from_str(r#"{"integrator":"whitted"}"#).unwrap();
        let n = p.apply_to(&k, &choices).unwrap();
        assert_eq!(n.integrator, Integrator::Whitted);
        assert_eq!(k.redo(&n), Redo::Restart);
        let p: Patch = serde_json::from_str(r#"{"exposure":1.5,"view":"depth"}"#).unwrap();
        assert_eq!(k.redo(&p.apply_to(&k, &choices).unwrap()), Redo::Show);
        let p: Patch = serde_json::from_str(r#"{"variant":"red","camera":"0"}"#).unwrap();
        assert_eq!(k.redo(&p.apply_to(&k, &choices).unwrap()), Redo::Reload);
        for (json, what) in [
            (r#"{"integrator":"magic"}"#, "whitted, path"),
            (r#"{"integrator":"radiosity"}"#, "radiosity"),
            (r#"{"max_depth":0}"#, "max_depth"),
            (r#"{"max_depth":99}"#, "max_depth"),
            (r#"{"exposure":1e9}"#, "exposure"),
            (r#"{"camera":"7"}"#, "no camera '7'"),
            (r#"{"variant":"blue"}"#, "no variant"),
            (r#"{"view":"x-ray"}"#, "beauty"),
        ] {
            let p: Patch = serde_json::from_str(json).unwrap();
            let e = p.apply_to(&k, &choices).unwrap_err();
            assert!(e.contains(what), "{json}: {e}");
        }
        assert!(serde_json::from_str::<Patch>(r#"{"integrater":"path"}"#).is_err());
    }
}
