#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "integrators/cvodes.hpp"
#include "integrators/integrator.hpp"
#include "integrators/rk4.hpp"
#include "problem/model/robot.hpp"
#include "problem/ocp/robot_dynamics.hpp"
#include "tests/integrators/test_systems.hpp"

namespace tb::test_factory {
namespace {

TEST(IntegratorFactory, CreatesRk4WithItsSubsteps) {
  IntegratorOptions o;
  o.rk4_substeps = 3;
  const auto integ = create_integrator("rk4", o);
  ASSERT_NE(integ, nullptr);
  EXPECT_EQ(integ->name(), "rk4");
  EXPECT_TRUE(integ->has_second_derivatives());
  const auto* rk4 = dynamic_cast<const Rk4Integrator*>(integ.get());
  ASSERT_NE(rk4, nullptr);
  EXPECT_EQ(rk4->substeps(), 3);

  // Same numbers as a directly constructed RK4 with 3 substeps.
  const RobotDynamics robot(paper_robot(), true);
  Rk4Integrator direct(3);
  Vec6 a, b;
  integ->step(robot, test::robot_state(), test::robot_input(), 0.025, a, nullptr);
  direct.step(robot, test::robot_state(), test::robot_input(), 0.025, b, nullptr);
  EXPECT_EQ(a, b);

  o.rk4_substeps = 0;
  EXPECT_THROW(create_integrator("rk4", o), std::invalid_argument);
}

TEST(IntegratorFactory, CreatesCvodesWithItsTolerances) {
  IntegratorOptions o;
  o.rtol = 1e-9;
  o.atol = 1e-11;
  o.max_steps = 500;
  const auto integ = create_integrator("cvodes", o);
  ASSERT_NE(integ, nullptr);
  EXPECT_EQ(integ->name(), "cvodes");
  EXPECT_FALSE(integ->has_second_derivatives());
  const auto* cv = dynamic_cast<const CvodesIntegrator*>(integ.get());
  ASSERT_NE(cv, nullptr);
  EXPECT_EQ(cv->options().rtol, 1e-9);
  EXPECT_EQ(cv->options().atol, 1e-11);
  EXPECT_EQ(cv->options().max_steps, 500);

  const test::LinearDynamics lin;
  Vec6 xn, exact;
  Mat69 J, J_exact;
  lin.exact(test::robot_state(), test::robot_input(), 0.025, exact, J_exact);
  integ->step(lin, test::robot_state(), test::robot_input(), 0.025, xn, &J);
  EXPECT_LT(test::rel_err(xn, exact), 1e-7);
  EXPECT_LT(test::rel_err(J, J_exact), 1e-6);  // the sensitivities at the options' tolerances too
}

TEST(IntegratorFactory, UnknownNameThrowsNamingIt) {
  try {
    create_integrator("euler");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'euler'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rk4"), std::string::npos) << msg;
    EXPECT_NE(msg.find("cvodes"), std::string::npos) << msg;
  }
  EXPECT_THROW(create_integrator(""), std::invalid_argument);
  EXPECT_THROW(create_integrator("RK4"), std::invalid_argument);  // names are exact
}

}  // namespace
}  // namespace tb::test_factory
