//! glTF animations played at a time: node translation, rotation and scale
//! channels and morph-target weights, with STEP, LINEAR (quaternion slerp
//! for rotations) and CUBICSPLINE interpolation (glTF 2.0 spec, appendix C).
//! The loader (mod.rs, mesh.rs, skin.rs) builds the scene from the sampled local transforms
//! and weights instead of the file's static ones, so skins (linear blend
//! skinning on the CPU), cameras and lights follow, being nodes too.

use glam::{Mat4, Quat, Vec3};

/// A channel's interpolation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interp {
    Step,
    Linear,
    CubicSpline,
}

/// Samples a keyframed track at time `t`: `times` ascending, `values` with
/// `n` components per key (CUBICSPLINE: in-tangent, value, out-tangent per
/// key, 3 n). Before the first key the first value holds, after the last the
/// last. `rotation`: the values are quaternions (x, y, z, w), slerped along
/// the shorter arc (LINEAR) and normalised (CUBICSPLINE).
pub fn sample(
    times: &[f32],
    values: &[f32],
    n: usize,
    interp: Interp,
    t: f32,
    rotation: bool,
) -> Vec<f32> {
    let per_key = if interp == Interp::CubicSpline {
        3 * n
    } else {
        n
    };
    let value = |k: usize| -> &[f32] {
        let base = k * per_key + if interp == Interp::CubicSpline { n } else { 0 };
        &values[base..base + n]
    };
    let last = times.len() - 1;
    if times.len() == 1 || t <= times[0] {
        return value(0).to_vec();
    }
    if t >= times[last] {
        return value(last).to_vec();
    }
    // The key interval holding t.
    let i = times
        .partition_point(|&x| x <= t)
        .saturating_sub(1)
        .min(last - 1);
    let dt = times[i + 1] - times[i];
    let u = if dt > 0.0 { (t - times[i]) / dt } else { 0.0 };
    match interp {
        Interp::Step => value(i).to_vec(),
        Interp::Linear if rotation => {
            let q0 = Quat::from_slice(value(i));
            let q1 = Quat::from_slice(value(i + 1));
            // glam's slerp takes the shorter arc.
            q0.normalize().slerp(q1.normalize(), u).to_array().to_vec()
        }
        Interp::Linear => value(i)
            .iter()
            .zip(value(i + 1))
            .map(|(a, b)| a + (b - a) * u)
            .collect(),
        Interp::CubicSpline => {
            let (u2, u3) = (u * u, u * u * u);
            let (h00, h10) = (2.0 * u3 - 3.0 * u2 + 1.0, u3 - 2.0 * u2 + u);
            let (h01, h11) = (-2.0 * u3 + 3.0 * u2, u3 - u2);
            let out_tangent = &values[i * per_key + 2 * n..i * per_key + 3 * n];
            let in_tangent = &values[(i + 1) * per_key..(i + 1) * per_key + n];
            let mut v: Vec<f32> = (0..n)
                .map(|c| {
                    h00 * value(i)[c]
                        + h10 * dt * out_tangent[c]
                        + h01 * value(i + 1)[c]
                        + h11 * dt * in_tangent[c]
                })
                .collect();
            if rotation {
                v = Quat::from_slice(&v).normalize().to_array().to_vec();
            }
            v
        }
    }
}

/// The scene's nodes at one time of one animation: local transforms, and
/// morph weights where a channel drives them (None: the file's own).
#[derive(Clone, Debug)]
pub struct AnimatedPose {
    pub locals: Vec<Mat4>,
    pub weights: Vec<Option<Vec<f32>>>,
}

