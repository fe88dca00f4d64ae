/* SUNDIALS IDA driver for `t2t-bench solver` (SUNDIALS 6.x, Debian libsundials-dev).
 *
 * The same problems, tolerances and analytic Jacobians as t2t_solve::problems.
 * Usage: driver <problem> <N> <rtol> <atol> <reps>
 *   problem: robertson | hires | transamp | akzo | heat | bruss
 *   dense linear solver for the small problems, KLU for heat and bruss.
 * Prints: STATS steps res jac setups setup_s solve_s   then   Y <value> per component.
 * Times are the minimum over <reps> repetitions of the whole create+solve. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_types.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

typedef struct {
  int kind;
  long N; /* grid size for heat/bruss */
  long n;
} Prob;

enum { ROBER, HIRES, TRANSAMP, AKZO, HEAT, BRUSS };

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* ---------------- transistor amplifier constants ---------------- */
#define UB 6.0
#define UF 0.026
#define TALPHA 0.99
#define TBETA 1e-6
#define R0 1000.0
#define RR 9000.0
static const double CC[5] = {1e-6, 2e-6, 3e-6, 4e-6, 5e-6};

/* ---------------- Akzo constants ---------------- */
#define K1 18.7
#define K2 0.58
#define K3 0.09
#define K4 0.42
#define KBIG 34.4
#define KLA 3.3
#define PCO2 0.9
#define HH 737.0
#define KS 115.83

static int hires_f(const double *y, double *f) {
  f[0] = -1.71 * y[0] + 0.43 * y[1] + 8.32 * y[2] + 0.0007;
  f[1] = 1.71 * y[0] - 8.75 * y[1];
  f[2] = -10.03 * y[2] + 0.43 * y[3] + 0.035 * y[4];
  f[3] = 8.32 * y[1] + 1.71 * y[2] - 1.12 * y[3];
  f[4] = -1.745 * y[4] + 0.43 * y[5] + 0.43 * y[6];
  f[5] = -280.0 * y[5] * y[7] + 0.69 * y[3] + 1.71 * y[4] - 0.43 * y[5] + 0.69 * y[6];
  f[6] = 280.0 * y[5] * y[7] - 1.81 * y[6];
  f[7] = -280.0 * y[5] * y[7] + 1.81 * y[6];
  return 0;
}

static int akzo_f(const double *y, double *f) {
  if (!(y[1] >= 0.0)) return 1;
  double s = sqrt(y[1]);
  double r1 = K1 * pow(y[0], 4) * s, r2 = K2 * y[2] * y[3], r3 = K2 / KBIG * y[0] * y[4];
  double r4 = K3 * y[0] * y[3] * y[3], r5 = K4 * y[5] * y[5] * s, fin = KLA * (PCO2 / HH - y[1]);
  f[0] = -2.0 * r1 + r2 - r3 - r4;
  f[1] = -0.5 * r1 - r4 - 0.5 * r5 + fin;
  f[2] = r1 - r2 + r3;
  f[3] = -r2 + r3 - 2.0 * r4;
  f[4] = r2 - r3 + r5;
  f[5] = KS * y[0] * y[3] - y[5];
  return 0;
}

static void bruss_f(long N, const double *y, double *f) {
  double np1 = N + 1.0, c = 0.02 * np1 * np1;
  for (long i = 0; i < N; i++) {
    double u = y[2 * i], v = y[2 * i + 1];
    double ul = i == 0 ? 1.0 : y[2 * i - 2], vl = i == 0 ? 3.0 : y[2 * i - 1];
    double ur = i + 1 == N ? 1.0 : y[2 * i + 2], vr = i + 1 == N ? 3.0 : y[2 * i + 3];
    double uuv = u * u * v;
    f[2 * i] = 1.0 + uuv - 4.0 * u + c * (ul - 2.0 * u + ur);
    f[2 * i + 1] = 3.0 * u - uuv + c * (vl - 2.0 * v + vr);
  }
}

