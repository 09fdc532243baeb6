//! [[objects]]: analytic primitives (sphere, ellipsoid, box, cylinder,
//! cone, disk, plane, convex and concave polygons with holes) and included
//! glTF files, each under its translate / rotate / scale.

use super::*;

impl Builder<'_> {
    /// Object `i`, its keys checked against its type.
    pub(super) fn object(
        &mut self,
        i: usize,
        o: &Spanned<ObjectDef>,
        raw: &toml::Table,
    ) -> Result<()> {
        let at = o.span().start;
        let def = o.get_ref();
        let e = Entry::new(self.ctx, at, "object", i, &def.kind, def.name.as_ref());
        self.ctx.check_finite(at, &e.what, raw)?;
        let common = ["type", "name", "material", "translate", "rotate", "scale"];
        e.check_keys(&def.kind, raw, OBJECT_KEYS, &common, "object")?;
        let transform = transform(&e, def)?;
        let material = self.object_material(&e, def)?;
        let centre = def.center.map(v3).unwrap_or(Vec3::ZERO);
        let (kind, local) = match def.kind.as_str() {
            "sphere" => {
                let r = e.positive(def.radius, "radius")?;
                // Untransformed, a sphere stays a sphere; otherwise an
                // ellipsoid.
                if def.rotate.is_none() && def.scale.is_none() {
                    self.scene.spheres.push(Sphere {
                        center: transform.transform_point3(centre),
                        radius: r,
                        material,
                    });
                    return Ok(());
                }
                let local =
                    Mat4::from_scale_rotation_translation(Vec3::splat(r), Quat::IDENTITY, centre);
                (ShapeKind::Ellipsoid, local)
            }
            "plane" => {
                let plane = plane(&e, def, transform, material)?;
                self.scene.planes.push(plane);
                return Ok(());
            }
            "polygon" => polygon(&e, def)?,
            "gltf" => return self.include(&e, def, transform, material),
            _ => analytic(&e, def, centre)?,
        };
        let name = def
            .name
            .clone()
            .unwrap_or_else(|| format!("{} {i}", def.kind));
        self.scene.shapes.push(Shape {
            name,
            kind,
            object_to_world: transform * local,
            material,
        });
        Ok(())
    }

    /// The material the object names; none: the glTF's own (an include) or
    /// the default grey.
    fn object_material(&mut self, e: &Entry<'_>, def: &ObjectDef) -> Result<u32> {
        Ok(match &def.material {
            Some(name) => *self
                .material_index
                .get(name)
                .ok_or_else(|| e.err(format!("no material named '{name}'")))?,
            None if def.kind == "gltf" => 0,
            None => *self.default_material.get_or_insert_with(|| {
                let scene = &mut self.scene;
                scene
                    .materials
                    .push(Material::diffuse("default", Vec3::splat(0.8)));
                (scene.materials.len() - 1) as u32
            }),
        })
    }

    /// A glTF file included at `path` (relative to the scene file), its
    /// materials kept unless the object names one.
    fn include(
        &mut self,
        e: &Entry<'_>,
        def: &ObjectDef,
        transform: Mat4,
        material: u32,
    ) -> Result<()> {
        let rel = def.path.as_ref().ok_or_else(|| e.err("needs 'path'"))?;
        let base = self.ctx.path.parent().unwrap_or(Path::new("."));
        let file_path: PathBuf = base.join(rel);
        let sub = super::super::gltf::load(&file_path).map_err(|err| e.err(err))?;
        let material = def.material.as_ref().map(|_| material);
        include_gltf(&mut self.scene, sub, transform, material);
        Ok(())
    }
}

/// The object's translate * rotate (degrees, applied x, then y, then z) *
/// scale.
fn transform(e: &Entry<'_>, def: &ObjectDef) -> Result<Mat4> {
    let s = def.scale.map(v3).unwrap_or(Vec3::ONE);
    if s.min_element().abs() < 1e-12 {
        return Err(e.err("scale has a zero component"));
    }
    let r = def.rotate.map(v3).unwrap_or(Vec3::ZERO) * (std::f32::consts::PI / 180.0);
    let q = Quat::from_euler(EulerRot::ZYX, r.z, r.y, r.x);
    let t = def.translate.map(v3).unwrap_or(Vec3::ZERO);
    Ok(Mat4::from_scale_rotation_translation(s, q, t))
}

