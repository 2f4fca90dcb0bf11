// Stand-in for lwIP's lwip/sockets.h: lwIP mirrors the POSIX names and signatures
// the sketch uses (send, select, shutdown, fd_set, MSG_DONTWAIT, SHUT_WR, errno), so
// the host's are used.
#pragma once
#include <errno.h>
#include <sys/select.h>
#include <sys/socket.h>
