#pragma once
// NumPy .npy files (format versions 1.0–3.0): float32 and float64, little- or big-endian, C or
// Fortran order. Plain matrices (rows, cols) and motions (F, V, 3).
#include <istream>
#include <ostream>
#include <string>

#include "clothmix/core/types.hpp"

namespace clothmix::io {

/// Reads a 2-D array as a double matrix of the same shape (rows, cols). A 1-D array reads as a
/// column. Throws FormatError for other ranks or dtypes, a bad header, or a truncated payload.
Eigen::MatrixXd read_npy_matrix(const std::string& path);
Eigen::MatrixXd read_npy_matrix(std::istream& in, const std::string& name);

/// Writes a matrix as a 2-D C-order array (rows, cols), float64 (or float32 when asked).
void write_npy_matrix(const std::string& path, const Eigen::Ref<const Eigen::MatrixXd>& m,
                      bool float32 = false);
void write_npy_matrix(std::ostream& out, const Eigen::Ref<const Eigen::MatrixXd>& m,
                      bool float32 = false);

/// Reads a motion stored as (F, V, 3) into a 3V × F matrix.
Frames read_npy_frames(const std::string& path);
Frames read_npy_frames(std::istream& in, const std::string& name);

/// Writes a 3V × F matrix as an (F, V, 3) array, float32 by default.
void write_npy_frames(const std::string& path, const Frames& x, bool float32 = true);
void write_npy_frames(std::ostream& out, const Frames& x, bool float32 = true);

}  // namespace clothmix::io
