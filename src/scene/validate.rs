//! Scene validation: what a loader made, checked before it reaches the
//! device (the GPU would compute garbage from a NaN or a bad index).

use super::*;

fn finite3(v: Vec3) -> bool {
    v.is_finite()
}

impl Scene {
    /// Rejects what would make the GPU compute garbage: non-finite numbers,
    /// bad radii, material indices out of range, degenerate cameras.
    pub fn validate(&self) -> Result<()> {
        let checks = [
            Scene::validate_images,
            Scene::validate_materials,
            Scene::validate_geometry,
            Scene::validate_instancing,
            Scene::validate_view_and_lights,
            |s: &Scene| {
                s.fog
                    .as_ref()
                    .map_or(Ok(()), |f| f.check().map_err(|e| format!("fog: {e}")))
            },
        ];
        for check in checks {
            check(self).map_err(|detail| Error::Scene {
                scene: self.name.clone(),
                detail,
            })?;
        }
        Ok(())
    }

    /// Every image's bytes match its size.
    fn validate_images(&self) -> std::result::Result<(), String> {
        for (i, img) in self.images.iter().enumerate() {
            if img.rgba8.len() != img.width as usize * img.height as usize * 4 || img.width == 0 {
                return Err(format!(
                    "image {i} '{}' has {} bytes for {}x{} RGBA8 texels",
                    img.name,
                    img.rgba8.len(),
                    img.width,
                    img.height
                ));
            }
        }
        Ok(())
    }

    /// Finite factors, no negative emission, textures naming an image.
    fn validate_materials(&self) -> std::result::Result<(), String> {
        for m in &self.materials {
            let numbers = [
                m.metallic,
                m.roughness,
                m.ior,
                m.transmission,
                m.specular,
                m.normal_scale,
                m.base_color.x,
                m.base_color.y,
                m.base_color.z,
                m.base_color.w,
                m.clearcoat.weight,
                m.clearcoat.roughness,
                m.clearcoat.normal_scale,
                m.sheen.roughness,
                m.anisotropy.strength,
                m.anisotropy.rotation,
                m.iridescence.factor,
                m.iridescence.ior,
                m.iridescence.thickness_min,
                m.iridescence.thickness_max,
                m.diffuse_transmission.factor,
            ];
            if !numbers.iter().all(|x| x.is_finite())
                || !finite3(m.emission)
                || !finite3(m.specular_color)
                || !finite3(m.attenuation_color)
                || !finite3(m.sheen.color)
                || !finite3(m.diffuse_transmission.color)
            {
                return Err(format!("material '{}' has a non-finite value", m.name));
            }
            if m.emission.min_element() < 0.0 {
                return Err(format!("material '{}' has an invalid value", m.name));
            }
            for t in m.texture_slots().into_iter().filter_map(|(t, _)| t) {
                if t.image as usize >= self.images.len() {
                    return Err(format!(
                        "material '{}' uses image {} but the scene has {}",
                        m.name,
                        t.image,
                        self.images.len()
                    ));
                }
                if !t.transform.iter().flatten().all(|x| x.is_finite()) {
                    return Err(format!(
                        "material '{}' has a non-finite texture transform",
                        m.name
                    ));
                }
            }
        }
        Ok(())
    }

    /// Finite triangles, spheres, shapes and planes, each naming a material.
    fn validate_geometry(&self) -> std::result::Result<(), String> {
        let nmat = self.materials.len() as u32;
        let material = |what: String, m: u32| {
            if m >= nmat {
                Err(format!("{what} uses material {m} but the scene has {nmat}"))
            } else {
                Ok(())
            }
        };
        for (i, t) in self.triangles.iter().enumerate() {
            if !t.p.iter().all(|&p| finite3(p))
                || !t.n.iter().all(|&n| finite3(n))
                || !t.uv.iter().all(|uv| uv.is_finite())
                || !t.tangent.iter().all(|tg| tg.is_finite())
            {
                return Err(format!(
                    "triangle {i} has a non-finite vertex, normal, uv or tangent"
                ));
            }
            material(format!("triangle {i}"), t.material)?;
        }
        for (i, s) in self.spheres.iter().enumerate() {
            if !finite3(s.center) || !s.radius.is_finite() || s.radius <= 0.0 {
                return Err(format!(
                    "sphere {i} has centre {:?} and radius {} (need finite, radius > 0)",
                    s.center, s.radius
                ));
            }
            material(format!("sphere {i}"), s.material)?;
        }
        for (i, s) in self.shapes.iter().enumerate() {
            s.validate()
                .map_err(|d| format!("shape {i} '{}': {d}", s.name))?;
            material(format!("shape {i} '{}'", s.name), s.material)?;
        }
        for (i, p) in self.planes.iter().enumerate() {
            if !p.normal.is_finite() || !p.offset.is_finite() || p.normal.length_squared() < 1e-12 {
                return Err(format!("plane {i} has an invalid normal or offset"));
            }
            material(format!("plane {i}"), p.material)?;
        }
        Ok(())
    }