/// The animation `want` names (its index, or its name); None when the file
/// has none and none was asked for.
pub fn pick(document: &gltf::Document, want: Option<&str>) -> Result<Option<usize>, String> {
    let count = document.animations().count();
    match want {
        None => Ok((count > 0).then_some(0)),
        Some(w) => document
            .animations()
            .find(|a| w.parse::<usize>().ok() == Some(a.index()) || a.name() == Some(w))
            .map(|a| Some(a.index()))
            .ok_or_else(|| {
                let list: Vec<String> = document
                    .animations()
                    .map(|a| format!("{} '{}'", a.index(), a.name().unwrap_or("")))
                    .collect();
                format!(
                    "no animation '{w}' (the file has: {})",
                    if list.is_empty() {
                        "none".into()
                    } else {
                        list.join(", ")
                    }
                )
            }),
    }
}

/// The sampler's accessors are of the types the channel's property reads
/// (the spec's table; the crate's readers assert on any other): input
/// SCALAR floats; translation and scale VEC3 floats; rotation VEC4 floats
/// or normalized 8 / 16-bit integers; weights SCALAR, the same types.
fn check_track(
    sampler: &gltf::animation::Sampler<'_>,
    property: gltf::animation::Property,
    what: &str,
) -> Result<(), String> {
    use gltf::accessor::{DataType, Dimensions};
    use gltf::animation::Property;
    let ok = |acc: &gltf::Accessor<'_>, dims: Dimensions, ints: bool| {
        let ty_ok = match acc.data_type() {
            DataType::F32 => !acc.normalized(),
            DataType::I8 | DataType::U8 | DataType::I16 | DataType::U16 => ints && acc.normalized(),
            DataType::U32 => false,
        };
        let sparse_ok = acc.sparse().is_none_or(|s| s.count() > 0);
        acc.dimensions() == dims && ty_ok && sparse_ok
    };
    let input = sampler.input();
    if !ok(&input, Dimensions::Scalar, false) {
        return Err(format!(
            "{what}: its sampler's input, accessor {}, is not of SCALAR floats",
            input.index()
        ));
    }
    let output = sampler.output();
    let (dims, ints, want) = match property {
        Property::Translation | Property::Scale => (Dimensions::Vec3, false, "VEC3 floats"),
        Property::Rotation => (Dimensions::Vec4, true, "VEC4 floats or normalized integers"),
        Property::MorphTargetWeights => (
            Dimensions::Scalar,
            true,
            "SCALAR floats or normalized integers",
        ),
    };
    if !ok(&output, dims, ints) {
        return Err(format!(
            "{what}: its sampler's output, accessor {}, is not of {want}",
            output.index()
        ));
    }
    Ok(())
}