/// An ellipsoid, box, cylinder, cone or disk: its kind and the transform
/// of its canonical shape to the object's frame.
fn analytic(e: &Entry<'_>, def: &ObjectDef, centre: Vec3) -> Result<(ShapeKind, Mat4)> {
    let at = |scale: Vec3, q: Quat| Mat4::from_scale_rotation_translation(scale, q, centre);
    Ok(match def.kind.as_str() {
        "ellipsoid" => {
            let radii = e.need(def.radii, "radii")?;
            if radii.min_element() <= 0.0 {
                return Err(e.err("radii must be > 0"));
            }
            (ShapeKind::Ellipsoid, at(radii, Quat::IDENTITY))
        }
        "box" => {
            let size = e.need(def.size, "size")?;
            if size.min_element() <= 0.0 {
                return Err(e.err("size must be > 0 on every axis"));
            }
            (ShapeKind::Box, at(size * 0.5, Quat::IDENTITY))
        }
        "cylinder" | "cone" => {
            let r = e.positive(def.radius, "radius")?;
            let h = e.positive(def.height, "height")?;
            let kind = if def.kind == "cylinder" {
                ShapeKind::Cylinder
            } else {
                ShapeKind::Cone
            };
            // Canonical y in [-1, 1]: centre is the middle of the axis.
            (kind, at(Vec3::new(r, h * 0.5, r), Quat::IDENTITY))
        }
        _ => {
            // "disk" (check_keys has refused any other type).
            let r = e.positive(def.radius, "radius")?;
            let n = def.normal.map(v3).unwrap_or(Vec3::Y).normalize_or_zero();
            if n == Vec3::ZERO {
                return Err(e.err("normal is zero"));
            }
            let inner = def.inner_radius.unwrap_or(0.0);
            if !(0.0..r).contains(&inner) {
                return Err(e.err(format!("inner_radius = {inner} must be in [0, radius)")));
            }
            let q = Quat::from_rotation_arc(Vec3::Y, n);
            (ShapeKind::Disk { inner: inner / r }, at(Vec3::splat(r), q))
        }
    })
}

/// An infinite plane through `point` with `normal`, placed by `transform`.
fn plane(e: &Entry<'_>, def: &ObjectDef, transform: Mat4, material: u32) -> Result<Plane> {
    let n = e.need(def.normal, "normal")?;
    if n.length_squared() < 1e-12 {
        return Err(e.err("normal is zero"));
    }
    let p = transform.transform_point3(def.point.map(v3).unwrap_or(Vec3::ZERO));
    let nw = (glam::Mat3::from_mat4(transform).inverse().transpose() * n).normalize();
    Ok(Plane {
        normal: nw,
        offset: nw.dot(p),
        material,
    })
}

/// A planar polygon (convex, or concave with holes): its rings in the
/// plane's 2D basis and the frame (u, normal, w) at its first vertex.
fn polygon(e: &Entry<'_>, def: &ObjectDef) -> Result<(ShapeKind, Mat4)> {
    let outer = def.vertices.clone().unwrap_or_default();
    let verts: Vec<Vec3> = outer.iter().copied().map(v3).collect();
    if verts.len() < 3 {
        return Err(e.err(format!(
            "a polygon needs at least 3 vertices, has {}",
            verts.len()
        )));
    }
    // Newell's normal, then an in-plane basis.
    let mut n = Vec3::ZERO;
    for k in 0..verts.len() {
        let (a, b) = (verts[k], verts[(k + 1) % verts.len()]);
        n += Vec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    if n.length_squared() < 1e-20 {
        return Err(e.err("the vertices are collinear"));
    }
    let n = n.normalize();
    let origin = verts[0];
    let u = (verts[1] - origin).normalize_or_zero();
    let u = if u == Vec3::ZERO {
        n.any_orthonormal_vector()
    } else {
        (u - n * u.dot(n)).normalize()
    };
    let w = n.cross(u); // object z axis, so that (x, y, z) = (u, n, w) is right-handed
    let extent = verts
        .iter()
        .map(|p| (*p - origin).length())
        .fold(0.0, f32::max)
        .max(1e-6);
    let mut rings = Vec::new();
    let holes = def.holes.clone().unwrap_or_default();
    for (ri, ring) in std::iter::once(outer).chain(holes).enumerate() {
        if ring.len() < 3 {
            return Err(e.err(format!("hole {} needs at least 3 vertices", ri - 1)));
        }
        let mut r2 = Vec::new();
        for (vi, p) in ring.iter().enumerate() {
            let d = v3(*p) - origin;
            if d.dot(n).abs() > 1e-4 * extent {
                return Err(e.err(format!(
                    "vertex {vi} of ring {ri} is {:.3e} off the polygon's plane (not planar)",
                    d.dot(n).abs()
                )));
            }
            r2.push(Vec2::new(d.dot(u), d.dot(w)));
        }
        rings.push(r2);
    }
    let local = Mat4::from_cols(
        u.extend(0.0),
        n.extend(0.0),
        w.extend(0.0),
        origin.extend(1.0),
    );
    let convex = def.convex.unwrap_or(false);
    if convex && rings.len() > 1 {
        return Err(e.err("a convex polygon cannot have holes"));
    }
    Ok((ShapeKind::Polygon { rings, convex }, local))
}
