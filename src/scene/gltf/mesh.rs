//! Meshes: primitives read, morphed, skinned and placed into triangles;
//! MikkTSpace tangents; instanced meshes (shared and EXT_mesh_gpu_instancing).

use super::*;

impl<'a> Loader<'a> {
    /// The instance transforms of an EXT_mesh_gpu_instancing extension
    /// object: T * R * S from its TRANSLATION, ROTATION (unit quaternion) and
    /// SCALE accessors, each optional, all of one count. Instances are
    /// flattened: each becomes a copy of the mesh's triangles.
    pub(super) fn instances(&self, ext: &serde_json::Value, node_name: &str) -> Result<Vec<Mat4>> {
        let what = format!("{node_name}: EXT_mesh_gpu_instancing");
        let attr = |name: &str| -> Result<Option<Vec<Vec4>>> {
            let Some(v) = ext.get("attributes").and_then(|a| a.get(name)) else {
                return Ok(None);
            };
            let idx = v.as_u64().unwrap_or(u64::MAX) as usize;
            let acc = self
                .document_accessor(idx)
                .ok_or_else(|| self.err(format!("{what}: {name} accessor {v} does not exist")))?;
            let dims = if name == "ROTATION" {
                Dimensions::Vec4
            } else {
                Dimensions::Vec3
            };
            if acc.dimensions() != dims {
                return Err(self.err(format!(
                    "{what}: {name} accessor {idx} is {:?}, expected {dims:?}",
                    acc.dimensions()
                )));
            }
            let values = self.read_floats(&acc, &format!("{what} {name}"))?;
            Ok(Some(values.into_iter().map(Vec4::from).collect()))
        };
        let (t, r, sc) = (attr("TRANSLATION")?, attr("ROTATION")?, attr("SCALE")?);
        let counts: Vec<usize> = [&t, &r, &sc]
            .iter()
            .filter_map(|a| a.as_ref().map(Vec::len))
            .collect();
        let Some(&n) = counts.first() else {
            return Err(self.err(format!("{what} has no TRANSLATION, ROTATION or SCALE")));
        };
        if counts.iter().any(|&c| c != n) {
            return Err(self.err(format!("{what}: attribute counts differ ({counts:?})")));
        }
        (0..n)
            .map(|i| {
                let tr = t.as_ref().map_or(Vec3::ZERO, |t| t[i].truncate());
                let rot = r
                    .as_ref()
                    .map_or(glam::Quat::IDENTITY, |r| glam::Quat::from_vec4(r[i]));
                let s = sc.as_ref().map_or(Vec3::ONE, |s| s[i].truncate());
                let m = Mat4::from_scale_rotation_translation(s, rot.normalize(), tr);
                if m.is_finite() {
                    Ok(m)
                } else {
                    Err(self.err(format!("{what}: instance {i} has a non-finite transform")))
                }
            })
            .collect()
    }

    /// The shared (instanced) copy of `mesh` (rigid, without morph
    /// targets), in object space: made on first use.
    pub(super) fn shared_mesh(
        &mut self,
        mesh: &gltf::Mesh<'_>,
        pose: &Pose,
        node_name: &str,
    ) -> Result<u32> {
        let key = mesh.index();
        if let Some(&id) = self.shared.get(&key) {
            return Ok(id);
        }
        let start = self.scene.triangles.len();
        self.add_mesh(mesh, Mat4::IDENTITY, node_name, pose)?;
        let triangles = self.scene.triangles.split_off(start);
        let id = self.shared_meshes.len() as u32;
        self.shared_meshes.push(triangles);
        self.shared.insert(key, id);
        Ok(id)
    }

    /// Appends the shared meshes after the world triangles and records the
    /// instances (Scene::instancing).
    pub(super) fn finish_instancing(&mut self) {
        if self.instances.is_empty() {
            return;
        }
        let mut meshes = Vec::with_capacity(self.shared_meshes.len());
        for m in std::mem::take(&mut self.shared_meshes) {
            let start = self.scene.triangles.len();
            self.scene.triangles.extend(m);
            meshes.push(start..self.scene.triangles.len());
        }
        self.scene.instancing = Instancing {
            meshes,
            instances: std::mem::take(&mut self.instances),
        };
    }