/// Samples animation `index` at time `t` (seconds) over every node.
pub fn evaluate(
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    index: usize,
    t: f32,
) -> Result<AnimatedPose, String> {
    let mut trs: Vec<(Vec3, Quat, Vec3)> = document
        .nodes()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            (Vec3::from(t), Quat::from_array(r), Vec3::from(s))
        })
        .collect();
    let mut weights: Vec<Option<Vec<f32>>> = vec![None; trs.len()];
    let anim = document
        .animations()
        .nth(index)
        .ok_or_else(|| format!("animations[{index}] does not exist"))?;
    for channel in anim.channels() {
        use gltf::animation::util::ReadOutputs;
        let what = format!("animations[{index}].channels[{}]", channel.index());
        let sampler = channel.sampler();
        let interp = match sampler.interpolation() {
            gltf::animation::Interpolation::Step => Interp::Step,
            gltf::animation::Interpolation::Linear => Interp::Linear,
            gltf::animation::Interpolation::CubicSpline => Interp::CubicSpline,
        };
        check_track(&sampler, channel.target().property(), &what)?;
        let reader = channel.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let times: Vec<f32> = reader
            .read_inputs()
            .ok_or_else(|| format!("{what}: its sampler's input cannot be read"))?
            .collect();
        if times.is_empty()
            || times.iter().any(|x| !x.is_finite())
            || times.windows(2).any(|w| w[1] < w[0])
        {
            return Err(format!("{what}: key times must be finite and ascending"));
        }
        let outputs = reader
            .read_outputs()
            .ok_or_else(|| format!("{what}: its sampler's output cannot be read"))?;
        let (values, n, rotation): (Vec<f32>, usize, bool) = match outputs {
            ReadOutputs::Translations(v) => (v.flatten().collect(), 3, false),
            ReadOutputs::Scales(v) => (v.flatten().collect(), 3, false),
            ReadOutputs::Rotations(v) => (v.into_f32().flatten().collect(), 4, true),
            ReadOutputs::MorphTargetWeights(v) => {
                let all: Vec<f32> = v.into_f32().collect();
                let keys = times.len() * if interp == Interp::CubicSpline { 3 } else { 1 };
                let n = all.len() / keys.max(1);
                (all, n, false)
            }
        };
        let per_key = if interp == Interp::CubicSpline {
            3 * n
        } else {
            n
        };
        if n == 0 || values.len() != per_key * times.len() {
            return Err(format!(
                "{what}: {} output values for {} keys of {n} components ({:?})",
                values.len(),
                times.len(),
                interp
            ));
        }
        if values.iter().any(|x| !x.is_finite()) {
            return Err(format!("{what}: its output holds a non-finite value"));
        }
        let v = sample(&times, &values, n, interp, t, rotation);
        let node = channel.target().node().index();
        match channel.target().property() {
            gltf::animation::Property::Translation => trs[node].0 = Vec3::from_slice(&v),
            gltf::animation::Property::Rotation => trs[node].1 = Quat::from_slice(&v).normalize(),
            gltf::animation::Property::Scale => trs[node].2 = Vec3::from_slice(&v),
            gltf::animation::Property::MorphTargetWeights => weights[node] = Some(v),
        }
    }
    Ok(AnimatedPose {
        locals: trs
            .iter()
            .map(|&(t, r, s)| Mat4::from_scale_rotation_translation(s, r, t))
            .collect(),
        weights,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_linear_and_cubic_tracks() {
        let times = [0.0, 1.0, 3.0];
        let v = [0.0, 10.0, 30.0];
        assert_eq!(sample(&times, &v, 1, Interp::Step, 0.9, false), vec![0.0]);
        assert_eq!(sample(&times, &v, 1, Interp::Step, 1.0, false), vec![10.0]);
        assert_eq!(
            sample(&times, &v, 1, Interp::Linear, 2.0, false),
            vec![20.0]
        );
        assert_eq!(
            sample(&times, &v, 1, Interp::Linear, -1.0, false),
            vec![0.0]
        );
        assert_eq!(
            sample(&times, &v, 1, Interp::Linear, 9.0, false),
            vec![30.0]
        );
        // CUBICSPLINE with tangents of a straight line (slope 10/s) is the line.
        let c = [0.0, 0.0, 10.0, 10.0, 10.0, 10.0, 10.0, 30.0, 10.0];
        let x = sample(&times, &c, 1, Interp::CubicSpline, 2.0, false)[0];
        assert!((x - 20.0).abs() < 1e-4, "{x}");
        // ... and with flat tangents it eases: half way is the midpoint, a
        // quarter in is below the line.
        let flat = [0.0, 0.0, 0.0, 0.0, 10.0, 0.0];
        let h = sample(&[0.0, 1.0], &flat, 1, Interp::CubicSpline, 0.5, false)[0];
        let q = sample(&[0.0, 1.0], &flat, 1, Interp::CubicSpline, 0.25, false)[0];
        assert!((h - 5.0).abs() < 1e-5 && q < 2.5 && q > 0.0, "{h} {q}");
    }

    #[test]
    fn rotations_slerp_the_shorter_way() {
        let a = Quat::IDENTITY;
        let b = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        // The same rotation as -b: slerp must still take the short arc.
        let v: Vec<f32> = a
            .to_array()
            .iter()
            .chain((-b).to_array().iter())
            .copied()
            .collect();
        let q = Quat::from_slice(&sample(&[0.0, 1.0], &v, 4, Interp::Linear, 0.5, true));
        let want = Quat::from_rotation_y(std::f32::consts::FRAC_PI_4);
        assert!(q.dot(want).abs() > 0.99999, "{q:?}");
    }
}
