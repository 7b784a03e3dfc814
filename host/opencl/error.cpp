#include <algorithm>
#include <phongcl/error.hpp>
#include <string>
#include <utility>

namespace phongcl {

namespace {

// Length of the valid UTF-8 sequence of a printable character at text[i], or 0.
std::size_t printable_at(const std::string& text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char first = byte(i);
  if (first >= 0x20 && first < 0x7f) return 1;
  const std::size_t length = first >= 0xc2 && first <= 0xdf   ? 2
                             : first >= 0xe0 && first <= 0xef ? 3
                             : first >= 0xf0 && first <= 0xf4 ? 4
                                                              : 0;
  if (length == 0 || i + length > text.size()) return 0;
  for (std::size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xc0) != 0x80) return 0;
  }
  // Neither overlong nor a surrogate nor past U+10FFFF (the second byte's range).
  const unsigned char second = byte(i + 1);
  if ((first == 0xe0 && second < 0xa0) || (first == 0xed && second > 0x9f) ||
      (first == 0xf0 && second < 0x90) || (first == 0xf4 && second > 0x8f)) {
    return 0;
  }
  return length;
}

// Messages echo what they were given (file names, keys, numbers, a parser's excerpt): a
// byte that is not printable UTF-8 becomes \xNN, a run of more than 40 digits is cut to
// its first 20 and its length, and a message to 1000 bytes, so that no input can fill
// the terminal or send it control sequences. A build failure's message keeps its lines
// (its build log is the point of it).
std::string printable(const std::string& message, bool keep_lines) {
  std::string text;
  for (std::size_t i = 0; i < message.size();) {
    std::size_t digits = 0;
    while (i + digits < message.size() && message[i + digits] >= '0' &&
           message[i + digits] <= '9') {
      ++digits;
    }
    if (digits > 40) {
      text += message.substr(i, 20) + "...(" + std::to_string(digits) + " digits)";
      i += digits;
      continue;
    }
    if (digits > 0) {
      text += message.substr(i, digits);
      i += digits;
      continue;
    }
    const char c = message[i];
    const std::size_t length = printable_at(message, i);
    if (length > 0 || (keep_lines && (c == '\n' || c == '\t'))) {
      text += message.substr(i, std::max<std::size_t>(length, 1));
      i += std::max<std::size_t>(length, 1);
      continue;
    }
    static const char hex[] = "0123456789abcdef";
    const unsigned char byte = static_cast<unsigned char>(c);
    text += std::string("\\x") + hex[byte >> 4] + hex[byte & 15];
    ++i;
  }
  const std::size_t cap = 1000;
  if (!keep_lines && text.size() > cap) {
    std::size_t cut = cap;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xc0) == 0x80) --cut;
    text = text.substr(0, cut) + "...(" + std::to_string(text.size() - cut) + " bytes more)";
  }
  return text;
}

}  // namespace

Error::Error(const std::string& message, int opencl_code, std::string build_log)
    : std::runtime_error(printable(message, !build_log.empty())),
      opencl_code_(opencl_code),
      build_log_(std::move(build_log)) {}

