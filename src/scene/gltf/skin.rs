//! Poses: morph target weights and skin joint matrices (the file's or the
//! animation's), linear blend skinning, morph targets.

use super::*;

impl<'a> Loader<'a> {
    /// The pose `node` shows its mesh in: the file's, or the animation's at
    /// the time asked for (morph weights; skin joints follow the animated
    /// globals).
    pub(super) fn pose(
        &self,
        node: &gltf::Node<'_>,
        mesh: &gltf::Mesh<'_>,
        node_name: &str,
    ) -> Result<Pose> {
        let animated = self
            .anim
            .as_ref()
            .and_then(|a| a.weights[node.index()].clone());
        let weights = animated.unwrap_or_else(|| {
            node.weights()
                .or(mesh.weights())
                .map(<[f32]>::to_vec)
                .unwrap_or_default()
        });
        if let Some(i) = weights.iter().position(|w| !w.is_finite()) {
            return Err(self.err(format!("{node_name}: morph weight {i} is not finite")));
        }
        let Some(skin) = node.skin() else {
            return Ok(Pose {
                weights,
                joints: None,
            });
        };
        let what = match skin.name() {
            Some(n) => format!("skin {} '{n}'", skin.index()),
            None => format!("skin {}", skin.index()),
        };
        let inverse_bind = match skin.inverse_bind_matrices() {
            Some(acc) => self.read_mat4s(&acc, &format!("inverseBindMatrices of {what}"))?,
            None => Vec::new(),
        };
        let joints: Vec<gltf::Node<'_>> = skin.joints().collect();
        if !inverse_bind.is_empty() && inverse_bind.len() < joints.len() {
            return Err(self.err(format!(
                "{what} has {} joints but {} inverse bind matrices",
                joints.len(),
                inverse_bind.len()
            )));
        }
        let joints = joints
            .iter()
            .enumerate()
            .map(|(k, j)| {
                let g = self.globals[j.index()];
                if !g.is_finite() {
                    return Err(self.err(format!(
                        "{what}: joint {k} (node {}) has a non-finite transform",
                        j.index()
                    )));
                }
                Ok(g * inverse_bind.get(k).copied().unwrap_or(Mat4::IDENTITY))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Pose {
            weights,
            joints: Some(joints),
        })
    }

    /// Linear blend skinning matrices, one per vertex: the joint matrices
    /// weighted by JOINTS_n / WEIGHTS_n (every set the primitive has), the
    /// weights normalised to sum 1. None when the primitive has no JOINTS_0
    /// and WEIGHTS_0. A vertex with no weight keeps the node's transform.
    pub(super) fn skin_matrices(
        &self,
        prim: &gltf::Primitive<'_>,
        joints: &[Mat4],
        count: usize,
        fallback: Mat4,
        label: &str,
    ) -> Result<Option<Vec<Mat4>>> {
        let mut out = vec![Mat4::ZERO; count];
        let mut total = vec![0.0f32; count];
        let mut sets = 0;
        while let (Some(ja), Some(wa)) = (
            prim.get(&gltf::Semantic::Joints(sets)),
            prim.get(&gltf::Semantic::Weights(sets)),
        ) {
            let j = self.read_floats(&ja, &format!("JOINTS_{sets} of {label}"))?;
            let w = self.read_floats(&wa, &format!("WEIGHTS_{sets} of {label}"))?;
            for (what, len) in [("JOINTS", j.len()), ("WEIGHTS", w.len())] {
                if len != count {
                    return Err(self.err(format!(
                        "{label}: {what}_{sets} has {len} elements but POSITION has {count}"
                    )));
                }
            }
            for v in 0..count {
                for k in 0..4 {
                    let wt = w[v][k];
                    if wt == 0.0 {
                        continue;
                    }
                    if !wt.is_finite() || wt < 0.0 {
                        return Err(
                            self.err(format!("{label}: WEIGHTS_{sets} of vertex {v} is {wt}"))
                        );
                    }
                    let ji = j[v][k] as usize;
                    let m = joints.get(ji).ok_or_else(|| {
                        self.err(format!(
                            "{label}: JOINTS_{sets} of vertex {v} names joint {ji}, but the skin has {}",
                            joints.len()
                        ))
                    })?;
                    out[v] += *m * wt;
                    total[v] += wt;
                }
            }
            sets += 1;
        }
        if sets == 0 {
            return Ok(None);
        }
        for (m, t) in out.iter_mut().zip(total) {
            *m = if t > 0.0 { *m * (1.0 / t) } else { fallback };
        }
        Ok(Some(out))
    }

    /// Adds the primitive's morph targets, each times its weight, to the
    /// object-space positions, normals and tangents (xyz).
    pub(super) fn morph(
        &self,
        prim: &gltf::Primitive<'_>,
        weights: &[f32],
        label: &str,
        positions: &mut [Vec3],
        mut normals: Option<&mut Vec<Vec3>>,
        mut tangents: Option<&mut Vec<Vec4>>,
    ) -> Result<()> {
        let count = positions.len();
        for (i, target) in prim.morph_targets().enumerate() {
            let w = weights.get(i).copied().unwrap_or(0.0);
            if w == 0.0 {
                continue;
            }
            let deltas =
                |acc: Option<gltf::Accessor<'_>>, what: &str| -> Result<Option<Vec<Vec3>>> {
                    let Some(acc) = acc else { return Ok(None) };
                    let what = format!("morph target {i} {what} of {label}");
                    if acc.dimensions() != Dimensions::Vec3 {
                        return Err(self.err(format!(
                            "accessor {} ({what}) is {:?}, expected Vec3",
                            acc.index(),
                            acc.dimensions()
                        )));
                    }
                    let d = self.read_floats(&acc, &what)?;
                    if d.len() != count {
                        return Err(self.err(format!(
                            "{what} has {} elements but POSITION has {count}",
                            d.len()
                        )));
                    }
                    Ok(Some(
                        d.into_iter().map(|v| Vec3::new(v[0], v[1], v[2])).collect(),
                    ))
                };
            if let Some(d) = deltas(target.positions(), "POSITION")? {
                for (p, d) in positions.iter_mut().zip(d) {
                    *p += w * d;
                }
            }
            if let (Some(n), Some(d)) =
                (normals.as_deref_mut(), deltas(target.normals(), "NORMAL")?)
            {
                for (n, d) in n.iter_mut().zip(d) {
                    *n += w * d;
                }
            }
            if let (Some(t), Some(d)) = (
                tangents.as_deref_mut(),
                deltas(target.tangents(), "TANGENT")?,
            ) {
                for (t, d) in t.iter_mut().zip(d) {
                    *t += (w * d).extend(0.0);
                }
            }
        }
        Ok(())
    }
}
