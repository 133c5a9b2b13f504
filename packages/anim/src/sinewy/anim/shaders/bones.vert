#version 430
// Bone overlay: one line per bone, from its parent's origin to its own (world space).
in vec3 in_position;
uniform mat4 u_view_proj;

void main() {
    gl_Position = u_view_proj * vec4(in_position, 1.0);
}
