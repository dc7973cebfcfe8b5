// Iteration data of the interior-point QP (backends/sqp/sqp_qp_iterate.hpp).
#include "backends/sqp/sqp_qp_iterate.hpp"

#include <initializer_list>

namespace tb::sqp {

void QpIterate::set_zero(int n, int m) {
  for (Eigen::VectorXd* v : {&d, &zl, &zu}) v->setZero(n);
  for (Eigen::VectorXd* v : {&y, &s, &zsl, &zsu, &p, &q, &zp, &zq}) v->setZero(m);
}

void QpIterate::resize(int n, int m) {
  for (Eigen::VectorXd* v : {&d, &zl, &zu}) v->resize(n);
  for (Eigen::VectorXd* v : {&y, &s, &zsl, &zsu, &p, &q, &zp, &zq}) v->resize(m);
}

void QpIterate::add_scaled(double a, const QpIterate& dir) {
  d += a * dir.d;
  y += a * dir.y;
  zl += a * dir.zl;
  zu += a * dir.zu;
  s += a * dir.s;
  zsl += a * dir.zsl;
  zsu += a * dir.zsu;
  p += a * dir.p;
  q += a * dir.q;
  zp += a * dir.zp;
  zq += a * dir.zq;
}

void QpResiduals::resize(int n, int m) {
  for (Eigen::VectorXd* v : {&Hd, &Aty, &rd}) v->resize(n);
  for (Eigen::VectorXd* v : {&Ad, &ry, &rs, &rp, &rq}) v->resize(m);
}

void QpNewtonDiagonals::resize(int n, int m) {
  Sd.resize(n);
  for (Eigen::VectorXd* v : {&Ss_inv, &Sp_inv, &Sq_inv}) v->resize(m);
}

}  // namespace tb::sqp
