// Writes the small .npy inputs of the `clothmix ica` end-to-end tests (tests/cli/ica.cmake):
//   mixture.npy (24 × 800, five known sources), nan.npy (a NaN entry), one_row.npy (1 × 100),
//   rank3.npy (20 × 100 of rank 3).
#include <cmath>
#include <limits>
#include <string>

#include "clothmix/io/npy.hpp"
#include "ica/synthetic.hpp"

int main(int argc, char** argv) {
  using namespace clothmix::ica::testing;
  if (argc != 2) return 2;
  const std::string dir = argv[1];
  Eigen::MatrixXd x = random_mixing(24, 5, 3) * five_sources(800, 4);
  clothmix::io::write_npy_matrix(dir + "/mixture.npy", x);
  x(5, 7) = std::numeric_limits<double>::quiet_NaN();
  clothmix::io::write_npy_matrix(dir + "/nan.npy", x);
  clothmix::io::write_npy_matrix(dir + "/one_row.npy", gaussian(1, 100, 1.0, 5));
  clothmix::io::write_npy_matrix(dir + "/rank3.npy",
                                 random_mixing(20, 3, 6) * gaussian(3, 100, 1.0, 7));
  return 0;
}