    /// Adds `mesh` in `pose`: morphed, then placed by the node's `world`
    /// transform, or by linear blend skinning, which replaces it (glTF: the
    /// transform of a skinned mesh's node is ignored).
    pub(super) fn add_mesh(
        &mut self,
        mesh: &gltf::Mesh<'_>,
        world: Mat4,
        node_name: &str,
        pose: &Pose,
    ) -> Result<()> {
        let mesh_name = mesh.name().unwrap_or("unnamed");
        let rigid = Placement::new(world);
        if pose.joints.is_none() && (rigid.det.abs() < 1e-20 || !rigid.normal.is_finite()) {
            self.warnings.push(format!(
                "{node_name}: mesh '{mesh_name}' has a singular transform and is skipped"
            ));
            return Ok(());
        }
        // Warnings gathered while the primitives are read, given after.
        let mut unskinned = Vec::new();
        for (pi, prim) in mesh.primitives().enumerate() {
            let label = format!("mesh {} '{mesh_name}' primitive {pi}", mesh.index());
            let mode = prim.mode();
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                self.warnings
                    .push(format!("{label}: mode {mode:?} is not triangles; skipped"));
                continue;
            }
            // The spec allows a primitive without positions; viewers skip it.
            let Some(pos_acc) = prim.get(&gltf::Semantic::Positions) else {
                self.warnings
                    .push(format!("{label} has no POSITION attribute; skipped"));
                continue;
            };
            let material = self.material_index(&prim.material());
            let mut v = self.read_geometry(&prim, &pos_acc, &label)?;
            self.morph(
                &prim,
                &pose.weights,
                &label,
                &mut v.positions,
                v.normals.as_mut(),
                v.tangents.as_mut(),
            )?;
            let skinned = match &pose.joints {
                Some(joints) => {
                    let m = self.skin_matrices(&prim, joints, v.positions.len(), world, &label)?;
                    if m.is_none() {
                        unskinned.push(format!(
                            "{label}: its node has a skin but the primitive has no JOINTS_0 / WEIGHTS_0; it is placed by the node's transform"
                        ));
                    }
                    m
                }
                None => None,
            };
            let placed: Vec<Placement> = match skinned {
                Some(m) => m.into_iter().map(Placement::new).collect(),
                None => vec![rigid],
            };
            v.place(&placed);
            if let Some(i) = v.positions.iter().position(|p| !p.is_finite()) {
                return Err(self.err(format!(
                    "{label}: vertex {i} is not finite after the node transform (accessor {})",
                    pos_acc.index()
                )));
            }
            let uv_sets = self.scene.materials[material as usize].uv_sets;
            self.read_surface(&prim, &label, uv_sets, &mut v)?;
            let indices: Vec<u32> = match prim.indices() {
                Some(ix) => self.read_indices(&ix, &format!("indices of {label}"))?,
                None => (0..v.positions.len() as u32).collect(),
            };
            if let Some(bad) = indices.iter().find(|&&i| i as usize >= v.positions.len()) {
                return Err(self.err(format!(
                    "{label}: index {bad} is out of range for {} vertices (accessor {})",
                    v.positions.len(),
                    prim.indices().map(|a| a.index()).unwrap_or(0)
                )));
            }
            let first_new = self.scene.triangles.len();
            self.push_triangles(&label, &assemble(mode, &indices), &v, &placed, material);
            self.complete_tangents(&label, material, first_new, &v, uv_sets[0]);
        }
        self.warnings.extend(unskinned);
        Ok(())
    }

    /// A vertex attribute of `label` as floats, checked to have `dims`
    /// (any numeric type: KHR_mesh_quantization; sparse or without a buffer
    /// view).
    fn read_attribute(
        &self,
        acc: &gltf::Accessor<'_>,
        what: &str,
        label: &str,
        dims: Dimensions,
    ) -> Result<Vec<[f32; 4]>> {
        let what = format!("{what} of {label}");
        if acc.dimensions() != dims {
            return Err(self.err(format!(
                "accessor {} ({what}) is {:?}, expected {dims:?}",
                acc.index(),
                acc.dimensions()
            )));
        }
        self.read_floats(acc, &what)
    }

    /// The primitive's positions, normals and tangents in object space, of
    /// one count.
    fn read_geometry(
        &self,
        prim: &gltf::Primitive<'_>,
        pos_acc: &gltf::Accessor<'_>,
        label: &str,
    ) -> Result<Vertices> {
        let vec3 = |v: Vec<[f32; 4]>| v.into_iter().map(|p| Vec4::from(p).truncate()).collect();
        let positions = vec3(self.read_attribute(pos_acc, "POSITION", label, Dimensions::Vec3)?);
        let normals = match prim.get(&gltf::Semantic::Normals) {
            Some(acc) => Some(vec3(self.read_attribute(
                &acc,
                "NORMAL",
                label,
                Dimensions::Vec3,
            )?)),
            None => None,
        };
        let tangents: Option<Vec<Vec4>> = match prim.get(&gltf::Semantic::Tangents) {
            Some(acc) => Some(
                self.read_attribute(&acc, "TANGENT", label, Dimensions::Vec4)?
                    .into_iter()
                    .map(Vec4::from)
                    .collect(),
            ),
            None => None,
        };
        let v = Vertices {
            positions,
            normals,
            tangents,
            ..Vertices::default()
        };
        let n = v.positions.len();
        for (what, len) in [
            ("NORMAL", v.normals.as_ref().map(Vec::len)),
            ("TANGENT", v.tangents.as_ref().map(Vec::len)),
        ] {
            if let Some(len) = len.filter(|&l| l != n) {
                return Err(self.err(format!(
                    "{label}: {what} has {len} elements but POSITION has {n}"
                )));
            }
        }
        Ok(v)
    }

    /// The primitive's texture coordinates (the two TEXCOORD sets the
    /// material's textures use, `uv_sets`) and COLOR_0 (which multiplies the
    /// base colour; vec3: alpha 1), checked finite and of the positions'
    /// count.
    fn read_surface(
        &self,
        prim: &gltf::Primitive<'_>,
        label: &str,
        uv_sets: [u32; 2],
        v: &mut Vertices,
    ) -> Result<()> {
        let uv_names = uv_sets.map(|n| format!("TEXCOORD_{n}"));
        let mut uv_slots = [None, None];
        for (slot, set) in uv_sets.into_iter().enumerate() {
            let Some(acc) = prim.get(&gltf::Semantic::TexCoords(set)) else {
                continue;
            };
            let uv: Vec<Vec2> = self
                .read_attribute(&acc, &uv_names[slot], label, Dimensions::Vec2)?
                .into_iter()
                .map(|t| Vec2::new(t[0], t[1]))
                .collect();
            if let Some(bad) = uv.iter().position(|uv| !uv.is_finite()) {
                return Err(self.err(format!("{label}: {} {bad} is not finite", uv_names[slot])));
            }
            uv_slots[slot] = Some(uv);
        }
        [v.uvs, v.uvs1] = uv_slots;
        v.colors = match prim.get(&gltf::Semantic::Colors(0)) {
            Some(acc) => {
                let dims = acc.dimensions();
                if !matches!(dims, Dimensions::Vec3 | Dimensions::Vec4) {
                    return Err(self.err(format!(
                        "accessor {} (COLOR_0 of {label}) is {dims:?}, expected Vec3 or Vec4",
                        acc.index()
                    )));
                }
                let what = format!("COLOR_0 of {label}");
                Some(
                    self.read_floats(&acc, &what)?
                        .into_iter()
                        .map(|c| {
                            let a = if dims == Dimensions::Vec3 { 1.0 } else { c[3] };
                            Vec4::new(c[0], c[1], c[2], a)
                        })
                        .collect(),
                )
            }
            None => None,
        };
        if let Some(bad) = v.colors.iter().flatten().position(|c| !c.is_finite()) {
            return Err(self.err(format!("{label}: COLOR_0 {bad} is not finite")));
        }
        let n = v.positions.len();
        for (what, len) in [
            (uv_names[0].as_str(), v.uvs.as_ref().map(Vec::len)),
            ("COLOR_0", v.colors.as_ref().map(Vec::len)),
            (uv_names[1].as_str(), v.uvs1.as_ref().map(Vec::len)),
        ] {
            if let Some(len) = len.filter(|&l| l != n) {
                return Err(self.err(format!(
                    "{label}: {what} has {len} elements but POSITION has {n}"
                )));
            }
        }
        Ok(())
    }

    /// Appends the triangles `tris` of placed vertices `v` (the winding
    /// flipped under a mirroring placement; degenerate ones dropped), and
    /// warns when most vertex normals point against the winding.
    fn push_triangles(
        &mut self,
        label: &str,
        tris: &[[u32; 3]],
        v: &Vertices,
        placed: &[Placement],
        material: u32,
    ) {
        let first_new = self.scene.triangles.len();
        // Triangles whose vertex normals point against their winding
        // (glTF: counter-clockwise is the front).
        let mut against = 0usize;
        for &[a, b, c] in tris {
            let flip = placement_at(placed, a as usize).det < 0.0;
            let (b, c) = if flip { (c, b) } else { (b, c) };
            let [a, b, c] = [a as usize, b as usize, c as usize];
            let p = [v.positions[a], v.positions[b], v.positions[c]];
            let mut tri = Triangle::flat(p, material);
            if tri.area() <= 0.0 {
                continue; // degenerate: can never be hit
            }
            if let Some(n) = &v.normals {
                let sn = [n[a], n[b], n[c]];
                if sn.iter().all(|v| v.length_squared() > 0.0) {
                    let face = (p[1] - p[0]).cross(p[2] - p[0]);
                    if (sn[0] + sn[1] + sn[2]).dot(face) < 0.0 {
                        against += 1;
                    }
                    tri.n = sn;
                }
            }
            if let Some(uv) = &v.uvs {
                tri.uv = [uv[a], uv[b], uv[c]];
            }
            if let Some(t) = &v.tangents {
                tri.tangent = [t[a], t[b], t[c]];
            }
            if let Some(uv) = &v.uvs1 {
                tri.uv1 = [uv[a], uv[b], uv[c]];
            }
            if let Some(col) = &v.colors {
                tri.color = [col[a], col[b], col[c]];
            }
            self.scene.triangles.push(tri);
        }
        let made = self.scene.triangles.len() - first_new;
        if made > 0 && 2 * against > made {
            self.warnings.push(format!(
                "{label}: the normals of {against} of its {made} triangles point against their winding (glTF faces are counter-clockwise); where the two disagree, shading falls back to the flat face normal"
            ));
        }
    }

    /// A tangent frame is needed by normal maps (the base's or the coat's)
    /// and by anisotropy's direction: when the primitive brings none, its
    /// triangles from `first_new` get MikkTSpace tangents, as the glTF spec
    /// asks (which needs the first uv slot, TEXCOORD_`uv0`).
    fn complete_tangents(
        &mut self,
        label: &str,
        material: u32,
        first_new: usize,
        v: &Vertices,
        uv0: u32,
    ) {
        let mat = &self.scene.materials[material as usize];
        let needs_tangents = mat.normal_texture.is_some()
            || mat.clearcoat.normal_texture.is_some()
            || mat.anisotropy.strength > 0.0;
        if !needs_tangents || v.tangents.is_some() {
            return;
        }
        if v.uvs.is_some() {
            let mut geometry = MikkGeometry(&mut self.scene.triangles[first_new..]);
            if !mikktspace::generate_tangents(&mut geometry) {
                self.warnings.push(format!(
                    "{label}: MikkTSpace could not generate tangents; its normal maps and anisotropy direction are ignored"
                ));
            }
        } else {
            self.warnings.push(format!(
                "{label}: without TEXCOORD_{uv0} there is no tangent frame: its normal maps are ignored and anisotropy follows an arbitrary direction"
            ));
        }
    }
}

