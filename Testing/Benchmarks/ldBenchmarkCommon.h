// SPDX-License-Identifier: BSD-3-Clause
// Command-line helpers shared by the benchmark programs.
#ifndef ldBenchmarkArgs_h
#define ldBenchmarkArgs_h

#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace ldbench
{
/// "64,128,256" -> { 64, 128, 256 } (an item that is not a number reads as 0).
inline std::vector<int> ParseIntList(const char* text)
{
  std::vector<int> values;
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ','))
  {
    values.push_back(std::atoi(item.c_str()));
  }
  return values;
}
}

#endif
