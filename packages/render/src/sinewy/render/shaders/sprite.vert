#version 430
// Instanced sprites: each instance draws a block of BLOCK quads (in_corner.z is the quad's
// index in the block), sprite u_base + gl_InstanceID * BLOCK + in_corner.z of the storage
// buffer; quads past u_count collapse to nothing. The CPU packs rotation and scale into two
// axes and the frame into a uv rectangle, so a vertex costs one small matrix product. (Blocks
// rather than one quad per instance: software rasterisers shade vertices per instance.)
struct Sprite {
    vec4 position;  // x, y, unused, unused
    vec4 axes;      // the quad's x axis (cos, sin) * width, then its y axis (-sin, cos) * height
    vec4 color;     // RGBA multiplier
    vec4 uv_rect;   // u, v of the frame's bottom-left corner, then its width and height in uv
};

layout(std430, binding = 0) readonly buffer Sprites {
    Sprite sprites[];
};

in vec3 in_corner;  // unit quad corner in [-0.5, 0.5]^2, then the quad's index in the block

uniform mat4 u_view_proj;
uniform int u_base;   // the first sprite of this draw in the storage buffer
uniform int u_count;  // the sprites of this draw (a batch is drawn DRAW_CHUNK sprites at a time)
uniform int u_block;  // quads per instance

out vec2 v_uv;
out vec4 v_color;

void main() {
    int index = gl_InstanceID * u_block + int(in_corner.z);
    Sprite s = sprites[u_base + min(index, u_count - 1)];
    float used = index < u_count ? 1.0 : 0.0;
    vec2 p = s.position.xy + mat2(s.axes.xy, s.axes.zw) * (in_corner.xy * used);
    gl_Position = u_view_proj * vec4(p, 0.0, 1.0);
    v_uv = s.uv_rect.xy + (in_corner.xy + 0.5) * s.uv_rect.zw;
    v_color = s.color;
}
