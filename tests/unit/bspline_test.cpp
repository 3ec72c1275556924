// The shared B-spline against independent oracles: Cox-de Boor basis functions evaluated from
// their recursive definition, and finite differences for the derivatives.
#include <gtest/gtest.h>

#include <random>

#include "parry/bspline.hpp"

namespace {

using parry::BsplineView;
using parry::JointVector;
using parry::kJointCount;

double cox_de_boor(int i, int p, double u, int degree, int count) {
    auto knot = [&](int j) { return parry::clamped_uniform_knot(j, degree, count); };
    if (p == 0) {
        const bool last_span = u >= 1.0 && knot(i + 1) >= 1.0 && knot(i) < 1.0;
        return ((knot(i) <= u && u < knot(i + 1)) || last_span) ? 1.0 : 0.0;
    }
    double value = 0.0;
    const double left = knot(i + p) - knot(i);
    const double right = knot(i + p + 1) - knot(i + 1);
    if (left > 0.0) value += (u - knot(i)) / left * cox_de_boor(i, p - 1, u, degree, count);
    if (right > 0.0) value += (knot(i + p + 1) - u) / right * cox_de_boor(i + 1, p - 1, u, degree, count);
    return value;
}

struct RandomSpline {
    double points[parry::kMaxSplineControlPoints][kJointCount];
    BsplineView view;
};

RandomSpline random_spline(std::mt19937& rng, int degree, int count, double duration) {
    std::uniform_real_distribution<double> value(-2.0, 2.0);
    RandomSpline s{};
    for (int i = 0; i < count; ++i)
        for (int j = 0; j < kJointCount; ++j) s.points[i][j] = value(rng);
    s.view = BsplineView{degree, count, s.points, duration};
    return s;
}

TEST(Bspline, MatchesCoxDeBoorDefinition) {
    std::mt19937 rng(7);
    for (int degree = 1; degree <= 5; ++degree) {
        for (int count = degree + 1; count <= degree + 9; ++count) {
            const RandomSpline s = random_spline(rng, degree, count, 1.7);
            for (int k = 0; k <= 50; ++k) {
                const double u = k / 50.0;
                JointVector expected = JointVector::Zero();
                for (int i = 0; i < count; ++i) {
                    expected += cox_de_boor(i, degree, u, degree, count) * Eigen::Map<const JointVector>(s.points[i]);
                }
                const JointVector got = parry::evaluate(s.view, u * 1.7);
                EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-12) << degree << " " << count << " " << u;
            }
        }
    }
}

TEST(Bspline, DerivativesMatchFiniteDifferences) {
    std::mt19937 rng(11);
    for (int degree = 3; degree <= 5; ++degree) {
        const RandomSpline s = random_spline(rng, degree, degree + 6, 0.8);
        const double h = 1e-6;
        for (int k = 1; k < 40; ++k) {
            const double t = 0.8 * k / 40.0 + 1e-4;  // keep off knots for a clean difference
            for (int order = 1; order <= 3; ++order) {
                const JointVector numeric =
                    (parry::evaluate(s.view, t + h, order - 1) - parry::evaluate(s.view, t - h, order - 1)) / (2 * h);
                const JointVector analytic = parry::evaluate(s.view, t, order);
                EXPECT_LT((numeric - analytic).cwiseAbs().maxCoeff(), 1e-4 * (1.0 + analytic.cwiseAbs().maxCoeff()))
                    << "degree " << degree << " order " << order << " t " << t;
            }
        }
    }
}

TEST(Bspline, ClampedEndsInterpolateAndRestWhenPointsRepeat) {
    double points[8][kJointCount] = {};
    for (int i = 0; i < 8; ++i)
        for (int j = 0; j < kJointCount; ++j) points[i][j] = (i < 4) ? 0.1 * j : 1.0 + 0.1 * j;
    const BsplineView s{3, 8, points, 0.5};
    EXPECT_LT((parry::evaluate(s, 0.0) - Eigen::Map<const JointVector>(points[0])).norm(), 1e-15);
    EXPECT_LT((parry::evaluate(s, 0.5) - Eigen::Map<const JointVector>(points[7])).norm(), 1e-15);
    for (int order = 1; order <= 2; ++order) {
        EXPECT_LT(parry::evaluate(s, 0.0, order).norm(), 1e-12);
        EXPECT_LT(parry::evaluate(s, 0.5, order).norm(), 1e-12);
    }
}

TEST(Bspline, InvalidViewEvaluatesToZeroInsteadOfReadingGarbage) {
    const BsplineView empty{};
    EXPECT_EQ(parry::evaluate(empty, 0.3), JointVector::Zero());
    double points[2][kJointCount] = {};
    const BsplineView too_few{3, 2, points, 1.0};
    EXPECT_EQ(parry::evaluate(too_few, 0.3), JointVector::Zero());
}

}  // namespace
