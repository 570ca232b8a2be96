// SPDX-License-Identifier: BSD-3-Clause
#include "ldStepTuning.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

namespace ld
{

namespace
{
constexpr int Points = 1, Split = 3, Vector = 4, Fused = 5, Faces = 6;

std::mutex& MemoryMutex()
{
  static std::mutex m;
  return m;
}
std::map<std::string, StepChoice>& Memory()
{
  static std::map<std::string, StepChoice> m;
  return m;
}

// A key never holds the file's separators (device names come from drivers).
std::string Clean(const std::string& key)
{
  std::string k = key;
  for (char& ch : k)
  {
    ch = (ch == '\t' || ch == '\n' || ch == '\r') ? ' ' : ch;
  }
  return k;
}

// Every "key<TAB>choice" line that parses; the rest are dropped.
std::map<std::string, StepChoice> ReadFile(const std::string& path)
{
  std::map<std::string, StepChoice> entries;
  std::ifstream in(path);
  std::string line;
  while (in && std::getline(in, line))
  {
    const std::size_t tab = line.rfind('\t');
    StepChoice c;
    if (tab != std::string::npos && tab > 0 && StepChoice::Parse(line.substr(tab + 1), c))
    {
      entries[line.substr(0, tab)] = c;
    }
  }
  return entries;
}

// mkdir -p of the directories above path.
bool MakeParents(const std::string& path)
{
  for (std::size_t s = path.find('/', 1); s != std::string::npos; s = path.find('/', s + 1))
  {
    const std::string dir = path.substr(0, s);
    if (mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST)
    {
      return false;
    }
  }
  return true;
}
}

std::string StepChoice::ToString() const
{
  switch (this->Shape)
  {
    case Points:
      return "points";
    case Split:
      return "split";
    case Vector:
      return "vector";
    case Fused:
    case Faces:
    {
      std::string s = this->Shape == Faces ? "faces" : "fused";
      if (this->Steps > 0 || this->Rows > 0)
      {
        s += ":" + std::to_string(this->Steps);
      }
      if (this->Rows > 0)
      {
        s += ":" + std::to_string(this->Rows);
      }
      return s;
    }
    default:
      return "automatic";
  }
}

bool StepChoice::Parse(const std::string& text, StepChoice& c)
{
  StepChoice r;
  const std::size_t colon = text.find(':');
  const std::string name = text.substr(0, colon);
  if (name == "points" || name == "split" || name == "vector")
  {
    if (colon != std::string::npos)
    {
      return false;
    }
    r.Shape = name == "points" ? Points : (name == "split" ? Split : Vector);
    c = r;
    return true;
  }
  if (name != "fused" && name != "faces")
  {
    return false;
  }
  r.Shape = name == "faces" ? Faces : Fused;
  if (colon != std::string::npos)
  {
    // fused:STEPS[:ROWS] (faces the same), STEPS 0 (the rule's) or 2..16, ROWS 0 (the rule's) or 1..4096.
    std::istringstream in(text.substr(colon + 1));
    char sep = 0;
    if (!(in >> r.Steps) || (r.Steps != 0 && (r.Steps < 2 || r.Steps > 16)))
    {
      return false;
    }
    if (in >> sep)
    {
      if (sep != ':' || !(in >> r.Rows) || r.Rows < 0 || r.Rows > 4096)
      {
        return false;
      }
    }
    std::string rest;
    in.clear();
    if (in >> rest)
    {
      return false;
    }
  }
  c = r;
  return true;
}

namespace StepTuning
{

std::string CachePath()
{
  if (const char* v = std::getenv(CacheVariable))
  {
    const std::string s = v;
    return (s.empty() || s == "off") ? std::string() : s;
  }
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"))
  {
    if (xdg[0] == '/')
    {
      return std::string(xdg) + "/LightDiffusion/step-kernels.txt";
    }
  }
  if (const char* home = std::getenv("HOME"))
  {
    if (home[0] == '/')
    {
      return std::string(home) + "/.cache/LightDiffusion/step-kernels.txt";
    }
  }
  return std::string();
}

bool Lookup(const std::string& key, StepChoice& c)
{
  const std::string k = Clean(key);
  std::lock_guard<std::mutex> lock(MemoryMutex());
  auto found = Memory().find(k);
  if (found != Memory().end())
  {
    c = found->second;
    return true;
  }
  const std::string path = CachePath();
  if (path.empty())
  {
    return false;
  }
  const auto entries = ReadFile(path);
  auto f = entries.find(k);
  if (f == entries.end())
  {
    return false;
  }
  Memory()[k] = f->second;
  c = f->second;
  return true;
}

bool Store(const std::string& key, const StepChoice& c, std::string& error)
{
  const std::string k = Clean(key);
  std::lock_guard<std::mutex> lock(MemoryMutex());
  Memory()[k] = c;
  const std::string path = CachePath();
  if (path.empty())
  {
    return true;
  }
  auto entries = ReadFile(path);
  entries[k] = c;
  // A temporary in the same directory and a rename: a reader never sees half a file, and two
  // processes storing at once lose at most one of the two entries (measured again later).
  const std::string tmp = path + "." + std::to_string(static_cast<long>(getpid())) + ".tmp";
  if (!MakeParents(path))
  {
    error = "cannot create the directory of " + path + ": " + std::strerror(errno);
    return false;
  }
  {
    std::ofstream out(tmp, std::ios::trunc);
    for (const auto& e : entries)
    {
      out << e.first << '\t' << e.second.ToString() << '\n';
    }
    out.close();
    if (!out)
    {
      std::remove(tmp.c_str());
      error = "cannot write " + tmp;
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
  {
    error = "cannot rename " + tmp + " to " + path + ": " + std::strerror(errno);
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

void ClearMemory()
{
  std::lock_guard<std::mutex> lock(MemoryMutex());
  Memory().clear();
}

bool FromEnvironment(StepChoice& c, std::string& error)
{
  const char* v = std::getenv(OverrideVariable);
  if (!v || !v[0])
  {
    return false;
  }
  if (!StepChoice::Parse(v, c))
  {
    error = std::string(OverrideVariable) + "=\"" + v +
      "\" is not a step kernel: points, split, vector, fused, fused:STEPS, fused:STEPS:ROWS or faces in the forms of fused";
    return false;
  }
  return true;
}
}

} // namespace ld
