#version 430
// Lit mesh, drawn instanced: model matrices in a storage buffer, indexed by u_base + instance.
layout(std430, binding = 1) readonly buffer Models {
    mat4 models[];
};

in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;

uniform mat4 u_view_proj;
uniform int u_base;

out vec3 v_normal;
out vec2 v_uv;
out vec3 v_world;

void main() {
    mat4 model = models[u_base + gl_InstanceID];
    v_normal = transpose(inverse(mat3(model))) * in_normal;
    v_uv = in_uv;
    vec4 world = model * vec4(in_position, 1.0);
    v_world = world.xyz;
    gl_Position = u_view_proj * world;
}
