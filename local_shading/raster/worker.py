"""The OpenGL half of method ``raster``: run as a script in its own process, never imported by lightgap.

Mesa's llvmpipe links its own libLLVM-15 and drjit loads another libLLVM; one process with both
is asking for trouble (see MITSUBA-NOTES), so this file imports only numpy and moderngl.

``python worker.py IN.npz OUT.npz`` reads the triangles (world positions, normals and per-vertex
material), the camera and the lights that :mod:`local_shading.raster.scene_data` wrote, draws them with
a headless EGL context, and writes the linear float32 image and the GPU-side seconds. Exit code 3
with one line on stderr when no OpenGL context can be created.
"""

import sys
import time

import numpy as np

__all__ = ["COMMON", "FRAGMENT", "main", "MAX_LIGHTS", "render", "VERTEX"]

MAX_LIGHTS = 16

COMMON = """
#version 330
#define MAX_LIGHTS 16
uniform int n_lights;
uniform vec4 light_pos[MAX_LIGHTS];     // xyz, w = 1 point, w = 0 directional (xyz = direction light travels)
uniform vec3 light_value[MAX_LIGHTS];   // intensity (W/sr) or irradiance (W/m^2)
uniform vec3 eye;

// The lecture's model as local_shading.phong evaluates it (f · cos θ · I/d²), one-sided like Mitsuba.
vec3 shade(vec3 P, vec3 N, vec3 kd, vec3 ks, vec4 m, vec3 em) {
    // m = (exponent n, diffuse factor (1/π or 1), specular normalization, 1 = Blinn)
    vec3 E = normalize(eye - P);
    float cos_e = dot(N, E);
    if (cos_e <= 0.0) return vec3(0.0);
    vec3 L_out = em;
    for (int i = 0; i < n_lights; ++i) {
        vec3 L; vec3 I;
        if (light_pos[i].w > 0.5) {
            vec3 d = light_pos[i].xyz - P;
            float d2 = dot(d, d);
            L = d / sqrt(d2);
            I = light_value[i] / d2;
        } else {
            L = -normalize(light_pos[i].xyz);
            I = light_value[i];
        }
        float cos_l = dot(N, L);
        if (cos_l <= 0.0) continue;
        float cos_a = m.w > 0.5 ? max(dot(N, normalize(L + E)), 0.0) : max(dot(2.0 * N * cos_l - L, E), 0.0);
        float lobe = m.z * pow(cos_a, m.x);
        if (m.y < 0.5)      // normalized: (k_d/π + k_s C cos^n α) cos θ_l
            L_out += (kd * m.y + ks * lobe) * cos_l * I;
        else                // classic: k_d cos θ_l + k_s cos^n α
            L_out += (kd * cos_l + ks * lobe) * I;
    }
    return L_out;
}
"""

VERTEX = COMMON + """
uniform mat4 view;          // world -> camera (Mitsuba's camera frame: +z forward, +x to the left)
uniform vec4 projection;    // (1/tan(x_fov/2), 1/tan(y_fov/2), near, far)
uniform int gouraud;
in vec3 p; in vec3 n; in vec3 kd; in vec3 ks; in vec4 m; in vec3 em;
out vec3 v_p; out vec3 v_n; out vec3 v_kd; out vec3 v_ks; out vec4 v_m; out vec3 v_em; out vec3 v_colour;
void main() {
    vec4 c = view * vec4(p, 1.0);
    float a = (projection.w + projection.z) / (projection.w - projection.z);
    float b = -2.0 * projection.w * projection.z / (projection.w - projection.z);
    gl_Position = vec4(-c.x * projection.x, c.y * projection.y, a * c.z + b, c.z);
    v_p = p; v_n = n; v_kd = kd; v_ks = ks; v_m = m; v_em = em;
    v_colour = gouraud == 1 ? shade(p, normalize(n), kd, ks, m, em) : vec3(0.0);
}
"""

FRAGMENT = COMMON + """
uniform int gouraud;
in vec3 v_p; in vec3 v_n; in vec3 v_kd; in vec3 v_ks; in vec4 v_m; in vec3 v_em; in vec3 v_colour;
out vec4 colour;
void main() {
    vec3 L = gouraud == 1 ? v_colour : shade(v_p, normalize(v_n), v_kd, v_ks, v_m, v_em);
    colour = vec4(L, 1.0);
}
"""


def render(data: dict) -> tuple[np.ndarray, float]:
    import moderngl     # optional (the 'raster' extra): only in the rasterizer's own process
    try:
        ctx = moderngl.create_standalone_context(backend="egl")
    except Exception as exc:        # no EGL, no Mesa: the caller says so and the report goes on
        print(f"no OpenGL context: {exc}", file=sys.stderr)
        sys.exit(3)
    width, height = (int(v) for v in data["size"])
    k = int(data["supersample"])
    program = ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
    program["view"].write(np.ascontiguousarray(data["view"].T, dtype="f4").tobytes())
    program["projection"].value = tuple(float(v) for v in data["projection"])
    program["eye"].value = tuple(float(v) for v in data["eye"])
    program["gouraud"].value = int(data["gouraud"])
    lights = data["light_pos"].shape[0]
    program["n_lights"].value = lights
    if lights:
        pos = np.zeros((MAX_LIGHTS, 4), "f4"); pos[:lights] = data["light_pos"]
        val = np.zeros((MAX_LIGHTS, 3), "f4"); val[:lights] = data["light_value"]
        program["light_pos"].write(pos.tobytes())
        program["light_value"].write(val.tobytes())
    names = ("p", "n", "kd", "ks", "m", "em")
    vertices = np.concatenate([data[name].astype("f4") for name in names], axis=1)
    vbo = ctx.buffer(np.ascontiguousarray(vertices).tobytes())
    vao = ctx.vertex_array(program, [(vbo, "3f 3f 3f 3f 4f 3f", *names)])
    fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((width * k, height * k), 4, dtype="f4")],
                          depth_attachment=ctx.depth_renderbuffer((width * k, height * k)))
    fbo.use()
    ctx.enable(moderngl.DEPTH_TEST)
    start = time.perf_counter()
    fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    vao.render(moderngl.TRIANGLES)
    raw = fbo.read(components=4, dtype="f4")      # waits for the GPU (here: llvmpipe threads)
    seconds = time.perf_counter() - start
    image = np.frombuffer(raw, dtype="f4").reshape(height * k, width * k, 4)[::-1, :, :3]
    image = image.reshape(height, k, width, k, 3).mean(axis=(1, 3))   # box filter, like the film's
    return np.ascontiguousarray(image, dtype=np.float32), seconds


def main(argv) -> int:
    data = dict(np.load(argv[1]))
    image, seconds = render(data)
    np.savez(argv[2], image=image, seconds=np.float64(seconds))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
