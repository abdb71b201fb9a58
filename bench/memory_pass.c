/* The memory floor of a clustered frame of the engine (bench_engine.py): the traffic of its tiles pass
 * with none of its arithmetic. For the sorted positions start <= j < stop, reads the point's six float32
 * (coordinates and normal, in cell order, as `lighting.shading.grid.VertexGrid.sorted` holds them) and
 * writes its output row, scattered by the cell order (`VertexGrid.order`), as the engine writes every
 * row its lights reach. Calls on disjoint ranges may run at the same time (one per core).
 * Build (bench_engine.py does it): gcc -O3 -march=native -fno-math-errno -shared -fPIC -o memory_pass.so memory_pass.c -lm
 */
void memory_pass(int start, int stop, const float *restrict sorted, int count, const int *restrict order,
                 float *restrict out) {
    const float *x = sorted, *y = sorted + count, *z = sorted + 2 * (long)count;
    const float *nx = sorted + 3 * (long)count, *ny = sorted + 4 * (long)count, *nz = sorted + 5 * (long)count;
    for (int j = start; j < stop; j++) {
        float *row = out + 3 * (long)order[j];
        row[0] = x[j] + nx[j];
        row[1] = y[j] + ny[j];
        row[2] = z[j] + nz[j];
    }
}
