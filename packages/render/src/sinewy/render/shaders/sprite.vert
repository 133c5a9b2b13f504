#version 430
// Instanced sprites: per-sprite data in a storage buffer, indexed by u_base + gl_InstanceID.
// The CPU packs rotation and scale into two axes and the frame into a uv rectangle, so that a
// vertex costs one small matrix product (cheap on software rasterisers too).
struct Sprite {
    vec4 position;  // x, y, unused, unused
    vec4 axes;      // the quad's x axis (cos, sin) * width, then its y axis (-sin, cos) * height
    vec4 color;     // RGBA multiplier
    vec4 uv_rect;   // u, v of the frame's bottom-left corner, then its width and height in uv
};

layout(std430, binding = 0) readonly buffer Sprites {
    Sprite sprites[];
};

in vec2 in_corner;  // unit quad corner in [-0.5, 0.5]^2

uniform mat4 u_view_proj;
uniform int u_base;

out vec2 v_uv;
out vec4 v_color;

void main() {
    Sprite s = sprites[u_base + gl_InstanceID];
    vec2 p = s.position.xy + mat2(s.axes.xy, s.axes.zw) * in_corner;
    gl_Position = u_view_proj * vec4(p, 0.0, 1.0);
    v_uv = s.uv_rect.xy + (in_corner + 0.5) * s.uv_rect.zw;
    v_color = s.color;
}
