#version 430
// Collision debug draw: the material colour, unlit.
uniform vec4 u_color;
out vec4 f_color;

void main() {
    f_color = u_color;
}
