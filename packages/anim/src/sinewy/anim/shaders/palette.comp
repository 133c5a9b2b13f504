#version 430
// Skinning matrices of every character's skinned meshes: palette[e] = world[bone] * bind, with
// (bone row, inverse bind, place row, place matrix) per entry; where the place row is not
// 0xffffffff (a mesh with skin_to_node), palette[e] = world[place row] * place * world[bone] *
// bind. Written as three texels per matrix into the palette image the mixer pass reads (images
// gather much faster than storage buffers on llvmpipe).
layout(local_size_x = 64) in;

layout(std430, binding = 1) readonly buffer Worlds { vec4 worlds[]; };
layout(std430, binding = 3) readonly buffer Binds { vec4 binds[]; };
layout(std430, binding = 4) readonly buffer Entries { uvec4 entries[]; };
layout(rgba32f, binding = 0) writeonly uniform image2D u_palette;

uniform uint u_count;

ivec2 texel(uint i) { return ivec2(i & (IMAGE_WIDTH - 1u), i / IMAGE_WIDTH); }

vec4 compose_row(vec4 a, vec4 b0, vec4 b1, vec4 b2) {
    return a.x * b0 + a.y * b1 + a.z * b2 + vec4(0.0, 0.0, 0.0, a.w);
}

void main() {
    uint e = gl_GlobalInvocationID.x;
    if (e >= u_count) {
        return;
    }
    uvec4 entry = entries[e];
    uint w = 3u * entry.x, b = 3u * entry.y;
    vec4 b0 = binds[b], b1 = binds[b + 1u], b2 = binds[b + 2u];
    vec4 m0 = compose_row(worlds[w], b0, b1, b2);
    vec4 m1 = compose_row(worlds[w + 1u], b0, b1, b2);
    vec4 m2 = compose_row(worlds[w + 2u], b0, b1, b2);
    if (entry.z != 0xffffffffu) {
        uint q = 3u * entry.z, s = 3u * entry.w;
        vec4 s0 = binds[s], s1 = binds[s + 1u], s2 = binds[s + 2u];
        vec4 p0 = compose_row(worlds[q], s0, s1, s2);
        vec4 p1 = compose_row(worlds[q + 1u], s0, s1, s2);
        vec4 p2 = compose_row(worlds[q + 2u], s0, s1, s2);
        vec4 n0 = compose_row(p0, m0, m1, m2), n1 = compose_row(p1, m0, m1, m2);
        m2 = compose_row(p2, m0, m1, m2);
        m0 = n0;
        m1 = n1;
    }
    imageStore(u_palette, texel(3u * e), m0);
    imageStore(u_palette, texel(3u * e + 1u), m1);
    imageStore(u_palette, texel(3u * e + 2u), m2);
}
