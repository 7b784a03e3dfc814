// Test-only LD_PRELOAD shim: a thread started before main that blocks no signal, as
// libraries start them from their constructors (OpenBLAS's thread pool, where it is the
// system's BLAS). A process-directed signal may reach it rather than the program's threads
// (tests/test_faults.cpp, Signals).
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

namespace {

void* wait_forever(void*) {
  for (;;) ::pause();
  return nullptr;
}

__attribute__((constructor)) void start_early_thread() {
  sigset_t none;
  sigemptyset(&none);
  pthread_sigmask(SIG_SETMASK, &none, nullptr);  // the thread inherits it
  pthread_t thread;
  if (pthread_create(&thread, nullptr, wait_forever, nullptr) == 0) pthread_detach(thread);
}

}  // namespace