std::string opencl_error_name(int opencl_code) {
  switch (opencl_code) {
#define PHONGCL_CASE(value, name) \
  case value:                     \
    return name
    PHONGCL_CASE(0, "CL_SUCCESS");
    PHONGCL_CASE(-1, "CL_DEVICE_NOT_FOUND");
    PHONGCL_CASE(-2, "CL_DEVICE_NOT_AVAILABLE");
    PHONGCL_CASE(-3, "CL_COMPILER_NOT_AVAILABLE");
    PHONGCL_CASE(-4, "CL_MEM_OBJECT_ALLOCATION_FAILURE");
    PHONGCL_CASE(-5, "CL_OUT_OF_RESOURCES");
    PHONGCL_CASE(-6, "CL_OUT_OF_HOST_MEMORY");
    PHONGCL_CASE(-7, "CL_PROFILING_INFO_NOT_AVAILABLE");
    PHONGCL_CASE(-8, "CL_MEM_COPY_OVERLAP");
    PHONGCL_CASE(-9, "CL_IMAGE_FORMAT_MISMATCH");
    PHONGCL_CASE(-10, "CL_IMAGE_FORMAT_NOT_SUPPORTED");
    PHONGCL_CASE(-11, "CL_BUILD_PROGRAM_FAILURE");
    PHONGCL_CASE(-12, "CL_MAP_FAILURE");
    PHONGCL_CASE(-13, "CL_MISALIGNED_SUB_BUFFER_OFFSET");
    PHONGCL_CASE(-14, "CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST");
    PHONGCL_CASE(-15, "CL_COMPILE_PROGRAM_FAILURE");
    PHONGCL_CASE(-16, "CL_LINKER_NOT_AVAILABLE");
    PHONGCL_CASE(-17, "CL_LINK_PROGRAM_FAILURE");
    PHONGCL_CASE(-18, "CL_DEVICE_PARTITION_FAILED");
    PHONGCL_CASE(-19, "CL_KERNEL_ARG_INFO_NOT_AVAILABLE");
    PHONGCL_CASE(-30, "CL_INVALID_VALUE");
    PHONGCL_CASE(-31, "CL_INVALID_DEVICE_TYPE");
    PHONGCL_CASE(-32, "CL_INVALID_PLATFORM");
    PHONGCL_CASE(-33, "CL_INVALID_DEVICE");
    PHONGCL_CASE(-34, "CL_INVALID_CONTEXT");
    PHONGCL_CASE(-35, "CL_INVALID_QUEUE_PROPERTIES");
    PHONGCL_CASE(-36, "CL_INVALID_COMMAND_QUEUE");
    PHONGCL_CASE(-37, "CL_INVALID_HOST_PTR");
    PHONGCL_CASE(-38, "CL_INVALID_MEM_OBJECT");
    PHONGCL_CASE(-39, "CL_INVALID_IMAGE_FORMAT_DESCRIPTOR");
    PHONGCL_CASE(-40, "CL_INVALID_IMAGE_SIZE");
    PHONGCL_CASE(-41, "CL_INVALID_SAMPLER");
    PHONGCL_CASE(-42, "CL_INVALID_BINARY");
    PHONGCL_CASE(-43, "CL_INVALID_BUILD_OPTIONS");
    PHONGCL_CASE(-44, "CL_INVALID_PROGRAM");
    PHONGCL_CASE(-45, "CL_INVALID_PROGRAM_EXECUTABLE");
    PHONGCL_CASE(-46, "CL_INVALID_KERNEL_NAME");
    PHONGCL_CASE(-47, "CL_INVALID_KERNEL_DEFINITION");
    PHONGCL_CASE(-48, "CL_INVALID_KERNEL");
    PHONGCL_CASE(-49, "CL_INVALID_ARG_INDEX");
    PHONGCL_CASE(-50, "CL_INVALID_ARG_VALUE");
    PHONGCL_CASE(-51, "CL_INVALID_ARG_SIZE");
    PHONGCL_CASE(-52, "CL_INVALID_KERNEL_ARGS");
    PHONGCL_CASE(-53, "CL_INVALID_WORK_DIMENSION");
    PHONGCL_CASE(-54, "CL_INVALID_WORK_GROUP_SIZE");
    PHONGCL_CASE(-55, "CL_INVALID_WORK_ITEM_SIZE");
    PHONGCL_CASE(-56, "CL_INVALID_GLOBAL_OFFSET");
    PHONGCL_CASE(-57, "CL_INVALID_EVENT_WAIT_LIST");
    PHONGCL_CASE(-58, "CL_INVALID_EVENT");
    PHONGCL_CASE(-59, "CL_INVALID_OPERATION");
    PHONGCL_CASE(-60, "CL_INVALID_GL_OBJECT");
    PHONGCL_CASE(-61, "CL_INVALID_BUFFER_SIZE");
    PHONGCL_CASE(-62, "CL_INVALID_MIP_LEVEL");
    PHONGCL_CASE(-63, "CL_INVALID_GLOBAL_WORK_SIZE");
    PHONGCL_CASE(-64, "CL_INVALID_PROPERTY");
    PHONGCL_CASE(-65, "CL_INVALID_IMAGE_DESCRIPTOR");
    PHONGCL_CASE(-66, "CL_INVALID_COMPILER_OPTIONS");
    PHONGCL_CASE(-67, "CL_INVALID_LINKER_OPTIONS");
    PHONGCL_CASE(-68, "CL_INVALID_DEVICE_PARTITION_COUNT");
    PHONGCL_CASE(-1001, "CL_PLATFORM_NOT_FOUND_KHR");
#undef PHONGCL_CASE
    default:
      return "CL_UNKNOWN_ERROR(" + std::to_string(opencl_code) + ")";
  }
}

}  // namespace phongcl
