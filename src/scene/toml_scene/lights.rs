//! [[lights]]: punctual lights (point, spot, directional) and area lights
//! (quad, disk, sphere: emissive geometry sampled by area).

use super::*;

impl Builder<'_> {
    /// Light `i`, its keys checked against its type.
    pub(super) fn light(
        &mut self,
        i: usize,
        l: &Spanned<LightDef>,
        raw: &toml::Table,
    ) -> Result<()> {
        let at = l.span().start;
        let def = l.get_ref();
        let e = Entry::new(self.ctx, at, "light", i, &def.kind, def.name.as_ref());
        self.ctx.check_finite(at, &e.what, raw)?;
        e.check_keys(&def.kind, raw, LIGHT_KEYS, &["type", "name"], "light")?;
        match def.kind.as_str() {
            "point" | "spot" | "directional" => {
                let light = punctual(&e, def)?;
                self.scene.lights.push(light);
            }
            area => self.area_light(&e, area, def)?,
        }
        Ok(())
    }

    /// An area light: an emissive material (one-sided unless
    /// `double_sided`) on a quad, a 64-segment disk fan or a sphere.
    fn area_light(&mut self, e: &Entry<'_>, area: &str, def: &LightDef) -> Result<()> {
        let radiance = e.need(def.radiance, "radiance")?;
        let what = &e.what;
        let mut m = Material::emissive(&format!("{what} emitter"), Vec3::ZERO, radiance);
        m.double_sided = def.double_sided.unwrap_or(false);
        let scene = &mut self.scene;
        scene.materials.push(m);
        let mi = (scene.materials.len() - 1) as u32;
        match area {
            "quad" => {
                let c = e.need(def.corner, "corner")?;
                let u = e.need(def.edge_u, "edge_u")?;
                let v = e.need(def.edge_v, "edge_v")?;
                if u.cross(v).length_squared() < 1e-12 {
                    return Err(e.err("edge_u and edge_v are parallel"));
                }
                // Emits towards edge_u x edge_v.
                scene
                    .triangles
                    .push(Triangle::flat([c, c + u, c + u + v], mi));
                scene
                    .triangles
                    .push(Triangle::flat([c, c + u + v, c + v], mi));
            }
            "disk" => {
                let c = e.need(def.center, "center")?;
                let n = e.need(def.normal, "normal")?.normalize_or_zero();
                if n == Vec3::ZERO {
                    return Err(e.err("normal is zero"));
                }
                let r = e.positive(def.radius, "radius")?;
                // A 64-segment fan: sampled by area like any emissive triangle.
                let a = n.any_orthonormal_vector() * r;
                let b = n.cross(a);
                let seg = 64;
                for k in 0..seg {
                    let p = |k: usize| {
                        let th = k as f32 / seg as f32 * std::f32::consts::TAU;
                        c + a * th.cos() + b * th.sin()
                    };
                    let mut t = Triangle::flat([c, p(k), p(k + 1)], mi);
                    if t.n[0].dot(n) < 0.0 {
                        t = Triangle::flat([c, p(k + 1), p(k)], mi);
                    }
                    scene.triangles.push(t);
                }
            }
            _ => {
                let c = e.need(def.center, "center")?;
                let r = e.positive(def.radius, "radius")?;
                scene.spheres.push(Sphere {
                    center: c,
                    radius: r,
                    material: mi,
                });
            }
        }
        Ok(())
    }
}

/// A point, spot or directional light.
fn punctual(e: &Entry<'_>, def: &LightDef) -> Result<Light> {
    let intensity = e.need(def.intensity, "intensity")?;
    let kind = match def.kind.as_str() {
        "point" => LightKind::Point,
        "directional" => LightKind::Directional,
        _ => {
            let outer = def.outer_angle.unwrap_or(30.0);
            let inner = def.inner_angle.unwrap_or(outer * 0.8);
            if !(0.0 < outer && outer < 90.0 && 0.0 <= inner && inner <= outer) {
                return Err(e.err("need 0 <= inner_angle <= outer_angle < 90 degrees"));
            }
            LightKind::Spot {
                inner: inner.to_radians(),
                outer: outer.to_radians(),
            }
        }
    };
    let direction = if kind == LightKind::Point {
        Vec3::ZERO
    } else {
        let d = e.need(def.direction, "direction")?;
        if d.length_squared() < 1e-12 {
            return Err(e.err("direction is zero"));
        }
        d.normalize()
    };
    let position = if kind == LightKind::Directional {
        Vec3::ZERO
    } else {
        e.need(def.position, "position")?
    };
    Ok(Light {
        kind,
        position,
        direction,
        intensity,
        range: def.range.filter(|r| *r > 0.0),
    })
}
