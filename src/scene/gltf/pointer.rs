//! KHR_animation_pointer played at a time: channels whose target is a JSON
//! pointer into the document -- material factors and texture transforms,
//! light colour and intensity, camera fields, node visibility, any numeric
//! or boolean property. The JSON pre-pass (json.rs) takes them out of the
//! animations (the `gltf` crate wants a target node); here each pointer
//! channel of the animation being played is sampled at the time asked for
//! (anim::sample: the interpolation node channels use) and its value is
//! written at its pointer, and the document is made again from that JSON,
//! so every property the loader reads has its animated value.

use super::anim::{sample, Interp};
use super::json::PointerChannel;
use serde_json::Value;

/// The prepared document `json` with the value of every pointer channel of
/// animation `animation` at time `t` written in; None when that animation
/// has none. Errors name the channel and its pointer.
pub(super) fn apply(
    json: &[u8],
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    channels: &[PointerChannel],
    animation: usize,
    t: f32,
) -> Result<Option<Vec<u8>>, String> {
    let mine: Vec<&PointerChannel> = channels
        .iter()
        .filter(|c| c.animation == animation)
        .collect();
    if mine.is_empty() {
        return Ok(None);
    }
    let anim = document
        .animations()
        .nth(animation)
        .ok_or_else(|| format!("animations[{animation}] does not exist"))?;
    let mut root: Value = serde_json::from_slice(json).map_err(|e| e.to_string())?;
    for c in mine {
        let what = format!(
            "animations[{}].channels[{}] (pointer {})",
            c.animation, c.channel, c.pointer
        );
        let sampler = anim
            .samplers()
            .nth(c.sampler)
            .ok_or_else(|| format!("{what}: sampler {} does not exist", c.sampler))?;
        let interp = match sampler.interpolation() {
            gltf::animation::Interpolation::Step => Interp::Step,
            gltf::animation::Interpolation::Linear => Interp::Linear,
            gltf::animation::Interpolation::CubicSpline => Interp::CubicSpline,
        };
        let times = floats(&sampler.input(), buffers, &what)?;
        if times.is_empty() || times.windows(2).any(|w| w[1] < w[0]) {
            return Err(format!("{what}: key times must be finite and ascending"));
        }
        let output = sampler.output();
        let values = floats(&output, buffers, &what)?;
        let n = output.dimensions().multiplicity();
        let per_key = if interp == Interp::CubicSpline {
            3 * n
        } else {
            n
        };
        if values.len() != per_key * times.len() {
            return Err(format!(
                "{what}: {} output values for {} keys of {n} components ({interp:?})",
                values.len(),
                times.len()
            ));
        }
        // A node rotation through a pointer is a quaternion like a node channel's.
        let rotation =
            n == 4 && c.pointer.ends_with("/rotation") && c.pointer.starts_with("/nodes/");
        let v = sample(&times, &values, n, interp, t, rotation);
        write(&mut root, &c.pointer, &v).map_err(|e| format!("{what}: {e}"))?;
    }
    serde_json::to_vec(&root)
        .map(Some)
        .map_err(|e| e.to_string())
}

/// The float components of accessor `acc`, every read bounds-checked
/// against its view and buffer (animation outputs through a pointer are
/// floats; integer and sparse ones are refused by name).
fn floats(
    acc: &gltf::Accessor<'_>,
    buffers: &[gltf::buffer::Data],
    what: &str,
) -> Result<Vec<f32>, String> {
    let name = format!("{what}: accessor {}", acc.index());
    if acc.data_type() != gltf::accessor::DataType::F32 || acc.normalized() {
        return Err(format!(
            "{name} is not of floats (the only animation pointer values vkwave plays)"
        ));
    }
    if acc.sparse().is_some() {
        return Err(format!("{name} is sparse (not played through a pointer)"));
    }
    let view = acc
        .view()
        .ok_or_else(|| format!("{name} has no buffer view"))?;
    let n = acc.dimensions().multiplicity();
    let data = buffers
        .get(view.buffer().index())
        .map(|b| &b.0[..])
        .unwrap_or(&[]);
    let stride = view.stride().unwrap_or(4 * n);
    let view_end = view.offset() + view.length();
    // (Checked before anything is allocated: the count is the file's word.)
    let span = acc
        .count()
        .checked_sub(1)
        .and_then(|k| k.checked_mul(stride))
        .and_then(|b| b.checked_add(acc.offset() + 4 * n));
    if span.is_none_or(|b| b > view.length()) {
        return Err(format!(
            "{name}: {} elements of {n} floats do not fit in buffer view {} ({} bytes)",
            acc.count(),
            view.index(),
            view.length()
        ));
    }
    let mut out = Vec::with_capacity(acc.count() * n);
    for i in 0..acc.count() {
        for c in 0..n {
            let at = view.offset() + acc.offset() + i * stride + 4 * c;
            let bytes = data
                .get(at..at + 4)
                .filter(|_| at + 4 <= view_end)
                .ok_or_else(|| format!("{name} reads past its buffer view {}", view.index()))?;
            let x = f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
            if !x.is_finite() {
                return Err(format!("{name} holds a non-finite value"));
            }
            out.push(x);
        }
    }
    Ok(out)
}

/// Writes `v` at JSON pointer `pointer` (RFC 6901): one component as a
/// number (or as a boolean where the document holds one: node visibility),
/// more as an array. Missing object members on the way are made (an
/// animated texture transform the file does not state statically); array
/// elements must exist.
fn write(root: &mut Value, pointer: &str, v: &[f32]) -> Result<(), String> {
    let Some(rest) = pointer.strip_prefix('/') else {
        return Err("a pointer starts with '/'".into());
    };
    let tokens: Vec<String> = rest
        .split('/')
        .map(|t| t.replace("~1", "/").replace("~0", "~"))
        .collect();
    let (last, path) = tokens.split_last().expect("split gives one token at least");
    let mut at = root;
    for tok in path {
        at = match at {
            Value::Object(m) => m
                .entry(tok.clone())
                .or_insert_with(|| Value::Object(Default::default())),
            Value::Array(a) => tok
                .parse::<usize>()
                .ok()
                .and_then(|i| a.get_mut(i))
                .ok_or_else(|| format!("no element '{tok}'"))?,
            _ => return Err(format!("'{tok}' is below a value that is not an object")),
        };
    }
    let value = match at.get(last.as_str()) {
        Some(Value::Bool(_)) => Value::Bool(v[0] != 0.0),
        _ if v.len() == 1 => Value::from(v[0] as f64),
        _ => Value::from(v.iter().map(|&x| x as f64).collect::<Vec<f64>>()),
    };
    match at {
        Value::Object(m) => {
            m.insert(last.clone(), value);
        }
        Value::Array(a) => {
            let slot = last
                .parse::<usize>()
                .ok()
                .and_then(|i| a.get_mut(i))
                .ok_or_else(|| format!("no element '{last}'"))?;
            *slot = value;
        }
        _ => return Err(format!("'{last}' is below a value that is not an object")),
    }
    Ok(())
}
