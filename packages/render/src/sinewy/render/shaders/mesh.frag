#version 430
// A material lit by one directional light plus ambient: base colour times texture, emissive
// added, metallic and roughness. A fully rough (1) non-metal is Lambert; a smoother surface adds
// a normalised Blinn-Phong highlight (exponent 2^(11 (1 - roughness)), scaled by 1 - roughness)
// reflecting 0.04 of the light for a non-metal and the base colour for a metal, whose diffuse
// part goes (it keeps the ambient, tinted by its colour).
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_world;

uniform vec4 u_color;
uniform sampler2D u_texture;
uniform vec3 u_emissive;
uniform float u_metallic;
uniform float u_roughness;
uniform vec4 u_eye;  // the camera's position (w = 1), or the direction towards it (w = 0)
uniform vec3 u_light_direction;  // the direction the light travels, world space, normalised
uniform vec3 u_light_color;
uniform vec3 u_ambient;

out vec4 f_color;

void main() {
    vec4 base = texture(u_texture, v_uv) * u_color;
    vec3 n = normalize(v_normal);
    vec3 l = -u_light_direction;
    float lambert = max(dot(n, l), 0.0);
    vec3 color = base.rgb * (u_ambient + u_light_color * lambert * (1.0 - u_metallic));
    float gloss = 1.0 - u_roughness;
    if (gloss > 0.0 && lambert > 0.0) {
        vec3 v = normalize(u_eye.w > 0.5 ? u_eye.xyz - v_world : u_eye.xyz);
        vec3 h = normalize(l + v);
        float shininess = exp2(11.0 * gloss);
        vec3 reflectance = mix(vec3(0.04), base.rgb, u_metallic);
        color += reflectance * u_light_color * lambert * gloss * (shininess + 8.0) / 8.0
            * pow(max(dot(n, h), 0.0), shininess);
    }
    f_color = vec4(color + u_emissive, base.a);
}
