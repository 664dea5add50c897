// Evaluates the control model at hover through the installed headers; exits 0 when the hover
// thrust zeroes F_T.
#include <cstdio>

#include <Eigen/LU>  // determinant()

#include <helicontrol/model/control_model.hpp>

int main() {
  using namespace helicontrol;
  const auto p = HelicopterParameters<double>::nominal();
  if (!p.validate().ok()) return 1;
  Vec3<double> F_T;
  Mat3<double> J;
  const ModelStatus s = translational_dynamics(p, 0.0, Vec3<double>(p.m * p.g, 0.0, 0.0), &F_T, &J);
  std::printf("consumer: F_T at hover = [%g %g %g], det dF_T/du_t = %g\n", F_T(0), F_T(1), F_T(2), J.determinant());
  return (s == ModelStatus::kOk && F_T.norm() < 1e-12) ? 0 : 1;
}