    /// The lens, the punctual lights and the camera.
    fn validate_view_and_lights(&self) -> std::result::Result<(), String> {
        let lens_ok = self.lens.radius.is_finite()
            && self.lens.radius >= 0.0
            && self.lens.focus_distance.is_finite()
            && self.lens.focus_distance > 0.0;
        if !lens_ok {
            return Err(format!(
                "lens radius {} and focus distance {} (need radius >= 0, focus > 0)",
                self.lens.radius, self.lens.focus_distance
            ));
        }
        for (i, l) in self.lights.iter().enumerate() {
            if !finite3(l.position) || !finite3(l.direction) || !finite3(l.intensity) {
                return Err(format!("light {i} has a non-finite value"));
            }
            if l.kind != LightKind::Point && l.direction.length_squared() < 1e-12 {
                return Err(format!("light {i} has no direction"));
            }
        }
        if let Some(c) = &self.camera {
            c.validate()?;
        }
        Ok(())
    }

    /// The instancing's own rules: mesh ranges contiguous up to the end of
    /// the triangles, instances naming a mesh, finite and invertible
    /// transforms, and no emissive mesh (lights are sampled from world
    /// triangles: a loader keeps emissive meshes flat).
    fn validate_instancing(&self) -> std::result::Result<(), String> {
        let inst = &self.instancing;
        if inst.is_empty() {
            return Ok(());
        }
        let mut at = self.world_triangle_count();
        for (i, m) in inst.meshes.iter().enumerate() {
            if m.start != at || m.end < m.start || m.end > self.triangles.len() {
                return Err(format!(
                    "instanced mesh {i} covers triangles {m:?}; meshes must follow each other from {at} to the end ({})",
                    self.triangles.len()
                ));
            }
            if let Some(t) = self.triangles[m.clone()]
                .iter()
                .find(|t| self.materials[t.material as usize].is_emissive())
            {
                return Err(format!(
                    "instanced mesh {i} uses the emissive material '{}'; emitters must be world triangles (flatten the mesh)",
                    self.materials[t.material as usize].name
                ));
            }
            at = m.end;
        }
        if at != self.triangles.len() {
            return Err(format!(
                "instanced meshes end at triangle {at} of {}",
                self.triangles.len()
            ));
        }
        for (k, i) in inst.instances.iter().enumerate() {
            if i.mesh as usize >= inst.meshes.len() {
                return Err(format!(
                    "instance {k} names mesh {} of {}",
                    i.mesh,
                    inst.meshes.len()
                ));
            }
            if !i.object_to_world.is_finite() {
                return Err(format!("instance {k} has a non-finite transform"));
            }
            let m = i.object_to_world;
            let det = glam::Mat3::from_mat4(m).determinant();
            let scale = m.x_axis.truncate().length()
                + m.y_axis.truncate().length()
                + m.z_axis.truncate().length();
            if det.abs() <= 1e-12 * scale.powi(3).max(1e-30) || m.row(3) != glam::Vec4::W {
                return Err(format!(
                    "instance {k} has a singular or projective transform"
                ));
            }
        }
        Ok(())
    }
}

impl Shape {
    /// Rejects non-finite or singular transforms and degenerate shapes.
    pub fn validate(&self) -> Result<(), String> {
        if !self.object_to_world.is_finite() {
            return Err("non-finite transform".into());
        }
        let det = glam::Mat3::from_mat4(self.object_to_world).determinant();
        let scale = self.object_to_world.x_axis.truncate().length()
            + self.object_to_world.y_axis.truncate().length()
            + self.object_to_world.z_axis.truncate().length();
        let flat_ok = matches!(
            self.kind,
            ShapeKind::Disk { .. } | ShapeKind::Polygon { .. }
        );
        if !flat_ok && det.abs() <= 1e-12 * scale.powi(3).max(1e-30) {
            return Err("singular transform (a zero scale?)".into());
        }
        match &self.kind {
            ShapeKind::Disk { inner } if !(0.0..1.0).contains(inner) => Err(format!(
                "disk inner radius fraction {inner} must be in [0, 1)"
            )),
            ShapeKind::Polygon { rings, .. } => {
                if rings.is_empty() || rings.iter().any(|r| r.len() < 3) {
                    return Err("a polygon ring needs at least 3 vertices".into());
                }
                if rings.iter().flatten().any(|p| !p.is_finite()) {
                    return Err("non-finite polygon vertex".into());
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}
