// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The tests read PCL's clouds with the examples' PCD reader.
#include <io/pcd.hpp>

namespace handpose::test {
using io::Pcd;
using io::read_pcd;
}  // namespace handpose::test
