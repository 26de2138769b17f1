#version 450
layout(location = 0) in vec4 v_colour;
layout(location = 1) in vec3 v_normal;
layout(location = 0) out vec4 out_colour;

layout(push_constant) uniform Push {
    mat4 view_proj;
    vec4 light_dir;
    ivec4 shape;
} pc;

void main() {
    float lambert = abs(dot(normalize(v_normal), normalize(pc.light_dir.xyz)));
    out_colour = vec4(v_colour.rgb * (0.35 + 0.65 * lambert), v_colour.a);
}
