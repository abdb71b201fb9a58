/* The tutorial's program in C: the yardstick bench/bench_frame.py runs beside the viewer.
 *
 * Each frame, as the tutorial writes it: move the animated light (the viewer's --animate
 * circle), light every face corner with vertexlight's formula (ambient + sum over lights of
 * color * max(0, 1 - d/r) * max(0, n.L/d), clamped to [0, 1]), then glBegin(GL_TRIANGLES)
 * and per corner glColor3f, glTexCoord2f, glVertex3f, glEnd; textured with GL_MODULATE,
 * back faces culled, from the viewer's first camera. The scene (mesh in its float32 local
 * frame, uvs, texture, lights, matrices) comes from the file bench_frame.py writes
 * (format in write_scene_file there); all numbers little-endian.
 *
 * usage: tutorial_frame SCENE.bin FRAMES [OUT.ppm]
 * prints one line of "name value" pairs (milliseconds, medians and means over the frames: the
 * frame, its lighting, its glBegin..glEnd, and the rest: state, buffer swap, events);
 * OUT.ppm receives the last frame.
 */
#define GL_GLEXT_PROTOTYPES
#include <GLFW/glfw3.h>
#include <GL/glext.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAGIC "VLFRAME1"
/* The viewer's --animate: one circle of the selected light per this many frames. */
#define ANIMATION_FRAMES 120
/* Distances under this (local units, the mesh spans [-1, 1]) count as 0: the README's rule. */
#define TINY 1e-19f

typedef struct {
    float position[3], color[3], radius, enabled;
} Light;

typedef struct {
    int32_t vertices, triangles, textured, texture_width, texture_height, lights, width, height, animated;
    float ambient[3], amplitude, background[3];
    float projection[16], view[16];
    float *positions, *normals, *uvs;
    int32_t *corners;
    Light *light;
    unsigned char *texture;
} Scene;

static void fail(const char *what) {
    fprintf(stderr, "tutorial_frame: %s\n", what);
    exit(2);
}

static void take(void *to, size_t bytes, FILE *f) {
    if (fread(to, 1, bytes, f) != bytes) fail("the scene file ends early");
}

static void *take_new(size_t bytes, FILE *f) {
    void *to = malloc(bytes ? bytes : 1);
    if (!to) fail("out of memory");
    take(to, bytes, f);
    return to;
}

static Scene read_scene(const char *path) {
    Scene s;
    char magic[8];
    FILE *f = fopen(path, "rb");
    if (!f) fail("cannot open the scene file");
    take(magic, 8, f);
    if (memcmp(magic, MAGIC, 8)) fail("not a scene file of bench_frame.py");
    take(&s.vertices, 9 * sizeof(int32_t), f);
    take(s.ambient, 7 * sizeof(float), f);
    take(s.projection, 32 * sizeof(float), f);
    s.positions = take_new((size_t)s.vertices * 3 * sizeof(float), f);
    s.normals = take_new((size_t)s.vertices * 3 * sizeof(float), f);
    s.uvs = s.textured ? take_new((size_t)s.vertices * 2 * sizeof(float), f) : NULL;
    s.corners = take_new((size_t)s.triangles * 3 * sizeof(int32_t), f);
    s.light = take_new((size_t)s.lights * sizeof(Light), f);
    s.texture = s.textured ? take_new((size_t)s.texture_width * s.texture_height * 4, f) : NULL;
    fclose(f);
    return s;
}

/* Vertex `v`'s color from every light: the tutorial computes it again at each corner. */
static void light_corner(const Scene *s, int v, float out[3]) {
    const float *p = s->positions + 3 * v, *n = s->normals + 3 * v;
    for (int k = 0; k < 3; k++) out[k] = s->ambient[k];
    for (int i = 0; i < s->lights; i++) {
        const Light *l = &s->light[i];
        if (!l->enabled) continue;
        float lx = l->position[0] - p[0], ly = l->position[1] - p[1], lz = l->position[2] - p[2];
        float d = sqrtf(lx * lx + ly * ly + lz * lz);
        float att = 1.0f - d / l->radius, ndotl = 1.0f;
        if (att <= 0.0f) continue;
        if (d > TINY) ndotl = (n[0] * lx + n[1] * ly + n[2] * lz) / d;
        if (ndotl <= 0.0f) continue;
        for (int k = 0; k < 3; k++) out[k] += l->color[k] * att * ndotl;
    }
    for (int k = 0; k < 3; k++) out[k] = out[k] < 0.0f ? 0.0f : (out[k] > 1.0f ? 1.0f : out[k]);
}

