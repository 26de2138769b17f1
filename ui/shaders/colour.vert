#version 450
// Points and lines: a world position (local metres) and an RGBA colour per vertex.
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec4 in_colour;

layout(push_constant) uniform Push {
    mat4 view_proj;
    vec4 params;  // x: point size in pixels, y: clip height (points above it are not drawn)
} pc;

layout(location = 0) out vec4 v_colour;

void main() {
    gl_Position = pc.view_proj * vec4(in_position, 1.0);
    // Above the clip height (to look into rooms from above): outside the depth range, so clipped.
    if (in_position.z > pc.params.y) gl_Position = vec4(0.0, 0.0, -2.0, 1.0);
    gl_PointSize = pc.params.x;
    v_colour = in_colour;
}
