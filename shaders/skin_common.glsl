// Bone data lives in an RGBA32F texture, one row per joint, so any number of joints fits.
uniform sampler2D u_bones;
in vec3 in_pos;
in vec3 in_nrm;
in vec3 in_col;
in ivec4 in_joints;
in vec4 in_weights;
in vec2 in_uv;
out vec3 v_pos;      // skinned world position (also read back by transform feedback)
out vec3 v_nrm;
out vec3 v_col;
out vec2 v_uv;
#ifndef JOINT_OFFSET
#define JOINT_OFFSET 0
#endif
vec4 bone(int j, int col) { return texelFetch(u_bones, ivec2(col, j + JOINT_OFFSET), 0); }
