// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraError.h"
#include "obscuraTestErrors.h"
#include "obscuraViewpointSphere.h"
#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <set>

using obscura::ViewpointSphere;

class ViewpointSphereCounts : public ::testing::TestWithParam<int>
{};

TEST_P(ViewpointSphereCounts, IsASubdividedIcosahedron)
{
  const int             count = GetParam();
  const ViewpointSphere sphere(count);
  ASSERT_EQ(sphere.Size(), count);
  // Euler: a triangulated sphere has F = 2V - 4 faces and E = 3V - 6 edges.
  EXPECT_EQ(static_cast<int>(sphere.Triangles().size()), 2 * count - 4);
  int        edges = 0, fives = 0;
  glm::dvec3 sum(0.0);
  for (int i = 0; i < count; ++i)
  {
    EXPECT_NEAR(glm::length(sphere.Direction(i)), 1.0, 1e-14);
    const auto & n = sphere.Neighbours(i);
    edges += static_cast<int>(n.size());
    fives += n.size() == 5;
    EXPECT_TRUE(n.size() == 5 || n.size() == 6) << i;
    for (int j : n) // adjacency is symmetric
    {
      const auto & back = sphere.Neighbours(j);
      EXPECT_TRUE(std::find(back.begin(), back.end(), i) != back.end());
    }
    // Central symmetry: the opposite direction is a viewpoint too.
    const int a = sphere.Antipode(i);
    EXPECT_NEAR(glm::length(sphere.Direction(a) + sphere.Direction(i)), 0.0, 1e-12);
    EXPECT_EQ(sphere.Antipode(a), i);
    sum += sphere.Direction(i);
  }
  EXPECT_EQ(edges / 2, 3 * count - 6);
  EXPECT_EQ(fives, 12); // only the icosahedron's own vertices have five neighbours
  EXPECT_NEAR(glm::length(sum), 0.0, 1e-11);
}

INSTANTIATE_TEST_SUITE_P(AllCounts, ViewpointSphereCounts, ::testing::Values(12, 42, 162, 642, 2562));

TEST(ViewpointSphere, OrderIsDeterministicAndNested)
{
  const ViewpointSphere a(162), b(162), coarse(42);
  for (int i = 0; i < 162; ++i)
    EXPECT_EQ(a.Direction(i), b.Direction(i)); // bitwise the same
  for (int i = 0; i < 42; ++i)                 // each level keeps the coarser level's viewpoints first
    EXPECT_EQ(a.Direction(i), coarse.Direction(i));
}

TEST(ViewpointSphere, StepShrinksWithCount)
{
  // The icosahedron's edge subtends atan(2) = 63.43 degrees; each subdivision roughly halves it.
  EXPECT_NEAR(ViewpointSphere(12).MaxNeighbourAngle(), std::atan(2.0), 1e-12);
  double previous = ViewpointSphere(12).MaxNeighbourAngle();
  for (int c : { 42, 162, 642, 2562 })
  {
    const double step = ViewpointSphere(c).MaxNeighbourAngle();
    EXPECT_LT(step, 0.7 * previous) << c;
    EXPECT_GT(step, 0.4 * previous) << c;
    previous = step;
  }
}

TEST(ViewpointSphere, NearestFindsEachViewpoint)
{
  const ViewpointSphere s(642);
  for (int i = 0; i < s.Size(); i += 7)
    EXPECT_EQ(s.Nearest(3.0 * s.Direction(i)), i);
}

TEST(ViewpointSphere, RejectsOtherCounts)
{
  EXPECT_ONE_LINE_ERROR(ViewpointSphere(100));
  EXPECT_ONE_LINE_ERROR(ViewpointSphere(0));
}
