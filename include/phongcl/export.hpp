// PHONGCL_API marks what libphongcl exports. The library is built with hidden visibility
// (-fvisibility=hidden), so everything without it stays internal to the library.
#pragma once

#if defined(_WIN32)
#define PHONGCL_API
#else
#define PHONGCL_API __attribute__((visibility("default")))
#endif