static int res(realtype t, N_Vector yyv, N_Vector ypv, N_Vector rrv, void *ud) {
  Prob *p = (Prob *)ud;
  const double *y = N_VGetArrayPointer(yyv), *yp = N_VGetArrayPointer(ypv);
  double *r = N_VGetArrayPointer(rrv);
  switch (p->kind) {
  case ROBER:
    r[0] = yp[0] + 0.04 * y[0] - 1e4 * y[1] * y[2];
    r[1] = yp[1] - 0.04 * y[0] + 1e4 * y[1] * y[2] + 3e7 * y[1] * y[1];
    r[2] = y[0] + y[1] + y[2] - 1.0;
    return 0;
  case HIRES:
    hires_f(y, r);
    for (int i = 0; i < 8; i++) r[i] = yp[i] - r[i];
    return 0;
  case TRANSAMP: {
    if ((y[1] - y[2]) / UF > 300.0 || (y[4] - y[5]) / UF > 300.0) return 1;
    double g23 = TBETA * (exp((y[1] - y[2]) / UF) - 1.0), g56 = TBETA * (exp((y[4] - y[5]) / UF) - 1.0);
    double ue = 0.1 * sin(200.0 * M_PI * t), f[8];
    f[0] = (y[0] - ue) / R0;
    f[1] = y[1] / RR + (y[1] - UB) / RR + (1.0 - TALPHA) * g23;
    f[2] = y[2] / RR - g23;
    f[3] = (y[3] - UB) / RR + TALPHA * g23;
    f[4] = y[4] / RR + (y[4] - UB) / RR + (1.0 - TALPHA) * g56;
    f[5] = y[5] / RR - g56;
    f[6] = (y[6] - UB) / RR + TALPHA * g56;
    f[7] = y[7] / RR;
    r[0] = -CC[0] * yp[0] + CC[0] * yp[1] - f[0];
    r[1] = CC[0] * yp[0] - CC[0] * yp[1] - f[1];
    r[2] = -CC[1] * yp[2] - f[2];
    r[3] = -CC[2] * yp[3] + CC[2] * yp[4] - f[3];
    r[4] = CC[2] * yp[3] - CC[2] * yp[4] - f[4];
    r[5] = -CC[3] * yp[5] - f[5];
    r[6] = -CC[4] * yp[6] + CC[4] * yp[7] - f[6];
    r[7] = CC[4] * yp[6] - CC[4] * yp[7] - f[7];
    return 0;
  }
  case AKZO:
    if (akzo_f(y, r)) return 1;
    for (int i = 0; i < 5; i++) r[i] = yp[i] - r[i];
    return 0;
  case HEAT: {
    long m = p->n;
    double h = 1.0 / (p->N + 1.0), c = 1.0 / (h * h);
    r[0] = y[0];
    r[m - 1] = y[m - 1];
    for (long j = 1; j < m - 1; j++) r[j] = yp[j] - c * (y[j - 1] - 2.0 * y[j] + y[j + 1]);
    return 0;
  }
  case BRUSS:
    bruss_f(p->N, y, r);
    for (long i = 0; i < p->n; i++) r[i] = yp[i] - r[i];
    return 0;
  }
  return -1;
}

