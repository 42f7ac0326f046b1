// CA/GO/SO row kernels of cfar.cpp. Included twice there: once for the baseline ISA and once
// under `#pragma GCC target("avx512f")` (one namespace each), the copy chosen at run time. Both
// copies do the same double-precision IEEE operations per element in the same order (no product
// here feeds an addition, so there is nothing an FMA could contract), so the hits are the same
// bits; only the vector width differs (tests/detection/test_cfar.cpp, CfarKernels).
// No include guard: meant to be included more than once.

// Circular prefix sums of N rows at once (N independent addition chains, so the adder's latency
// is not paid once per cell): ext[j][0] = 0, then the running sum over columns D-wd .. D-1,
// 0 .. D-1, 0 .. wd-1 of row j, in double. Each row's chain adds in the same order as a one-row
// loop, so the sums are the same bits.
template <int N>
void circular_prefix(const float* const* rows, double* const* ext, int D, int wd) {
  double acc[N];
  for (int j = 0; j < N; ++j) {
    acc[j] = 0.0;
    ext[j][0] = 0.0;
  }
  int i = 1;
  for (int c = D - wd; c < D; ++c, ++i)
    for (int j = 0; j < N; ++j) ext[j][i] = acc[j] += rows[j][c];
  for (int c = 0; c < D; ++c, ++i)
    for (int j = 0; j < N; ++j) ext[j][i] = acc[j] += rows[j][c];
  for (int c = 0; c < wd; ++c, ++i)
    for (int j = 0; j < N; ++j) ext[j][i] = acc[j] += rows[j][c];
}

// Horizontal window sums of one row from its prefix: outer [d-wd, d+wd], guard [d-gd, d+gd].
void row_windows(const double* __restrict ext, double* __restrict ho, double* __restrict hg, int D, int wd, int gd) {
  for (int d = 0; d < D; ++d) {
    ho[d] = ext[d + 2 * wd + 1] - ext[d];
    hg[d] = ext[d + wd + gd + 1] - ext[d + wd - gd];
  }
}

// CA: training sum and threshold of every column of a row (separate function: the __restrict
// parameters let the compiler vectorise it).
// Returns the number of cells of the row above threshold (most rows have none: no scan then).
int ca_row(const double* __restrict lo_o, const double* __restrict lo_g, const double* __restrict up_o,
           const double* __restrict up_g, const double* __restrict ho, const double* __restrict hg, double alpha,
           double inv_n, const float* __restrict p, double* __restrict total, double* __restrict thr, int D) {
  int above = 0;
  for (int d = 0; d < D; ++d) {
    total[d] = (lo_o[d] - lo_g[d]) + (up_o[d] - up_g[d]) + (ho[d] - hg[d]);
    thr[d] = alpha * (total[d] * inv_n);
    above += static_cast<double>(p[d]) > thr[d];
  }
  return above;
}

// GO/SO: near and far half sums (the row's own wings from its prefix `ext`), training sum and
// threshold; returns the number of cells above it. kMode 0: both halves (kGreatest: max, else
// min), 1: far only, 2: near only.
template <int kMode, bool kGreatest>
int go_so_row(const double* __restrict lo_o, const double* __restrict lo_g, const double* __restrict up_o,
               const double* __restrict up_g, const double* __restrict ext, int wd, int gd, double alpha,
               double inv_near, double inv_far, const float* __restrict p, double* __restrict total,
               double* __restrict thr, int D) {
  int above = 0;
  for (int d = 0; d < D; ++d) {
    const double wl = wd > gd ? ext[d + wd - gd] - ext[d] : 0.0;                  // columns d-wd .. d-gd-1
    const double wr = wd > gd ? ext[d + 2 * wd + 1] - ext[d + wd + gd + 1] : 0.0;  // columns d+gd+1 .. d+wd
    const double near = lo_o[d] - lo_g[d] + wl;
    const double far = up_o[d] - up_g[d] + wr;
    total[d] = near + far;
    const double a = near * inv_near, b = far * inv_far;
    const double z = kMode == 1 ? b : (kMode == 2 ? a : (kGreatest ? std::max(a, b) : std::min(a, b)));
    thr[d] = alpha * z;
    above += static_cast<double>(p[d]) > thr[d];
  }
  return above;
}

// One range step of the four running sums when each span gains and loses one row:
// near outer + ho_in - ho_out, near guard + hg_in - hg_out, far outer - ho_leave + ho_enter, far
// guard - hg_leave + hg_enter (the order of the separate add_row/sub_row passes).
void update_spans(double* __restrict lo_o, double* __restrict lo_g, double* __restrict up_o, double* __restrict up_g,
                  const double* __restrict lo_o_in, const double* __restrict lo_o_out, const double* __restrict lo_g_in,
                  const double* __restrict lo_g_out, const double* __restrict up_o_out, const double* __restrict up_o_in,
                  const double* __restrict up_g_out, const double* __restrict up_g_in, int D) {
  for (int d = 0; d < D; ++d) {
    lo_o[d] = (lo_o[d] + lo_o_in[d]) - lo_o_out[d];
    lo_g[d] = (lo_g[d] + lo_g_in[d]) - lo_g_out[d];
    up_o[d] = (up_o[d] - up_o_out[d]) + up_o_in[d];
    up_g[d] = (up_g[d] - up_g_out[d]) + up_g_in[d];
  }
}

void add_row(double* __restrict acc, const double* __restrict h, int D) {
  for (int d = 0; d < D; ++d) acc[d] += h[d];
}
void sub_row(double* __restrict acc, const double* __restrict h, int D) {
  for (int d = 0; d < D; ++d) acc[d] -= h[d];
}

