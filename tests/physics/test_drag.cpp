// Drag models (physics.md §4, SABAT Eq. 3).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "sabat/physics/drag.hpp"

namespace sp = sabat::physics;

namespace {
constexpr double kRho = 1.2, kMu = 1.8e-5, kG = 9.8, kA = 100.0, kA0 = 50.0;
const double kD = std::sqrt(4.0 * kA / 3.14159265358979323846);

sp::DragParams with_model(sp::DragModel m) {
  sp::DragParams p;
  p.model = m;
  return p;
}
}  // namespace

TEST(Drag, ParseAndNameRoundTrip) {
  for (sp::DragModel m : {sp::DragModel::Constant, sp::DragModel::Variable,
                          sp::DragModel::VariableSaturating, sp::DragModel::PerAxis}) {
    EXPECT_EQ(sp::parse_drag_model(sp::to_string(m)), m);
  }
  try {
    sp::parse_drag_model("sphere");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("sphere"), std::string::npos);
    EXPECT_NE(msg.find("variable-saturating"), std::string::npos);
    EXPECT_NE(msg.find("per-axis"), std::string::npos);
  }
}

// |D| = 1/2 rho u^2 A C_d exactly, along -v_rel.
TEST(Drag, ConstantModelIsTextbookAndOpposesRelativeVelocity) {
  const sp::DragParams p = with_model(sp::DragModel::Constant);
  const Eigen::Vector3d v(3.0, -4.0, 12.0);  // |v| = 13
  const sp::DragResult r = sp::drag_force(p, v, kRho, kMu, kG, kA, kA0, kD);
  EXPECT_DOUBLE_EQ(r.cd, 0.45);
  EXPECT_NEAR(r.force_enu.norm(), 0.5 * kRho * 169.0 * kA * 0.45, 1e-10);
  EXPECT_NEAR(r.force_enu.normalized().dot(v.normalized()), -1.0, 1e-14);
}

// Hand computation (independent, in double precision): d = 11.2837917 m,
// Fr = 5/sqrt(9.8 d) = 0.4754769, Rn = 1.2*5*d/1.8e-5 = 3.761264e6,
// C_d = 0.2 (19.8/Fr)(1.5e7/Rn + 0.86e-7 Rn) 100/50^1.5 = 10.15636059.
// At u = 20 m/s: 1.349127843.
TEST(Drag, Eq3AtAHandComputedPoint) {
  const sp::DragParams p;
  EXPECT_NEAR(sp::variable_cd(p, 5.0, kRho, kMu, kG, kA, kA0, kD), 10.156360588, 1e-8);
  EXPECT_NEAR(sp::variable_cd(p, 20.0, kRho, kMu, kG, kA, kA0, kD), 1.3491278427, 1e-9);
}

TEST(Drag, SaturatingModelCapsAtFitzValue) {
  const sp::DragParams sat = with_model(sp::DragModel::VariableSaturating);
  const sp::DragParams var = with_model(sp::DragModel::Variable);
  const Eigen::Vector3d v(0.0, 0.0, 5.0);
  const sp::DragResult rs = sp::drag_force(sat, v, kRho, kMu, kG, kA, kA0, kD);
  const sp::DragResult rv = sp::drag_force(var, v, kRho, kMu, kG, kA, kA0, kD);
  EXPECT_DOUBLE_EQ(rs.cd, 1.6);
  EXPECT_NEAR(rv.cd, 10.156360588, 1e-8);
  EXPECT_NEAR(rs.force_enu.z(), -0.5 * kRho * 25.0 * kA * 1.6, 1e-9);
  // Above the cap's range the models coincide.
  const Eigen::Vector3d fast(0.0, 0.0, 20.0);
  EXPECT_NEAR(sp::drag_force(sat, fast, kRho, kMu, kG, kA, kA0, kD).cd, 1.3491278427, 1e-9);
}

TEST(Drag, NonSaturatingModelIsFiniteAtRest) {
  const sp::DragParams p = with_model(sp::DragModel::Variable);
  for (double u : {0.0, 1e-12, 1e-3, p.u_floor}) {
    const sp::DragResult r =
        sp::drag_force(p, Eigen::Vector3d(u, 0.0, 0.0), kRho, kMu, kG, kA, kA0, kD);
    EXPECT_TRUE(std::isfinite(r.cd)) << u;
    EXPECT_TRUE(r.force_enu.allFinite()) << u;
    EXPECT_LE(std::abs(r.force_enu.x()),
              0.5 * kRho * p.u_floor * p.u_floor * kA * r.cd * (1 + 1e-12));
  }
  EXPECT_EQ(sp::drag_force(p, Eigen::Vector3d::Zero(), kRho, kMu, kG, kA, kA0, kD).force_enu,
            Eigen::Vector3d::Zero());
}

// Each component depends only on the velocity component along its axis.
TEST(Drag, PerAxisComponentsAreIndependent) {
  const sp::DragParams p = with_model(sp::DragModel::PerAxis);
  const sp::DragResult a =
      sp::drag_force(p, Eigen::Vector3d(20.0, -5.0, 0.3), kRho, kMu, kG, kA, kA0, kD);
  const sp::DragResult b =
      sp::drag_force(p, Eigen::Vector3d(20.0, 7.0, -6.0), kRho, kMu, kG, kA, kA0, kD);
  EXPECT_DOUBLE_EQ(a.force_enu.x(), b.force_enu.x());
  EXPECT_NEAR(a.force_enu.x(), -0.5 * kRho * 400.0 * kA * 1.3491278427, 1e-6);
  EXPECT_NEAR(a.force_enu.y(), 0.5 * kRho * 25.0 * kA * 1.6, 1e-9);  // capped, opposes -5
  EXPECT_DOUBLE_EQ(a.cd, 1.6);                                       // vertical axis' C_d
  EXPECT_LT(a.force_enu.z(), 0.0);
  EXPECT_GT(b.force_enu.z(), 0.0);
}

// The terminal ascent at launch: with a constant C_d the balance
// 1/2 rho u^2 A C_d = F gives u = sqrt(2 F / (rho A C_d)) exactly; with Eq. 3
// the drag at the returned speed equals the lift. Bisection to 1e-9 relative
// in u: tolerance 1e-8 relative.
TEST(Drag, LaunchTerminalSpeedBalancesTheLift) {
  const double F = 8000.0;  // [N] ~ 800 kg of free lift
  sp::DragParams c = with_model(sp::DragModel::Constant);
  c.cd_constant = 0.45;
  const sp::LaunchDrag lc = sp::launch_drag(c, F, kRho, kMu, kG, kA, kD);
  EXPECT_NEAR(lc.u_mps, std::sqrt(2.0 * F / (kRho * kA * 0.45)), 1e-8 * lc.u_mps);
  EXPECT_DOUBLE_EQ(lc.cd, 0.45);
  for (sp::DragModel m :
       {sp::DragModel::Variable, sp::DragModel::VariableSaturating, sp::DragModel::PerAxis}) {
    const sp::DragParams p = with_model(m);
    const sp::LaunchDrag l = sp::launch_drag(p, F, kRho, kMu, kG, kA, kD);
    EXPECT_NEAR(l.cd, sp::model_cd(p, l.u_mps, kRho, kMu, kG, kA, kA, kD), 1e-12);
    EXPECT_NEAR(0.5 * kRho * l.u_mps * l.u_mps * kA * l.cd, F, 1e-7 * F) << sp::to_string(m);
  }
}
