// What the machine can hold: a scene whose estimated memory exceeds it is refused before it is
// built (a run that exhausts the memory is killed without a message); what a run holds.
#pragma once

#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace blastfield::io {

// This process's resident memory now, and its peak since it started, bytes (Linux).
inline double resident_bytes() {
  long pages = 0, resident = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return double(resident) * double(sysconf(_SC_PAGE_SIZE));
}
inline double peak_resident_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return 1024.0 * double(usage.ru_maxrss);  // kB on Linux
}

inline double physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? double(pages) * double(page) : 8.0 * (1ull << 30);
}

// "" when `bytes` fit in 80% of the memory, else the phrase for an InputError:
// "about 41 GiB, more than this machine's 24 GiB allow".
inline std::string memory_problem(double bytes) {
  const double limit = 0.8 * physical_memory_bytes();
  if (bytes <= limit) return "";
  const auto gib = [](double b) { return std::to_string(long(std::ceil(b / (1ull << 30)))); };
  return "about " + gib(bytes) + " GiB, more than the " + gib(limit) + " GiB (80% of this " +
         "machine's memory) a run may use";
}

}  // namespace blastfield::io