static double now_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *values, int n) {
    qsort(values, n, sizeof(double), by_value);
    return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

static double mean(const double *values, int n) {
    double sum = 0.0;
    for (int i = 0; i < n; i++) sum += values[i];
    return sum / n;
}

static void save_ppm(const char *path, int width, int height) {
    unsigned char *rgb = malloc((size_t)width * height * 3);
    FILE *f = fopen(path, "wb");
    if (!rgb || !f) fail("cannot write the frame");
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, rgb);
    fprintf(f, "P6\n%d %d\n255\n", width, height);
    for (int y = height - 1; y >= 0; y--) fwrite(rgb + (size_t)y * width * 3, 1, (size_t)width * 3, f);
    fclose(f);
    free(rgb);
}

int main(int argc, char **argv) {
    if (argc < 3) fail("usage: tutorial_frame SCENE.bin FRAMES [OUT.ppm]");
    Scene s = read_scene(argv[1]);
    int frames = atoi(argv[2]);
    if (frames < 1) fail("FRAMES must be at least 1");
    if (!glfwInit()) fail("glfw found no display");
    glfwWindowHint(GLFW_DEPTH_BITS, 24);
    GLFWwindow *window = glfwCreateWindow(s.width, s.height, "vertexlight tutorial (C)", NULL, NULL);
    if (!window) fail("no OpenGL window");
    glfwMakeContextCurrent(window);
    glfwSwapInterval(0);

    GLuint texture = 0;
    if (s.textured) {
        glGenTextures(1, &texture);
        glBindTexture(GL_TEXTURE_2D, texture);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, s.texture_width, s.texture_height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                     s.texture);
        glGenerateMipmap(GL_TEXTURE_2D);
    }

    int corners = 3 * s.triangles;
    float *colors = malloc((size_t)corners * 3 * sizeof(float));
    double *frame = malloc(frames * sizeof(double)), *lit = malloc(frames * sizeof(double));
    double *submit = malloc(frames * sizeof(double)), *rest = malloc(frames * sizeof(double));
    if (!colors || !frame || !lit || !submit || !rest) fail("out of memory");
    float center[3] = {0, 0, 0};
    if (s.animated >= 0) memcpy(center, s.light[s.animated].position, sizeof center);

    for (int f = 0; f < frames; f++) {
        double start = now_ms();
        glfwPollEvents();
        if (s.animated >= 0) {
            float angle = 2.0f * (float)M_PI * f / ANIMATION_FRAMES;
            float *q = s.light[s.animated].position;
            q[0] = center[0] + s.amplitude * (cosf(angle) - 1.0f);
            q[2] = center[2] + s.amplitude * sinf(angle);
        }
        for (int c = 0; c < corners; c++) light_corner(&s, s.corners[c], colors + 3 * c);
        double lit_at = now_ms();

        glViewport(0, 0, s.width, s.height);
        glClearColor(s.background[0], s.background[1], s.background[2], 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glMatrixMode(GL_PROJECTION);
        glLoadMatrixf(s.projection);
        glMatrixMode(GL_MODELVIEW);
        glLoadMatrixf(s.view);
        glEnable(GL_DEPTH_TEST);
        glShadeModel(GL_SMOOTH);
        glEnable(GL_CULL_FACE);
        glCullFace(GL_BACK);
        if (s.textured) {
            glEnable(GL_TEXTURE_2D);
            glBindTexture(GL_TEXTURE_2D, texture);
            glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
        }
        double begin = now_ms();
        glBegin(GL_TRIANGLES);
        for (int c = 0; c < corners; c++) {
            int v = s.corners[c];
            glColor3f(colors[3 * c], colors[3 * c + 1], colors[3 * c + 2]);
            if (s.textured) glTexCoord2f(s.uvs[2 * v], s.uvs[2 * v + 1]);
            glVertex3f(s.positions[3 * v], s.positions[3 * v + 1], s.positions[3 * v + 2]);
        }
        glEnd();
        double end = now_ms();
        if (s.textured) glDisable(GL_TEXTURE_2D);
        if (f == frames - 1 && argc > 3) save_ppm(argv[3], s.width, s.height);
        glfwSwapBuffers(window);
        frame[f] = now_ms() - start;
        lit[f] = lit_at - start;
        submit[f] = end - begin;
        rest[f] = frame[f] - lit[f] - submit[f];
    }
    double frame_mean = mean(frame, frames), lit_mean = mean(lit, frames), submit_mean = mean(submit, frames);
    printf("frames %d triangles %d frame_median %.4f frame_mean %.4f lighting_median %.4f lighting_mean %.4f "
           "submit_median %.4f submit_mean %.4f rest_median %.4f\n",
           frames, s.triangles, median(frame, frames), frame_mean, median(lit, frames), lit_mean,
           median(submit, frames), submit_mean, median(rest, frames));
    glfwDestroyWindow(window);
    glfwTerminate();
    return 0;
}
