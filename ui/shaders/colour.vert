#version 450
// Points and lines: a world position (local metres) and an RGBA colour per vertex.
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec4 in_colour;

layout(push_constant) uniform Push {
    mat4 view_proj;
    vec4 params;  // x: point size in pixels
} pc;

layout(location = 0) out vec4 v_colour;

void main() {
    gl_Position = pc.view_proj * vec4(in_position, 1.0);
    gl_PointSize = pc.params.x;
    v_colour = in_colour;
}
