#version 330
out vec4 f_col;
void main() { f_col = vec4(1.0, 0.85, 0.1, 1.0); }
