// Ctrl-C (SIGINT) and SIGTERM as a request to stop: long runs and live cameras end their loop,
// write every output and exit normally. A second signal terminates at once (the default
// action is restored when the first arrives).
#pragma once

namespace darkslam {

// Installs the handlers for SIGINT and SIGTERM; idempotent.
void install_interrupt_handler();
// True once a stop was requested (by a signal or request_interrupt()).
bool interrupted();
// Requests a stop from code (tests, a viewer's stop button); clear_interrupt() undoes it.
void request_interrupt();
void clear_interrupt();

}  // namespace darkslam
