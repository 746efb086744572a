#version 330
// Two-light Lambert shading of the skinned surface. Colours are linear; the base colour
// texture (sRGB, as glTF stores it) is decoded here and the result encoded back to sRGB.
in vec3 v_pos;
in vec3 v_nrm;
in vec3 v_col;
in vec2 v_uv;
out vec4 f_col;
uniform mat3 u_view_rot;
uniform sampler2D u_base;
uniform int u_has_tex;
vec3 to_linear(vec3 c) { return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(0.04045, c)); }
vec3 to_srgb(vec3 c) { c = clamp(c, 0.0, 1.0); return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c)); }
void main() {
    vec3 n = normalize(u_view_rot * v_nrm);
    if (!gl_FrontFacing) n = -n;
    float key = max(dot(n, normalize(vec3(0.4, 0.7, 0.6))), 0.0);
    float fill = max(dot(n, normalize(vec3(-0.6, 0.2, 0.3))), 0.0);
    vec3 base = v_col;
    if (u_has_tex == 1) base *= to_linear(texture(u_base, v_uv).rgb);
    f_col = vec4(to_srgb(base * (0.28 + 0.62 * key + 0.22 * fill)), 1.0);
}
