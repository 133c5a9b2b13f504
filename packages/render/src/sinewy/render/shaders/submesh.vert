#version 430
// Lit submesh of an asset: vertices are (position, u), (normal, v); in_instance (an instanced
// attribute offset by each indirect command's base instance) picks the model matrix.
layout(std430, binding = 1) readonly buffer Models {
    mat4 models[];
};

in vec4 in_position_u;
in vec4 in_normal_v;
in uint in_instance;

uniform mat4 u_view_proj;

out vec3 v_normal;
out vec2 v_uv;

void main() {
    mat4 model = models[in_instance];
    v_normal = transpose(inverse(mat3(model))) * in_normal_v.xyz;
    v_uv = vec2(in_position_u.w, in_normal_v.w);
    gl_Position = u_view_proj * (model * vec4(in_position_u.xyz, 1.0));
}
