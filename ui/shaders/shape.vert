#version 450
// Instanced cylinders (from a to b) and spheres (centre a): graph nodes, edges drawn thick, barriers and the
// digital human's capsules. The unit cylinder has radius 1 and z in [0, 1]; the unit sphere has radius 1.
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 inst_a_radius;  // xyz: a, w: radius
layout(location = 3) in vec3 inst_b;
layout(location = 4) in vec4 inst_colour;

layout(push_constant) uniform Push {
    mat4 view_proj;
    vec4 light_dir;  // xyz: towards the light, world
    ivec4 shape;     // x: 0 cylinder, 1 sphere
} pc;

layout(location = 0) out vec4 v_colour;
layout(location = 1) out vec3 v_normal;

void main() {
    vec3 a = inst_a_radius.xyz;
    float r = inst_a_radius.w;
    vec3 world;
    vec3 n;
    if (pc.shape.x == 0) {
        vec3 d = inst_b - a;
        float len = length(d);
        vec3 w = len > 1e-9 ? d / len : vec3(0.0, 0.0, 1.0);
        vec3 helper = abs(w.z) < 0.9 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0);
        vec3 u = normalize(cross(helper, w));
        vec3 v = cross(w, u);
        world = a + r * (in_position.x * u + in_position.y * v) + in_position.z * d;
        n = in_normal.x * u + in_normal.y * v + in_normal.z * w;
    } else {
        world = a + r * in_position;
        n = in_normal;
    }
    gl_Position = pc.view_proj * vec4(world, 1.0);
    v_colour = inst_colour;
    v_normal = n;
}