static int jac_dense(realtype t, realtype cj, N_Vector yyv, N_Vector ypv, N_Vector rr, SUNMatrix J,
                     void *ud, N_Vector t1, N_Vector t2, N_Vector t3) {
  Prob *p = (Prob *)ud;
  const double *y = N_VGetArrayPointer(yyv);
  double a[8][8];
  memset(a, 0, sizeof a);
  int n = (int)p->n;
  switch (p->kind) {
  case ROBER:
    a[0][0] = 0.04 + cj; a[1][0] = -0.04; a[2][0] = 1.0;
    a[0][1] = -1e4 * y[2]; a[1][1] = 1e4 * y[2] + 6e7 * y[1] + cj; a[2][1] = 1.0;
    a[0][2] = -1e4 * y[1]; a[1][2] = 1e4 * y[1]; a[2][2] = 1.0;
    break;
  case HIRES:
    a[0][0] = -1.71; a[0][1] = 0.43; a[0][2] = 8.32; a[1][0] = 1.71; a[1][1] = -8.75;
    a[2][2] = -10.03; a[2][3] = 0.43; a[2][4] = 0.035; a[3][1] = 8.32; a[3][2] = 1.71;
    a[3][3] = -1.12; a[4][4] = -1.745; a[4][5] = 0.43; a[4][6] = 0.43; a[5][3] = 0.69;
    a[5][4] = 1.71; a[5][5] = -280.0 * y[7] - 0.43; a[5][6] = 0.69; a[5][7] = -280.0 * y[5];
    a[6][5] = 280.0 * y[7]; a[6][6] = -1.81; a[6][7] = 280.0 * y[5]; a[7][5] = -280.0 * y[7];
    a[7][6] = 1.81; a[7][7] = -280.0 * y[5];
    for (int i = 0; i < 8; i++) {
      for (int j = 0; j < 8; j++) a[i][j] = -a[i][j];
      a[i][i] += cj;
    }
    break;
  case TRANSAMP: {
    if ((y[1] - y[2]) / UF > 300.0 || (y[4] - y[5]) / UF > 300.0) return 1;
    double d23 = TBETA / UF * exp((y[1] - y[2]) / UF), d56 = TBETA / UF * exp((y[4] - y[5]) / UF);
    a[0][0] = 1.0 / R0;
    a[1][1] = 2.0 / RR + (1.0 - TALPHA) * d23; a[1][2] = -(1.0 - TALPHA) * d23;
    a[2][1] = -d23; a[2][2] = 1.0 / RR + d23;
    a[3][1] = TALPHA * d23; a[3][2] = -TALPHA * d23; a[3][3] = 1.0 / RR;
    a[4][4] = 2.0 / RR + (1.0 - TALPHA) * d56; a[4][5] = -(1.0 - TALPHA) * d56;
    a[5][4] = -d56; a[5][5] = 1.0 / RR + d56;
    a[6][4] = TALPHA * d56; a[6][5] = -TALPHA * d56; a[6][6] = 1.0 / RR;
    a[7][7] = 1.0 / RR;
    for (int i = 0; i < 8; i++)
      for (int j = 0; j < 8; j++) a[i][j] = -a[i][j];
    int pr[3][2] = {{0, 0}, {3, 2}, {6, 4}};
    for (int k = 0; k < 3; k++) {
      int i = pr[k][0];
      double c = CC[pr[k][1]];
      a[i][i] -= cj * c; a[i][i + 1] += cj * c; a[i + 1][i] += cj * c; a[i + 1][i + 1] -= cj * c;
    }
    a[2][2] -= cj * CC[1];
    a[5][5] -= cj * CC[3];
    break;
  }
  case AKZO: {
    if (!(y[1] > 0.0)) return 1;
    double s = sqrt(y[1]);
    double dr1[6] = {4.0 * K1 * pow(y[0], 3) * s, 0.5 * K1 * pow(y[0], 4) / s, 0, 0, 0, 0};
    double dr2[6] = {0, 0, K2 * y[3], K2 * y[2], 0, 0};
    double dr3[6] = {K2 / KBIG * y[4], 0, 0, 0, K2 / KBIG * y[0], 0};
    double dr4[6] = {K3 * y[3] * y[3], 0, 0, 2.0 * K3 * y[0] * y[3], 0, 0};
    double dr5[6] = {0, 0.5 * K4 * y[5] * y[5] / s, 0, 0, 0, 2.0 * K4 * y[5] * s};
    for (int j = 0; j < 6; j++) {
      double df[5] = {-2.0 * dr1[j] + dr2[j] - dr3[j] - dr4[j],
                      -0.5 * dr1[j] - dr4[j] - 0.5 * dr5[j] + (j == 1 ? -KLA : 0.0),
                      dr1[j] - dr2[j] + dr3[j], -dr2[j] + dr3[j] - 2.0 * dr4[j], dr2[j] - dr3[j] + dr5[j]};
      for (int i = 0; i < 5; i++) a[i][j] = -df[i];
    }
    for (int i = 0; i < 5; i++) a[i][i] += cj;
    a[5][0] = KS * y[3]; a[5][3] = KS * y[0]; a[5][5] = -1.0;
    break;
  }
  default:
    return -1;
  }
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) SM_ELEMENT_D(J, i, j) = a[i][j];
  return 0;
}

