// The counter must be able to fail: otherwise a zero count proves nothing.
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "support/alloc_counter.hpp"
#include "support/catch.hpp"

TEST_CASE("the allocation counter sees operator new, std::vector and Eigen heap matrices",
          "[realtime][self-test]") {
  using forcesense::test::AllocationCounter;
  SECTION("operator new") {
    const AllocationCounter counter;
    auto p = std::make_unique<double>(1.0);
    forcesense::test::escape(p.get());
    CHECK(counter.count() >= 1);
    CHECK(*p == 1.0);
  }
  SECTION("std::vector growth") {
    const AllocationCounter counter;
    std::vector<int> v(100, 1);
    forcesense::test::escape(v.data());
    CHECK(counter.count() >= 1);
    CHECK(v.size() == 100);
  }
  SECTION("a dynamic Eigen matrix") {
    if (!forcesense::test::allocations_counted_via_malloc()) {
      WARN("sanitizer build: only operator new is counted; Eigen's malloc is not");
      return;
    }
    Eigen::internal::set_is_malloc_allowed(true);
    const AllocationCounter counter;
    const Eigen::MatrixXd m = Eigen::MatrixXd::Identity(20, 20);
    forcesense::test::escape(m.data());
    CHECK(counter.count() >= 1);
    CHECK(m.trace() == 20.0);
  }
  SECTION("fixed-size Eigen arithmetic allocates nothing") {
    const AllocationCounter counter;
    Eigen::Matrix<double, 6, 7> J = Eigen::Matrix<double, 6, 7>::Random();
    const Eigen::Matrix<double, 7, 1> tau = J.transpose() * Eigen::Matrix<double, 6, 1>::Ones();
    CHECK(counter.count() == 0);
    CHECK(tau.allFinite());
  }
}
