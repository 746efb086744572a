#version 330
// Skeleton overlay: bone segments between posed joint positions.
uniform mat4 u_mvp;
in vec3 in_pos;
void main() { gl_Position = u_mvp * vec4(in_pos, 1.0); gl_Position.z -= 0.01 * gl_Position.w; }
