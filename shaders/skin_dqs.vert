#version 330
// Dual quaternion skinning (Kavan et al. 2007): texel 0 = rotation quaternion (x, y, z, w),
// texel 1 = dual part, texels 2..4 = rows of the stretch applied first in bind space.
// Quaternions are flipped into the hemisphere of the first influence (antipodality).
#include "skin_common.glsl"
uniform mat4 u_mvp;
uniform float u_heat_joint;
vec3 qrot(vec4 q, vec3 v) { return v + 2.0 * cross(q.xyz, cross(q.xyz, v) + q.w * v); }
void main() {
    vec4 r0 = bone(in_joints[0], 0);
    vec4 br = vec4(0.0), bd = vec4(0.0);
    mat3 st = mat3(0.0);
    float heat = 0.0;
    for (int k = 0; k < 4; ++k) {
        float w = in_weights[k];
        if (w == 0.0) continue;
        int j = in_joints[k];
        vec4 r = bone(j, 0), d = bone(j, 1);
        float s = dot(r, r0) < 0.0 ? -w : w;
        br += s * r;
        bd += s * d;
        st += w * transpose(mat3(bone(j, 2).xyz, bone(j, 3).xyz, bone(j, 4).xyz));
        if (float(j) == u_heat_joint) heat += w;
    }
    float n = length(br);
    br /= n; bd /= n;
    vec3 p = qrot(br, st * in_pos);
    vec3 t = 2.0 * (br.w * bd.xyz - bd.w * br.xyz + cross(br.xyz, bd.xyz));
    v_pos = p + t;
    v_nrm = qrot(br, inverse(transpose(st)) * in_nrm);
    v_col = u_heat_joint >= 0.0 ? mix(vec3(0.1, 0.2, 0.8), vec3(0.95, 0.2, 0.1), heat) : in_col;
    v_uv = in_uv;
    gl_Position = u_mvp * vec4(v_pos, 1.0);
}
