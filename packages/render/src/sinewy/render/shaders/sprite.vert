#version 430
// Instanced sprites: per-sprite data in a storage buffer, indexed by u_base + gl_InstanceID.
struct Sprite {
    vec4 position_rotation;  // x, y, rotation (radians), unused
    vec4 scale_frame;        // width, height, frame, unused
    vec4 color;
};

layout(std430, binding = 0) readonly buffer Sprites {
    Sprite sprites[];
};

in vec2 in_corner;  // unit quad corner in [-0.5, 0.5]^2

uniform mat4 u_view_proj;
uniform int u_base;
uniform ivec2 u_grid;  // sheet columns, rows; frame 0 is the top-left cell

out vec2 v_uv;
out vec4 v_color;

void main() {
    Sprite s = sprites[u_base + gl_InstanceID];
    float c = cos(s.position_rotation.z);
    float n = sin(s.position_rotation.z);
    vec2 p = in_corner * s.scale_frame.xy;
    p = vec2(c * p.x - n * p.y, n * p.x + c * p.y) + s.position_rotation.xy;
    gl_Position = u_view_proj * vec4(p, 0.0, 1.0);

    int frame = int(s.scale_frame.z) % (u_grid.x * u_grid.y);
    vec2 cell = 1.0 / vec2(u_grid);
    vec2 corner = in_corner + 0.5;
    v_uv = vec2((float(frame % u_grid.x) + corner.x) * cell.x,
                1.0 - (float(frame / u_grid.x) + 1.0 - corner.y) * cell.y);
    v_color = s.color;
}
