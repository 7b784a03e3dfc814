// How the tool reports (docs/cli.md): every error in one line "phongcl: <message>" on
// stderr, every file it wrote in a line "wrote ..." on stdout.
#pragma once

#include <cstdarg>
#include <cstdio>
#include <string>

#include "mpi_render.hpp"

namespace phongcl::tool {

// Who meets an error: this process alone (a rank's own frame or band, or no MPI job), or
// every rank of the job alike (a bad option, a missing file), which rank 0 alone prints.
enum class MetBy { this_rank, every_rank };

inline void report_error(const MpiJob& job, const std::string& message,
                         MetBy met_by = MetBy::this_rank) {
  if (met_by == MetBy::every_rank && job.rank() != 0) return;
  std::fprintf(stderr, "phongcl: %s\n", message.c_str());
}

// "wrote " and what `format` makes of the rest, as printf.
__attribute__((format(printf, 1, 2))) inline void report_written(const char* format, ...) {
  std::fputs("wrote ", stdout);
  std::va_list arguments;
  va_start(arguments, format);
  std::vprintf(format, arguments);
  va_end(arguments);
  std::fputc('\n', stdout);
}

}  // namespace phongcl::tool
