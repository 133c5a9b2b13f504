#version 430
// World pass, one dispatch per depth level of every character at once: for each entry of the
// level (row, parent row), world[row] = world[parent] * local[row] (roots: world = local).
// Matrices are affine 3x4, three vec4 rows each; the entries are the parent-index table,
// sorted by level (the seed's "magic table").
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Locals { vec4 locals[]; };
layout(std430, binding = 1) buffer Worlds { vec4 worlds[]; };
layout(std430, binding = 2) readonly buffer Levels { uvec2 entries[]; };  // row, parent or ~0

uniform uint u_first;  // this level's first entry
uniform uint u_count;  // its entries

vec4 compose_row(vec4 a, vec4 b0, vec4 b1, vec4 b2) {  // row of A * B, both affine 3x4
    return a.x * b0 + a.y * b1 + a.z * b2 + vec4(0.0, 0.0, 0.0, a.w);
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= u_count) {
        return;
    }
    uvec2 entry = entries[u_first + i];
    uint row = 3u * entry.x;
    vec4 l0 = locals[row], l1 = locals[row + 1u], l2 = locals[row + 2u];
    if (entry.y == 0xffffffffu) {
        worlds[row] = l0;
        worlds[row + 1u] = l1;
        worlds[row + 2u] = l2;
        return;
    }
    uint parent = 3u * entry.y;
    worlds[row] = compose_row(worlds[parent], l0, l1, l2);
    worlds[row + 1u] = compose_row(worlds[parent + 1u], l0, l1, l2);
    worlds[row + 2u] = compose_row(worlds[parent + 2u], l0, l1, l2);
}
