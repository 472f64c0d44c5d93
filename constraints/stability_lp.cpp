// The equilibrium LP of stability (paper, 8.3): force and moment balance of the free bodies with contact
// forces in friction pyramids, total slack minimised by GLPK; the only file that includes glpk.h.
#include "constraints/stability_internal.h"

#include <glpk.h>

#include <algorithm>
#include <cmath>

namespace asmplan::constraints::detail {

// The equilibrium LP of the free bodies (not `fixed`) under each of `downs`: minimise the total slack of
// the force and moment balance rows, contact forces being non-negative combinations of the friction
// pyramid's edges at every contact point of a free body. Returns the largest optimum over the gravity
// directions (0: equilibrium for each); `slack` gets each body's largest slack.
double equilibrium_lp(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed,
                      const std::array<Vec3, 4>& downs, std::vector<double>* slack) {
  int nb = static_cast<int>(B.list.size());
  std::vector<int> row0(nb, -1);
  int rows = 0;
  for (int b = 0; b < nb; ++b)
    if (!fixed[b]) { row0[b] = rows + 1; rows += 6; }
  if (slack) slack->assign(nb, 0);
  if (rows == 0) return 0;
  int k = m.settings.pyramid_facets;
  double mu = m.settings.friction, L = m.length;
  std::vector<int> ia = {0}, ja = {0};
  std::vector<double> ar = {0};
  int col = 0;
  auto put = [&](int body, const Vec3& at, const Vec3& g, double sign) {
    Vec3 mo = (at - B.list[body].com).cross(g) / L;
    for (int r = 0; r < 3; ++r) {
      if (g[r] != 0) { ia.push_back(row0[body] + r); ja.push_back(col); ar.push_back(sign * g[r]); }
      if (mo[r] != 0) { ia.push_back(row0[body] + 3 + r); ja.push_back(col); ar.push_back(sign * mo[r]); }
    }
  };
  for (int b = 0; b < nb; ++b) {
    if (fixed[b]) continue;
    for (const auto& tc : B.list[b].touches) {
      if (!fixed[tc.body] && tc.body < b) continue;   // a pair of free bodies: once, from the smaller
      Vec3 u = tc.n().unitOrthogonal(), v = tc.n().cross(u);
      bool grips = std::fabs(tc.n().dot(m.up)) >= kGripCos;   // a side contact pushes but does not grip
      for (int j = 0; j < (grips ? k : 1); ++j) {
        double phi = 2 * M_PI * j / k;
        Vec3 g = tc.n() + (grips ? mu : 0.0) * (std::cos(phi) * u + std::sin(phi) * v);
        ++col;
        put(b, tc.at(), g, 1);
        if (!fixed[tc.body]) put(tc.body, tc.at(), g, -1);
      }
    }
  }
  int contact_cols = col;
  glp_prob* lp = glp_create_prob();
  glp_set_obj_dir(lp, GLP_MIN);
  glp_add_rows(lp, rows);
  glp_add_cols(lp, contact_cols + 2 * rows);
  for (int c = 1; c <= contact_cols + 2 * rows; ++c) {
    glp_set_col_bnds(lp, c, GLP_LO, 0, 0);
    glp_set_obj_coef(lp, c, c > contact_cols ? 1 : 0);
  }
  for (int r = 1; r <= rows; ++r) {   // slack columns: +s and -s of every row
    ia.push_back(r); ja.push_back(contact_cols + 2 * r - 1); ar.push_back(1);
    ia.push_back(r); ja.push_back(contact_cols + 2 * r); ar.push_back(-1);
  }
  glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
  glp_smcp parm;
  glp_init_smcp(&parm);
  parm.msg_lev = GLP_MSG_OFF;
  double worst = 0;
  for (const Vec3& down : downs) {
    for (int b = 0; b < nb; ++b) {
      if (fixed[b]) continue;
      for (int r = 0; r < 3; ++r) glp_set_row_bnds(lp, row0[b] + r, GLP_FX, -B.list[b].mass * down[r], 0);
      for (int r = 3; r < 6; ++r) glp_set_row_bnds(lp, row0[b] + r, GLP_FX, 0, 0);
    }
    if (&down == &downs[0]) {   // a feasible first basis: one slack per row (+s or -s by the sign)
      for (int r = 1; r <= rows; ++r) {
        double rhs = glp_get_row_lb(lp, r);
        glp_set_row_stat(lp, r, GLP_NS);
        glp_set_col_stat(lp, contact_cols + 2 * r - 1, rhs >= 0 ? GLP_BS : GLP_NL);
        glp_set_col_stat(lp, contact_cols + 2 * r, rhs >= 0 ? GLP_NL : GLP_BS);
      }
      for (int c = 1; c <= contact_cols; ++c) glp_set_col_stat(lp, c, GLP_NL);
    }
    parm.meth = &down == &downs[0] ? GLP_PRIMAL : GLP_DUALP;   // then warm: the costs stay, the basis is dual feasible
    int rc = glp_simplex(lp, &parm);
    double obj = rc == 0 && glp_get_status(lp) == GLP_OPT ? glp_get_obj_val(lp) : 1;
    worst = std::max(worst, obj);
    if (slack)
      for (int b = 0; b < nb; ++b) {
        if (fixed[b]) continue;
        double s = 0;
        for (int r = 0; r < 6; ++r)
          s += glp_get_col_prim(lp, contact_cols + 2 * (row0[b] + r) - 1) + glp_get_col_prim(lp, contact_cols + 2 * (row0[b] + r));
        (*slack)[b] = std::max((*slack)[b], rc == 0 ? s : 1.0);
      }
  }
  glp_delete_prob(lp);
  return worst;
}

}  // namespace asmplan::constraints::detail
