#version 430
// Lit submesh of an asset: vertices are (position, u), (normal, v); the model matrix is an
// instanced attribute (each indirect command's base instance picks its row).
in vec4 in_position_u;
in vec4 in_normal_v;
in mat4 in_model;

uniform mat4 u_view_proj;

out vec3 v_normal;
out vec2 v_uv;
out vec3 v_world;

void main() {
    v_normal = transpose(inverse(mat3(in_model))) * in_normal_v.xyz;
    v_uv = vec2(in_position_u.w, in_normal_v.w);
    vec4 world = in_model * vec4(in_position_u.xyz, 1.0);
    v_world = world.xyz;
    gl_Position = u_view_proj * world;
}