static int jac_sparse(realtype t, realtype cj, N_Vector yyv, N_Vector ypv, N_Vector rr, SUNMatrix J,
                      void *ud, N_Vector t1, N_Vector t2, N_Vector t3) {
  Prob *p = (Prob *)ud;
  const double *y = N_VGetArrayPointer(yyv);
  sunindextype *cp = SUNSparseMatrix_IndexPointers(J), *ri = SUNSparseMatrix_IndexValues(J);
  double *v = SUNSparseMatrix_Data(J);
  long k = 0;
  if (p->kind == HEAT) {
    long m = p->n;
    double h = 1.0 / (p->N + 1.0), c = 1.0 / (h * h);
    for (long j = 0; j < m; j++) {
      cp[j] = k;
      if (j >= 2) { ri[k] = j - 1; v[k++] = -c; }
      ri[k] = j; v[k++] = (j == 0 || j == m - 1) ? 1.0 : 2.0 * c + cj;
      if (j + 2 < m) { ri[k] = j + 1; v[k++] = -c; }
    }
    cp[m] = k;
    return 0;
  }
  long N = p->N;
  double np1 = N + 1.0, c = 0.02 * np1 * np1;
  for (long i = 0; i < N; i++) {
    double u = y[2 * i], w = y[2 * i + 1];
    cp[2 * i] = k;
    if (i > 0) { ri[k] = 2 * i - 2; v[k++] = -c; }
    ri[k] = 2 * i; v[k++] = -2.0 * u * w + 4.0 + 2.0 * c + cj;
    ri[k] = 2 * i + 1; v[k++] = 2.0 * u * w - 3.0;
    if (i + 1 < N) { ri[k] = 2 * i + 2; v[k++] = -c; }
    cp[2 * i + 1] = k;
    if (i > 0) { ri[k] = 2 * i - 1; v[k++] = -c; }
    ri[k] = 2 * i; v[k++] = -u * u;
    ri[k] = 2 * i + 1; v[k++] = u * u + 2.0 * c + cj;
    if (i + 1 < N) { ri[k] = 2 * i + 3; v[k++] = -c; }
  }
  cp[2 * N] = k;
  return 0;
}

