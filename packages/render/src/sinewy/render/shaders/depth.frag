#version 430
// The shadow pass: depth only; a masked material drops the fragments its alpha cuts away.
in vec2 v_uv;

uniform vec4 u_base_color;
uniform sampler2D u_base_color_texture;
uniform float u_alpha_cutoff;  // < 0: no mask

void main() {
    if (u_alpha_cutoff >= 0.0
            && u_base_color.a * texture(u_base_color_texture, v_uv).a < u_alpha_cutoff) {
        discard;
    }
}
