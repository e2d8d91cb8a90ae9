// Ctrl-C and SIGTERM. By default the handler removes the temporary files of outputs in flight
// and exits with 128+signal. A tool that can finish early with a useful result (gmm-fit
// writing its best model) asks for a flag instead and polls interrupted(); a second signal
// still aborts.
#pragma once

namespace vp {

void install_signal_handlers();
// Switch to "set a flag" mode; interrupted() then tells whether a signal arrived.
void request_interrupt_flag();
bool interrupted();
// Which signal set the flag (0 if none).
int interrupt_signal();

// Registry of temporary output files, kept in static storage so the handler can unlink
// them without allocating.
void register_temp_file(const char *path);
void unregister_temp_file(const char *path);

}  // namespace vp
