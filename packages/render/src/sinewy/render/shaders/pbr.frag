#version 430
// glTF 2.0 metallic-roughness BRDF (specification Appendix B, as Khronos's glTF-Sample-Viewer):
// Lambert diffuse plus GGX specular with the height-correlated Smith visibility and Schlick's
// Fresnel, under the Lighting block's lights (radiance in physical units), a hemisphere sky,
// emissive and fog; then exposure, tone mapping and sRGB encoding (the framebuffer is RGBA8).
// Without tangents in the vertex stream, the tangent frame comes from the screen-space
// derivatives of position and uv (as the Sample Viewer does for meshes without tangents).
const int MAX_LIGHTS = 8;
const int MAX_SHADOW_LAYERS = 8;
const float PI = 3.14159265358979;

layout(std140, binding = 0) uniform Lighting {
    vec4 u_sky;          // rgb: radiance from straight up (linear), w unused
    vec4 u_ground;       // rgb: radiance from straight down
    vec4 u_fog;          // rgb: fog colour (linear), w: density per world unit (0: none)
    vec4 u_output;       // x exposure, y tone mapping (0 none, 1 Khronos PBR Neutral, 2 ACES),
                         // z the number of lights, w shadow taps (1 or 4)
    vec4 u_light_color[MAX_LIGHTS];      // rgb colour x intensity (lux or candela), w kind
    vec4 u_light_position[MAX_LIGHTS];   // xyz position, w range (0: unlimited)
    vec4 u_light_direction[MAX_LIGHTS];  // xyz the unit direction the light travels
    vec4 u_light_cone[MAX_LIGHTS];       // x cos(outer angle), y 1 / (cos inner - cos outer)
    vec4 u_light_shadow[MAX_LIGHTS];     // x first shadow layer (-1: none), y its layers
    mat4 u_shadow_matrix[MAX_SHADOW_LAYERS];  // world -> atlas uv, depth (after dividing by w)
    vec4 u_shadow_tile[MAX_SHADOW_LAYERS];    // the layer's tile in the atlas (uv min, max)
    vec4 u_shadow_bias[MAX_SHADOW_LAYERS];    // normal offset: x constant, y per unit distance
};
uniform sampler2DShadow u_shadow_atlas;

in vec3 v_normal;
in vec2 v_uv;
in vec3 v_world;

uniform vec4 u_base_color;
uniform float u_metallic;
uniform float u_roughness;
uniform vec3 u_emissive;
uniform float u_normal_scale;
uniform float u_occlusion_strength;
uniform float u_alpha_cutoff;  // < 0: no mask
uniform bool u_double_sided;
uniform sampler2D u_base_color_texture;
uniform sampler2D u_metallic_roughness_texture;
uniform sampler2D u_normal_texture;
uniform sampler2D u_occlusion_texture;
uniform sampler2D u_emissive_texture;
uniform int u_texture_mask;  // which textures the material has: bit k for TEXTURE_UNITS' k
uniform mat3x2 u_uv_transforms[5];  // each texture's uv' = M (u, v, 1), KHR_texture_transform
uniform vec4 u_eye;  // the camera's position (w = 1), or the direction towards it (w = 0)

out vec4 f_color;

vec3 srgb_decode(vec3 c) {
    return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), c));
}

vec3 srgb_encode(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}

