#version 330
// Linear blend skinning: texels 0..2 of a joint's row are the rows of its 3x4 skinning matrix.
#include "skin_common.glsl"
uniform mat4 u_mvp;
uniform float u_heat_joint;   // >= 0: colour by the weight of this joint
void main() {
    mat4 m = mat4(0.0);
    float heat = 0.0;
    for (int k = 0; k < 4; ++k) {
        float w = in_weights[k];
        if (w == 0.0) continue;
        int j = in_joints[k];
        m += w * transpose(mat4(bone(j, 0), bone(j, 1), bone(j, 2), vec4(0.0, 0.0, 0.0, 1.0)));
        if (float(j) == u_heat_joint) heat += w;
    }
    vec4 p = m * vec4(in_pos, 1.0);
    v_pos = p.xyz;
    v_nrm = mat3(m) * in_nrm;
    v_col = u_heat_joint >= 0.0 ? mix(vec3(0.1, 0.2, 0.8), vec3(0.95, 0.2, 0.1), heat) : in_col;
    v_uv = in_uv;
    gl_Position = u_mvp * vec4(v_pos, 1.0);
}
