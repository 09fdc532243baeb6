// Descriptor set 0, shared by every entry shader (src/render/bindings.rs: Binding).
#ifndef VKWAVE_BINDINGS_GLSL
#define VKWAVE_BINDINGS_GLSL
#include "types.glsl"

layout(set = 0, binding = 0, std140) uniform FrameBlock { GpuFrame frame; };
layout(set = 0, binding = 1, std430) readonly buffer NodeBuf { GpuBvhNode nodes[]; };
layout(set = 0, binding = 2, std430) readonly buffer PrimRefBuf { uint prim_refs[]; };
layout(set = 0, binding = 3, std430) readonly buffer TriangleBuf { GpuTriangle triangles[]; };
layout(set = 0, binding = 4, std430) readonly buffer TriNormalBuf { GpuTriNormals tri_normals[]; };
layout(set = 0, binding = 5, std430) readonly buffer SphereBuf { GpuSphere spheres[]; };
layout(set = 0, binding = 6, std430) readonly buffer MaterialBuf { GpuMaterial materials[]; };
layout(set = 0, binding = 7, std430) readonly buffer LightBuf { GpuLight lights[]; };
layout(set = 0, binding = 8, std430) readonly buffer EmitterBuf { GpuEmitter emitters[]; };
layout(set = 0, binding = 9, std430) buffer AccumBuf { vec4 accum[]; };
layout(set = 0, binding = 10, std430) buffer StatsBuf { uint stats[]; };
layout(set = 0, binding = 11, std430) readonly buffer RayBuf { GpuRay rays[]; };
layout(set = 0, binding = 12, std430) buffer HitBuf { GpuHit hits[]; };
layout(set = 0, binding = 13, std430) buffer HitRecordBuf { GpuHitRecord hit_records[]; };

layout(push_constant) uniform PushBlock { GpuPush pc; };

#endif
