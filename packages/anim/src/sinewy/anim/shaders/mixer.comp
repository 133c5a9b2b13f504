#version 430
// Mixer pass: linear blend skinning of positions and normals for the vertices of one influence
// class (INFLUENCES: 1, 2, up to 4 or up to 8 bones, heaviest first; a mesh's stream holds its
// vertices sorted by class, so a pass reads only what its class needs). Each work group skins up
// to 64 vertices of one character's mesh, as its chunk says: (first stream texel, first palette
// matrix, first output vertex, vertex count). A vertex is TEXELS texels of the stream image:
// (position xyz, u), (v, octahedral normal as snorm16 x2, joints 0 1, then weights 0 1 for two
// influences or joints 2 3), then for 4 and 8: (weights 0 1, weights 2 3, joints 4 5, joints 6 7)
// and (weights 4 5, weights 6 7, -, -); joints u16 and weights unorm16 pairs. The output,
// (position, u) and (normal, v) per vertex, is the vertex buffer the renderer draws.
// With MORPHS (a blend-shaped mesh) the rest position and normal first get the mesh's blend
// shape deltas: per chunk (first vertex of the chunk in the morph tables, first shape weight of
// the character's mesh); per vertex its deltas morph_starts[v]..morph_starts[v + 1] of
// morph_deltas, two vec4 each: (position delta, shape index), (normal delta, -); each
// scaled by its shape's effective weight of this frame.
layout(local_size_x = 64) in;

layout(rgba32f, binding = 0) readonly uniform image2D u_palette;
layout(rgba32ui, binding = 1) readonly uniform uimage2D u_stream;
layout(rgba32ui, binding = 2) readonly uniform uimage2D u_chunks;
layout(std430, binding = 5) writeonly buffer Skinned { vec4 skinned[]; };

#if MORPHS
layout(std430, binding = 0) readonly buffer MorphStarts { uint morph_starts[]; };
layout(std430, binding = 1) readonly buffer MorphDeltas { vec4 morph_deltas[]; };
layout(std430, binding = 2) readonly buffer MorphWeights { float morph_weights[]; };
layout(std430, binding = 3) readonly buffer MorphChunks { uvec2 morph_chunks[]; };
#endif

uniform uint u_chunk_offset;

ivec2 texel(uint i) { return ivec2(i & (IMAGE_WIDTH - 1u), i / IMAGE_WIDTH); }

vec3 octahedral(uint bits) {
    vec2 o = unpackSnorm2x16(bits);
    vec3 n = vec3(o, 1.0 - abs(o.x) - abs(o.y));
    if (n.z < 0.0) {
        n.xy = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    }
    return normalize(n);
}

vec4 r0, r1, r2;  // the blended matrix rows

void add(uint palette, uint joint, float weight) {
    uint at = 3u * (palette + joint);
    r0 += weight * imageLoad(u_palette, texel(at));
    r1 += weight * imageLoad(u_palette, texel(at + 1u));
    r2 += weight * imageLoad(u_palette, texel(at + 2u));
}

void add_pair(uint palette, uint joints, vec2 weights) {
    add(palette, joints & 0xffffu, weights.x);
    add(palette, joints >> 16, weights.y);
}

void main() {
    uvec4 chunk = imageLoad(u_chunks, texel(u_chunk_offset + gl_WorkGroupID.x));
    uint lane = gl_LocalInvocationID.x;
    if (lane >= chunk.w) {
        return;
    }
    uint t = chunk.x + lane * uint(TEXELS);
    uvec4 a = imageLoad(u_stream, texel(t));
    uvec4 b = imageLoad(u_stream, texel(t + 1u));
    r0 = vec4(0.0);
    r1 = vec4(0.0);
    r2 = vec4(0.0);
#if INFLUENCES == 1
    add(chunk.y, b.z & 0xffffu, 1.0);
#elif INFLUENCES == 2
    add_pair(chunk.y, b.z, unpackUnorm2x16(b.w));
#else
    uvec4 c = imageLoad(u_stream, texel(t + 2u));
    add_pair(chunk.y, b.z, unpackUnorm2x16(c.x));
    add_pair(chunk.y, b.w, unpackUnorm2x16(c.y));
#if INFLUENCES == 8
    uvec4 d = imageLoad(u_stream, texel(t + 3u));
    add_pair(chunk.y, c.z, unpackUnorm2x16(d.x));
    add_pair(chunk.y, c.w, unpackUnorm2x16(d.y));
#endif
#endif
    vec4 p = vec4(uintBitsToFloat(a.xyz), 1.0);
    vec3 n = octahedral(b.y);
#if MORPHS
    uvec2 morph = morph_chunks[u_chunk_offset + gl_WorkGroupID.x];
    uint v = morph.x + lane;
    for (uint e = morph_starts[v]; e < morph_starts[v + 1u]; ++e) {
        vec4 delta = morph_deltas[2u * e];
        float weight = morph_weights[morph.y + uint(delta.w)];
        p.xyz += weight * delta.xyz;
        n += weight * morph_deltas[2u * e + 1u].xyz;
    }
#endif
    vec3 skinned_n = vec3(dot(r0.xyz, n), dot(r1.xyz, n), dot(r2.xyz, n));
    uint o = 2u * (chunk.z + lane);
    skinned[o] = vec4(dot(r0, p), dot(r1, p), dot(r2, p), uintBitsToFloat(a.w));
    skinned[o + 1u] = vec4(normalize(skinned_n), uintBitsToFloat(b.x));
}
