// The serial console's descriptor: a USB-serial (or UART) device, or a
// pseudo-terminal whose slave a user opens with picocom/screen/minicom. Both
// give a non-blocking, close-on-exec descriptor in raw mode (no echo, no line
// editing, no signals, no CR/LF translation, no flow control): the console's
// own line editor does all of that (docs/console.md, "Transport").
#pragma once

#include <string>

namespace rigidlift::hal::linux_board {

// Opens `device` (O_RDWR|O_NOCTTY|O_NONBLOCK|O_CLOEXEC) raw, 8N1, CLOCAL|CREAD,
// no RTS/CTS or XON/XOFF, at `baud` (one of 9600, 19200, 38400, 57600, 115200,
// 230400, 460800, 500000, 576000, 921600); input received before the open is
// discarded. Returns the descriptor (owned by the caller), or -1 and `error`
// naming the device and the reason, e.g. "/dev/ttyUSB0: open: No such file or
// directory" or "/dev/ttyUSB0: unsupported baud rate 12345 (...)".
int openSerialConsole(const std::string& device, int baud, std::string& error);

// Creates a pseudo-terminal for a local client: returns the master descriptor
// (O_RDWR|O_NOCTTY|O_NONBLOCK|O_CLOEXEC, owned by the caller) and the slave's
// path in `slave_path` (e.g. "/dev/pts/3", for `picocom /dev/pts/3`), or -1 and
// `error`. The slave is set raw through the master; no slave descriptor is
// kept open: while the master lives the pair keeps its settings across
// clients, and a client leaving shows as EIO/POLLHUP on the master, which
// the console server waits out (docs/console.md says why).
int openConsolePty(std::string& slave_path, std::string& error);

}  // namespace rigidlift::hal::linux_board
