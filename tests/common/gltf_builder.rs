//! A small glTF writer for tests: one buffer of parts (each a buffer view
//! and an accessor), a document around them, and files on disk.

#![allow(dead_code)]

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use vkwave::scene::Scene;

/// Little-endian bytes of f32s / u32s.
pub fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
pub fn u32s(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// One buffer made of `parts`, each becoming a buffer view and an accessor.
pub struct Parts {
    pub bin: Vec<u8>,
    pub views: Vec<Value>,
    pub accessors: Vec<Value>,
}

impl Parts {
    pub fn new() -> Parts {
        Parts {
            bin: Vec::new(),
            views: Vec::new(),
            accessors: Vec::new(),
        }
    }
    /// Adds a part; returns the accessor index.
    pub fn add(&mut self, bytes: &[u8], component: u32, ty: &str, count: usize) -> usize {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.views
            .push(json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()}));
        self.bin.extend_from_slice(bytes);
        self.accessors.push(json!({"bufferView": self.views.len() - 1, "componentType": component, "type": ty, "count": count}));
        self.accessors.len() - 1
    }
    pub fn vec3(&mut self, v: &[[f32; 3]]) -> usize {
        let flat: Vec<f32> = v.iter().flatten().copied().collect();
        let i = self.add(&f32s(&flat), 5126, "VEC3", v.len());
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in v {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        self.accessors[i]["min"] = json!(lo);
        self.accessors[i]["max"] = json!(hi);
        i
    }
    pub fn indices(&mut self, v: &[u32]) -> usize {
        self.add(&u32s(v), 5125, "SCALAR", v.len())
    }
}

pub fn doc(parts: &Parts, meshes: Value, nodes: Value, extra: Value) -> Value {
    let mut d = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": nodes,
        "meshes": meshes,
        "buffers": [{"byteLength": parts.bin.len(), "uri": "data.bin"}],
        "bufferViews": parts.views,
        "accessors": parts.accessors,
    });
    if let Value::Object(m) = extra {
        for (k, v) in m {
            d[k] = v;
        }
    }
    d
}

pub fn write(dir: &Path, name: &str, d: &Value, bin: &[u8]) -> PathBuf {
    std::fs::write(dir.join("data.bin"), bin).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_vec_pretty(d).unwrap()).unwrap();
    p
}

impl Parts {
    /// A VEC2 or VEC4 float accessor.
    pub fn floats(&mut self, v: &[f32], ty: &str, per: usize) -> usize {
        self.add(&f32s(v), 5126, ty, v.len() / per)
    }
}

/// A PNG of `width` x `height` RGBA8 pixels as a data URI.
pub fn png_data_uri(width: u32, height: u32, rgba: &[u8]) -> String {
    use base64::Engine as _;
    let png = png_bytes(width, height, rgba);
    format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&png)
    )
}

/// A .glb file: header, JSON chunk, BIN chunk (each padded to 4 bytes).
pub fn glb(d: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json_bytes = serde_json::to_vec(d).unwrap();
    while json_bytes.len() % 4 != 0 {
        json_bytes.push(b' ');
    }
    let mut bin = bin.to_vec();
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// PNG bytes of `width` x `height` RGBA8 pixels.
pub fn png_bytes(width: u32, height: u32, rgba: &[u8]) -> Vec<u8> {
    let img = image::RgbaImage::from_raw(width, height, rgba.to_vec()).unwrap();
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    png
}

/// A Draco mesh (encoded with draco-core, as Blender and glTF-Transform
/// write KHR_draco_mesh_compression): float positions, with texture
/// coordinates when `uvs` is given, over `indices`. Returns the stream and
/// the Draco ids of POSITION and TEXCOORD_0.
pub fn draco_mesh(
    positions: &[[f32; 3]],
    uvs: Option<&[[f32; 2]]>,
    indices: &[u32],
) -> (Vec<u8>, u32, Option<u32>) {
    use draco_core::{
        DataType, EncoderBuffer, EncoderOptions, GeometryAttributeType, Mesh, MeshEncoder,
        PointAttribute,
    };
    let mut mesh = Mesh::new();
    mesh.set_num_points(positions.len());
    let mut add = |ty: GeometryAttributeType, n: u8, values: &[f32]| -> u32 {
        let mut att = PointAttribute::new();
        att.init(ty, n, DataType::Float32, false, values.len() / n as usize);
        att.buffer_mut().write(0, &f32s(values));
        mesh.add_attribute(att) as u32
    };
    let flat: Vec<f32> = positions.iter().flatten().copied().collect();
    let pos = add(GeometryAttributeType::Position, 3, &flat);
    let uv = uvs.map(|uvs| {
        let flat: Vec<f32> = uvs.iter().flatten().copied().collect();
        add(GeometryAttributeType::TexCoord, 2, &flat)
    });
    mesh.set_num_faces(indices.len() / 3);
    mesh.set_faces_from_flat_indices(indices);
    let mut encoder = MeshEncoder::new();
    encoder.set_mesh(mesh);
    let mut out = EncoderBuffer::new();
    encoder
        .encode(&EncoderOptions::new(), &mut out)
        .expect("draco-core encodes the test mesh");
    (out.data().to_vec(), pos, uv)
}

/// The unit quad in the z = 0 plane.
pub const QUAD: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];

/// Writes `d` and loads it, failing the test unless it is refused; the error.
pub fn load_err(dir: &Path, name: &str, d: &Value, bin: &[u8]) -> String {
    let path = write(dir, name, d, bin);
    Scene::load(path.to_str().unwrap())
        .expect_err("must be refused")
        .to_string()
}

/// A one-quad document (positions and indices) with `extra` top-level keys.
pub fn quad_doc(p: &mut Parts, extra: Value) -> Value {
    let pos = p.vec3(&QUAD);
    let idx = p.indices(&[0, 1, 2, 0, 2, 3]);
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}]);
    doc(p, meshes, json!([{"mesh": 0}]), extra)
}

/// Writes `d` and loads it, failing the test unless it loads.
pub fn load_ok(dir: &Path, name: &str, d: &Value, bin: &[u8]) -> Scene {
    let path = write(dir, name, d, bin);
    Scene::load(path.to_str().unwrap()).expect("a valid file loads")
}