vec3 pbr_neutral(vec3 color) {  // Khronos PBR Neutral tone mapper
    const float start = 0.8 - 0.04;
    const float desaturation = 0.15;
    float x = min(color.r, min(color.g, color.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    color -= offset;
    float peak = max(color.r, max(color.g, color.b));
    if (peak < start) return color;
    const float d = 1.0 - start;
    float new_peak = 1.0 - d * d / (peak + d - start);
    color *= new_peak / peak;
    float g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return mix(color, vec3(new_peak), g);
}

vec3 aces(vec3 color) {  // ACES fitted by Stephen Hill (as the glTF-Sample-Viewer)
    const mat3 to_rrt = mat3(0.59719, 0.07600, 0.02840, 0.35458, 0.90834, 0.13383,
                             0.04823, 0.01566, 0.83777);
    const mat3 from_odt = mat3(1.60475, -0.10208, -0.00327, -0.53108, 1.10813, -0.07276,
                               -0.07367, -0.00605, 1.07602);
    vec3 v = to_rrt * color;
    v = (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081);
    return from_odt * v;
}

// The light reaching p from light i (0..1): the first of its layers whose tile holds p,
// one 2x2 hardware comparison, or four half a texel apart (a 3x3 texel tent); 1 outside every
// layer.
float shadow(int i, vec3 p, vec3 ng) {
    int first = int(u_light_shadow[i].x);
    if (first < 0) return 1.0;
    float distance = length(u_light_position[i].xyz - p);
    for (int k = first; k < first + int(u_light_shadow[i].y); ++k) {
        vec3 offset = ng * (u_shadow_bias[k].x + u_shadow_bias[k].y * distance);
        vec4 q = u_shadow_matrix[k] * vec4(p + offset, 1.0);
        vec3 s = q.xyz / q.w;
        vec4 tile = u_shadow_tile[k];
        if (any(lessThan(s.xy, tile.xy)) || any(greaterThan(s.xy, tile.zw)) || s.z > 1.0)
            continue;
        if (u_output.w < 1.5) return texture(u_shadow_atlas, s);
        vec2 texel = 0.5 / vec2(textureSize(u_shadow_atlas, 0));
        return 0.25 * (texture(u_shadow_atlas, vec3(s.xy + vec2(-texel.x, -texel.y), s.z))
                     + texture(u_shadow_atlas, vec3(s.xy + vec2(texel.x, -texel.y), s.z))
                     + texture(u_shadow_atlas, vec3(s.xy + vec2(-texel.x, texel.y), s.z))
                     + texture(u_shadow_atlas, vec3(s.xy + vec2(texel.x, texel.y), s.z)));
    }
    return 1.0;
}

vec3 sky(vec3 direction) {
    return mix(u_ground.rgb, u_sky.rgb, 0.5 + 0.5 * direction.y);
}

void main() {
    vec4 base = u_base_color;
    if ((u_texture_mask & 1) != 0) {
        vec4 texel = texture(u_base_color_texture, u_uv_transforms[0] * vec3(v_uv, 1.0));
        base *= vec4(srgb_decode(texel.rgb), texel.a);
    }
    if (base.a < u_alpha_cutoff) discard;
    float metallic = u_metallic, roughness = u_roughness;
    if ((u_texture_mask & 2) != 0) {
        vec4 mr = texture(u_metallic_roughness_texture, u_uv_transforms[1] * vec3(v_uv, 1.0));
        metallic = clamp(metallic * mr.b, 0.0, 1.0);
        roughness = clamp(roughness * mr.g, 0.0, 1.0);
    }
    float alpha = roughness * roughness;  // the GGX alpha of the perceptual roughness
    float a2 = max(alpha * alpha, 1e-7);

    vec3 v = normalize(u_eye.w > 0.5 ? u_eye.xyz - v_world : u_eye.xyz);
    vec3 ng = normalize(v_normal);
    if (u_double_sided && !gl_FrontFacing) ng = -ng;
    vec3 n = ng;
    if ((u_texture_mask & 4) != 0) {  // tangent frame from derivatives: dp = T du + B dv
        vec3 dp_dx = dFdx(v_world), dp_dy = dFdy(v_world);
        vec2 uv = u_uv_transforms[2] * vec3(v_uv, 1.0);
        vec2 duv_dx = dFdx(uv), duv_dy = dFdy(uv);
        vec3 t = duv_dy.t * dp_dx - duv_dx.t * dp_dy;
        float det = duv_dx.s * duv_dy.t - duv_dy.s * duv_dx.t;
        if (abs(det) > 1e-20 && dot(t, t) > 1e-30) {
            t = normalize((t - ng * dot(ng, t)) * sign(det));
            vec3 b_uv = (duv_dx.s * dp_dy - duv_dy.s * dp_dx) * sign(det);
            vec3 b = cross(ng, t) * (dot(cross(ng, t), b_uv) < 0.0 ? -1.0 : 1.0);  // mirrored
            vec3 m = texture(u_normal_texture, uv).rgb * 2.0 - 1.0;
            m.xy *= u_normal_scale;
            n = normalize(mat3(t, b, ng) * m);
        }
    }

    vec3 c_diff = mix(base.rgb, vec3(0.0), metallic);
    vec3 f0 = mix(vec3(0.04), base.rgb, metallic);
    float n_v = clamp(abs(dot(n, v)), 1e-4, 1.0);
    vec3 color = vec3(0.0);
    int count = int(u_output.z);
    for (int i = 0; i < count; ++i) {
        vec4 light = u_light_color[i];
        vec3 l;
        vec3 radiance = light.rgb;
        if (light.w < 0.5) {  // directional: illuminance in lux
            l = -u_light_direction[i].xyz;
        } else {  // point or spot: intensity in candela, inverse square falloff
            vec3 to_light = u_light_position[i].xyz - v_world;
            float d2 = max(dot(to_light, to_light), 1e-8);
            l = to_light * inversesqrt(d2);
            float range = u_light_position[i].w;
            float fade = range > 0.0 ? clamp(1.0 - pow(d2 / (range * range), 2.0), 0.0, 1.0)
                                     : 1.0;
            radiance *= fade / d2;
            if (light.w > 1.5) {
                float cd = dot(u_light_direction[i].xyz, -l);
                float cone = clamp((cd - u_light_cone[i].x) * u_light_cone[i].y, 0.0, 1.0);
                radiance *= cone * cone;
            }
        }
        float n_l = clamp(dot(n, l), 0.0, 1.0);
        if (n_l <= 0.0) continue;
        radiance *= shadow(i, v_world, ng);
        vec3 h = normalize(l + v);
        float n_h = clamp(dot(n, h), 0.0, 1.0);
        float v_h = clamp(dot(v, h), 0.0, 1.0);
        vec3 fresnel = f0 + (1.0 - f0) * pow(1.0 - v_h, 5.0);
        float k = n_h * n_h * (a2 - 1.0) + 1.0;
        float distribution = a2 / (PI * k * k);
        float ggx = n_l * sqrt(n_v * n_v * (1.0 - a2) + a2)
                  + n_v * sqrt(n_l * n_l * (1.0 - a2) + a2);
        float visibility = ggx > 0.0 ? 0.5 / ggx : 0.0;
        vec3 brdf = (1.0 - fresnel) * c_diff / PI + fresnel * distribution * visibility;
        color += brdf * radiance * n_l;
    }
    // ambient: the sky's radiance, diffuse along the normal, specular along the reflection
    // (Karis's analytic fit of the split-sum's scale and bias for a rough environment)
    float occlusion = (u_texture_mask & 8) == 0 ? 1.0
        : 1.0 + u_occlusion_strength
              * (texture(u_occlusion_texture, u_uv_transforms[3] * vec3(v_uv, 1.0)).r - 1.0);
    const vec4 c0 = vec4(-1.0, -0.0275, -0.572, 0.022);
    const vec4 c1 = vec4(1.0, 0.0425, 1.04, -0.04);
    vec4 r = roughness * c0 + c1;
    float a004 = min(r.x * r.x, exp2(-9.28 * n_v)) * r.x + r.y;
    vec2 env = vec2(-1.04, 1.04) * a004 + r.zw;
    color += occlusion * (c_diff * sky(n) + (f0 * env.x + env.y) * sky(reflect(-v, n)));
    vec3 emissive = u_emissive;
    if ((u_texture_mask & 16) != 0) {
        vec2 uv = u_uv_transforms[4] * vec3(v_uv, 1.0);
        emissive *= srgb_decode(texture(u_emissive_texture, uv).rgb);
    }
    color += emissive;
    if (u_fog.w > 0.0) {
        float distance = length(u_eye.w > 0.5 ? u_eye.xyz - v_world : vec3(0.0));
        color = mix(u_fog.rgb, color, exp(-u_fog.w * distance));
    }
    color *= u_output.x;
    if (u_output.y > 1.5) color = aces(color);
    else if (u_output.y > 0.5) color = pbr_neutral(color);
    f_color = vec4(srgb_encode(color), base.a);
}