int main(int argc, char **argv) {
  if (argc < 6) {
    fprintf(stderr, "usage: %s problem N rtol atol reps\n", argv[0]);
    return 2;
  }
  Prob p;
  const char *name = argv[1];
  p.N = atol(argv[2]);
  double rtol = atof(argv[3]), atl = atof(argv[4]);
  int reps = atoi(argv[5]);
  double t_end;
  if (!strcmp(name, "robertson")) { p.kind = ROBER; p.n = 3; t_end = 1e11; }
  else if (!strcmp(name, "hires")) { p.kind = HIRES; p.n = 8; t_end = 321.8122; }
  else if (!strcmp(name, "transamp")) { p.kind = TRANSAMP; p.n = 8; t_end = 0.2; }
  else if (!strcmp(name, "akzo")) { p.kind = AKZO; p.n = 6; t_end = 180.0; }
  else if (!strcmp(name, "heat")) { p.kind = HEAT; p.n = p.N + 2; t_end = 0.1; }
  else if (!strcmp(name, "bruss")) { p.kind = BRUSS; p.n = 2 * p.N; t_end = 10.0; }
  else { fprintf(stderr, "unknown problem %s\n", name); return 2; }
  long n = p.n;
  int sparse = (p.kind == HEAT || p.kind == BRUSS);
  double best_setup = 1e300, best_solve = 1e300;
  long nst = 0, nre = 0, nje = 0, nsetups = 0;
  double *yout = malloc(sizeof(double) * n);
  for (int rep = 0; rep < reps; rep++) {
    double t0 = now();
    SUNContext ctx;
    SUNContext_Create(NULL, &ctx);
    N_Vector yy = N_VNew_Serial(n, ctx), yp = N_VNew_Serial(n, ctx), id = N_VNew_Serial(n, ctx);
    N_Vector av = N_VNew_Serial(n, ctx);
    double *y = N_VGetArrayPointer(yy), *ypa = N_VGetArrayPointer(yp), *ida = N_VGetArrayPointer(id);
    double *a = N_VGetArrayPointer(av);
    for (long i = 0; i < n; i++) { y[i] = 0; ypa[i] = 0; ida[i] = 1.0; a[i] = atl; }
    switch (p.kind) {
    case ROBER:
      y[0] = 1.0; ypa[0] = -0.04; ypa[1] = 0.04; ida[2] = 0.0; a[1] = atl * 1e-4;
      break;
    case HIRES:
      y[0] = 1.0; y[7] = 0.0057; hires_f(y, ypa);
      break;
    case TRANSAMP:
      y[1] = y[2] = UB / 2; y[3] = UB; y[4] = y[5] = UB / 2; y[6] = UB;
      ypa[0] = ypa[1] = 51.338775; ypa[2] = -y[1] / (CC[1] * RR);
      ypa[3] = ypa[4] = -24.9757667; ypa[5] = -y[4] / (CC[3] * RR);
      ypa[6] = ypa[7] = -10.00564453;
      break;
    case AKZO:
      y[0] = 0.444; y[1] = 0.00123; y[3] = 0.007; y[5] = KS * 0.444 * 0.007;
      akzo_f(y, ypa); ypa[5] = 0.0; ida[5] = 0.0;
      break;
    case HEAT: {
      double h = 1.0 / (p.N + 1.0), lam = 4.0 / (h * h) * pow(sin(M_PI * h / 2), 2);
      for (long j = 1; j < n - 1; j++) { y[j] = sin(M_PI * j * h); ypa[j] = -lam * y[j]; }
      ida[0] = ida[n - 1] = 0.0;
      break;
    }
    case BRUSS:
      for (long i = 0; i < p.N; i++) {
        y[2 * i] = 1.0 + sin(2 * M_PI * (i + 1.0) / (p.N + 1.0));
        y[2 * i + 1] = 3.0;
      }
      bruss_f(p.N, y, ypa);
      break;
    }
    void *mem = IDACreate(ctx);
    IDAInit(mem, res, 0.0, yy, yp);
    IDASVtolerances(mem, rtol, av);
    IDASetId(mem, id);
    IDASetUserData(mem, &p);
    IDASetMaxNumSteps(mem, 1000000);
    SUNMatrix A;
    SUNLinearSolver LS;
    if (sparse) {
      long nnz = p.kind == HEAT ? 3 * n : 8 * p.N;
      A = SUNSparseMatrix(n, n, nnz, CSC_MAT, ctx);
      LS = SUNLinSol_KLU(yy, A, ctx);
      IDASetLinearSolver(mem, LS, A);
      IDASetJacFn(mem, jac_sparse);
    } else {
      A = SUNDenseMatrix(n, n, ctx);
      LS = SUNLinSol_Dense(yy, A, ctx);
      IDASetLinearSolver(mem, LS, A);
      IDASetJacFn(mem, jac_dense);
    }
    double t1 = now();
    double tret;
    int flag;
    if (getenv("T2T_IDA_TRACE")) {
      /* Diagnostics: print every step (t, h, order, cumulative Jacobian evaluations). */
      IDASetStopTime(mem, t_end);
      do {
        flag = IDASolve(mem, t_end, &tret, yy, yp, IDA_ONE_STEP);
        double hl; int ql; long nj;
        IDAGetLastStep(mem, &hl); IDAGetLastOrder(mem, &ql); IDAGetNumJacEvals(mem, &nj);
        fprintf(stderr, "t=%.6e h=%.6e q=%d jac=%ld\n", tret, hl, ql, nj);
      } while (flag >= 0 && tret < t_end);
      long netf, ncfn, nni;
      IDAGetNumErrTestFails(mem, &netf); IDAGetNumNonlinSolvConvFails(mem, &ncfn); IDAGetNumNonlinSolvIters(mem, &nni);
      fprintf(stderr, "netf=%ld ncfn=%ld nni=%ld\n", netf, ncfn, nni);
    } else {
      flag = IDASolve(mem, t_end, &tret, yy, yp, IDA_NORMAL);
    }
    double t2 = now();
    if (flag < 0) { fprintf(stderr, "IDASolve failed with flag %d\n", flag); return 1; }
    if (t1 - t0 < best_setup) best_setup = t1 - t0;
    if (t2 - t1 < best_solve) best_solve = t2 - t1;
    IDAGetNumSteps(mem, &nst);
    IDAGetNumResEvals(mem, &nre);
    IDAGetNumJacEvals(mem, &nje);
    IDAGetNumLinSolvSetups(mem, &nsetups);
    for (long i = 0; i < n; i++) yout[i] = y[i];
    IDAFree(&mem);
    SUNLinSolFree(LS);
    SUNMatDestroy(A);
    N_VDestroy(yy); N_VDestroy(yp); N_VDestroy(id); N_VDestroy(av);
    SUNContext_Free(&ctx);
  }
  printf("STATS %ld %ld %ld %ld %.9e %.9e\n", nst, nre, nje, nsetups, best_setup, best_solve);
  for (long i = 0; i < n; i++) printf("Y %.17e\n", yout[i]);
  free(yout);
  return 0;
}
