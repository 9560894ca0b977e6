#version 330 core
// Geometry pass of the deferred renderer: cheap per fragment, it only records what the
// lighting pass needs. All expensive shading happens once per pixel in deferred.frag.
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec4 v_tint;

uniform vec4 u_base_color;
// Roughness, metallic, shading model (1 standard, 2 water, 3 emissive; 0 is the sky):
// one uniform, so that switching materials costs the CPU one call rather than three.
uniform vec3 u_material;
uniform sampler2D u_albedo;   // sRGB texture, white 1x1 when the material has none
uniform vec3 u_camera_pos;
uniform vec3 u_camera_forward;

// 16 bytes a pixel: the G-buffer's bandwidth is paid per fragment, overdraw included.
layout(location = 0) out vec4 g_albedo;  // sqrt of linear albedo (8 bits), roughness
layout(location = 1) out vec4 g_normal;  // world normal; w = shading model + metallic / 2
layout(location = 2) out float g_depth;  // view-space depth along the camera's axis

void main() {
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    vec4 base = u_base_color * v_tint * texture(u_albedo, v_uv);
    g_albedo = vec4(sqrt(base.rgb), u_material.x);
    g_normal = vec4(n, u_material.z + 0.5 * u_material.y);
    g_depth = dot(v_world - u_camera_pos, u_camera_forward);
}