/// One primitive's vertex attributes, all of one count.
#[derive(Default)]
struct Vertices {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    tangents: Option<Vec<Vec4>>,
    uvs: Option<Vec<Vec2>>,
    uvs1: Option<Vec<Vec2>>,
    colors: Option<Vec<Vec4>>,
}

impl Vertices {
    /// Moves the object-space positions, normals and tangents into the
    /// world by `placed` (one placement for all, or one per vertex).
    fn place(&mut self, placed: &[Placement]) {
        for (i, p) in self.positions.iter_mut().enumerate() {
            *p = placement_at(placed, i).point.transform_point3(*p);
        }
        if let Some(n) = self.normals.as_mut() {
            for (i, n) in n.iter_mut().enumerate() {
                *n = (placement_at(placed, i).normal * *n).normalize_or_zero();
            }
        }
        if let Some(t) = self.tangents.as_mut() {
            for (i, t) in t.iter_mut().enumerate() {
                let at = placement_at(placed, i);
                let v = (at.linear * t.truncate()).normalize_or_zero();
                // A mirroring transform flips the bitangent's handedness.
                let w = if t.w < 0.0 { -1.0 } else { 1.0 };
                *t = v.extend(if at.det < 0.0 { -w } else { w });
            }
        }
    }
}

/// Vertex `i`'s placement: the one rigid placement, or its skinned one.
fn placement_at(placed: &[Placement], i: usize) -> &Placement {
    &placed[if placed.len() == 1 { 0 } else { i }]
}

/// A primitive's triangles as MikkTSpace sees them (one face per triangle).
struct MikkGeometry<'a>(&'a mut [Triangle]);

impl mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.0.len()
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.0[face].p[vert].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.0[face].n[vert].to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        // glTF's v runs down the image while its normal maps' +Y points up
        // it: MikkTSpace gets v flipped, so that the bitangent (w) follows
        // the spec's B = cross(N, T) w for an unmirrored layout.
        let uv = self.0[face].uv[vert];
        [uv.x, 1.0 - uv.y]
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.0[face].tangent[vert] = Vec4::from(tangent);
    }
}
