#version 430
// World pass, one dispatch for every character: a work group takes up to 16 characters of one
// hierarchy and walks its depth levels in order, its invocations spread densely over the
// level's nodes of all its characters, with a work-group barrier between levels (not a dispatch
// and a device-wide memory barrier per level): world[row] = world[parent] * local[row] (roots:
// world = local). Matrices are affine 3x4, three vec4 rows each. A group's table: its first
// character's first row, where the hierarchy's parents (local indices, ~0 for roots) and level
// bounds (start, end pairs) are in the tree, and its characters << 16 | the levels.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Locals { vec4 locals[]; };
layout(std430, binding = 1) coherent buffer Worlds { vec4 worlds[]; };
layout(std430, binding = 2) readonly buffer Groups { uvec4 groups[]; };
layout(std430, binding = 3) readonly buffer Tree { uint tree[]; };

uniform uint u_group_offset;  // the first work group of this dispatch

vec4 compose_row(vec4 a, vec4 b0, vec4 b1, vec4 b2) {  // row of A * B, both affine 3x4
    return a.x * b0 + a.y * b1 + a.z * b2 + vec4(0.0, 0.0, 0.0, a.w);
}

void main() {
    uvec4 group = groups[u_group_offset + gl_WorkGroupID.x];
    uint base = group.x, parents = group.y, bounds = group.z;
    uint characters = group.w >> 16u, levels = group.w & 0xffffu;
    uint nodes = tree[bounds + 2u * levels - 1u];  // the last level's end
    for (uint level = 0u; level < levels; ++level) {  // uniform in the work group
        uint start = tree[bounds + 2u * level], width = tree[bounds + 2u * level + 1u] - start;
        for (uint e = gl_LocalInvocationID.x; e < width * characters; e += gl_WorkGroupSize.x) {
            uint character = e / width, node = start + e - character * width;
            uint first = base + character * nodes, row = 3u * (first + node);
            vec4 l0 = locals[row], l1 = locals[row + 1u], l2 = locals[row + 2u];
            uint parent = tree[parents + node];
            if (parent == 0xffffffffu) {
                worlds[row] = l0;
                worlds[row + 1u] = l1;
                worlds[row + 2u] = l2;
            } else {
                uint p = 3u * (first + parent);
                worlds[row] = compose_row(worlds[p], l0, l1, l2);
                worlds[row + 1u] = compose_row(worlds[p + 1u], l0, l1, l2);
                worlds[row + 2u] = compose_row(worlds[p + 2u], l0, l1, l2);
            }
        }
        memoryBarrierBuffer();
        barrier();
    }
}
