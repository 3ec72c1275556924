// The IRB 1600-6/1.2's collision primitives, include/parry/irb1600_collision.hpp.
#include "parry/irb1600_collision.hpp"

namespace parry {

int irb1600_6_12_primitives(LinkPrimitive out[kIrb1600PrimitiveCount]) {
    struct Row {
        int link;
        PrimitiveKind kind;
        double p0[3], p1[3], radius, half[3];
    };
    // Link frames; boxes are axis-aligned in their link frame (identity rotation).
    static constexpr Row kRows[kIrb1600PrimitiveCount] = {
        {0, PrimitiveKind::kBox, {-0.052, 0.0, 0.086}, {0.0, 0.0, 0.0}, 0.0, {0.336, 0.245, 0.086}},
        {1, PrimitiveKind::kBox, {0.026, 0.015, 0.388}, {0.0, 0.0, 0.0}, 0.0, {0.292, 0.18, 0.266}},
        {2, PrimitiveKind::kCapsule, {0.0, -0.18, 0.0}, {0.0, -0.18, 0.45}, 0.125, {0.0, 0.0, 0.0}},
        {3,
         PrimitiveKind::kCapsule,
         {-0.06, 0.035, -0.020000000000000028},
         {0.18, 0.035, -0.019999999999999973},
         0.17,
         {0.0, 0.0, 0.0}},
        {4, PrimitiveKind::kBox, {0.157, 0.0, 0.0}, {0.0, 0.0, 0.0}, 0.0, {0.143, 0.063, 0.056}},
        {5,
         PrimitiveKind::kCapsule,
         {0.0, 0.007, -1.5543122344752192e-18},
         {0.0, -0.007, 1.5543122344752192e-18},
         0.056,
         {0.0, 0.0, 0.0}},
        {6,
         PrimitiveKind::kCapsule,
         {-0.04, 0.0, -3.8857805861880483e-18},
         {-0.0049999999999999975, 0.0, 3.8857805861880483e-18},
         0.027,
         {0.0, 0.0, 0.0}},
    };
    for (int i = 0; i < kIrb1600PrimitiveCount; ++i) {
        const Row& r = kRows[i];
        LinkPrimitive& p = out[i];
        p = LinkPrimitive{};
        p.link = r.link;
        p.kind = r.kind;
        p.p0 = Eigen::Vector3d(r.p0[0], r.p0[1], r.p0[2]);
        p.p1 = Eigen::Vector3d(r.p1[0], r.p1[1], r.p1[2]);
        p.radius = r.radius;
        p.half = Eigen::Vector3d(r.half[0], r.half[1], r.half[2]);
    }
    return kIrb1600PrimitiveCount;
}

}  // namespace parry
