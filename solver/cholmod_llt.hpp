#pragma once
// CHOLMOD's supernodal LLᵀ (through Eigen) with its pivot-ratio estimate (cholmod_rcond), which
// Eigen's wrapper keeps behind a protected member.  Shared by the linear static solve
// (stiffness.cpp) and the quasi-static secant iteration (quasi_static.cpp).
#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>

namespace ldem {

class CheckedLLT : public Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> {
 public:
  CheckedLLT() { cholmod().print = 0; }  // failures are reported by exception, not on stderr
  // min/max pivot of the factor (0 before a factorisation).
  [[nodiscard]] double pivot_ratio() {
    return m_cholmodFactor == nullptr ? 0.0 : cholmod_rcond(m_cholmodFactor, &cholmod());
  }
};

}  // namespace ldem
