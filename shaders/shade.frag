#version 330
// Two-light Lambert shading of the skinned surface.
in vec3 v_pos;
in vec3 v_nrm;
in vec3 v_col;
out vec4 f_col;
uniform mat3 u_view_rot;
void main() {
    vec3 n = normalize(u_view_rot * v_nrm);
    if (!gl_FrontFacing) n = -n;
    float key = max(dot(n, normalize(vec3(0.4, 0.7, 0.6))), 0.0);
    float fill = max(dot(n, normalize(vec3(-0.6, 0.2, 0.3))), 0.0);
    f_col = vec4(v_col * (0.28 + 0.62 * key + 0.22 * fill), 1.0);
}
