#version 430
// Material colour times texture, lit by one directional light plus ambient.
in vec3 v_normal;
in vec2 v_uv;

uniform vec4 u_color;
uniform sampler2D u_texture;
uniform vec3 u_light_direction;  // the direction the light travels, world space, normalised
uniform vec3 u_light_color;
uniform vec3 u_ambient;

out vec4 f_color;

void main() {
    vec4 base = texture(u_texture, v_uv) * u_color;
    float lambert = max(dot(normalize(v_normal), -u_light_direction), 0.0);
    f_color = vec4(base.rgb * (u_ambient + u_light_color * lambert), base.a);
}
