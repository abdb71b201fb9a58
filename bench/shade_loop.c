/* The tutorial's per-vertex lighting loop in plain C: the single-core yardstick of bench_shade.py.
 * Same data as lighting.shading.shade (float32 structure-of-arrays offsets in the mesh's frame), same
 * formula and clamps, lights outer and vertices inner, no fast-math.
 * Build (bench_shade.py does it): gcc -O3 -march=native -shared -fPIC -o shade_loop.so shade_loop.c -lm
 */
#include <math.h>

void shade_loop(int count, const float *restrict x, const float *restrict y, const float *restrict z,
                const float *restrict nx, const float *restrict ny, const float *restrict nz, int lights,
                const float *restrict light, /* per light: qx qy qz inv_r r g b */
                const float *restrict ambient, float *restrict r, float *restrict g, float *restrict b) {
    for (int i = 0; i < count; i++) {
        r[i] = ambient[0];
        g[i] = ambient[1];
        b[i] = ambient[2];
    }
    for (int m = 0; m < lights; m++) {
        const float *q = light + 7 * m;
        for (int i = 0; i < count; i++) {
            float lx = q[0] - x[i], ly = q[1] - y[i], lz = q[2] - z[i];
            float d = sqrtf(lx * lx + ly * ly + lz * lz);
            float cosine = (nx[i] * lx + ny[i] * ly + nz[i] * lz) / d;
            cosine = cosine <= 1.0f ? cosine : 1.0f; /* NaN (d == 0) -> 1 */
            cosine = cosine > 0.0f ? cosine : 0.0f;
            float att = 1.0f - d * q[3];
            att = att > 0.0f ? att : 0.0f;
            float f = cosine * att;
            r[i] += q[4] * f;
            g[i] += q[5] * f;
            b[i] += q[6] * f;
        }
    }
}
